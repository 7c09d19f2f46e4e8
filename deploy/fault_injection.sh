#!/usr/bin/env bash
# Fault injection by the hundred, both daemons (ctest runs each with 20 kills):
# - vgm-roverd killed -9 at KILLS random moments of multi-pose plans: after each restart no
#   motion started twice, no record lost or duplicated, every plan with exactly one outcome
#   (RoverDaemonTest.KilledAtRandomMomentsNoMotionRepeatsAndEveryPlanHasOneOutcome);
# - vgm-groundd killed -9 at KILLS random moments while a planner approves and a downlink is
#   ingested: every acknowledged approval kept, no sol with two live plans, no sequence reused,
#   every image, reading and detection exactly once, integrity_check passes
#   (GroundOffNominal.KilledAtRandomMomentsAcrossApprovalAndIngestLosesAndRepeatsNothing).
# usage: bash deploy/fault_injection.sh [KILLS]   (default 250)
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/build.sh
kills="${1:-250}"
VGM_FAULT_KILLS="$kills" build/tests/rover/rover_daemon_tests \
  --gtest_filter='RoverDaemonTest.KilledAtRandomMomentsNoMotionRepeatsAndEveryPlanHasOneOutcome'
VGM_GROUND_KILLS="$kills" build/tests/server/ground_tests \
  --gtest_filter='GroundOffNominal.KilledAtRandomMomentsAcrossApprovalAndIngestLosesAndRepeatsNothing'
