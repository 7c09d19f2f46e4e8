#!/usr/bin/env bash
# Kills vgm-roverd (-9) at KILLS random moments of multi-pose plans and checks after each restart
# that no motion started twice, no record was lost or duplicated and every plan has exactly one
# outcome (RoverDaemonTest.KilledAtRandomMomentsNoMotionRepeatsAndEveryPlanHasOneOutcome; ctest
# runs it with 20 kills).   usage: bash deploy/fault_injection.sh [KILLS]   (default 250)
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/build.sh
VGM_FAULT_KILLS="${1:-250}" build/tests/rover/rover_daemon_tests \
  --gtest_filter='RoverDaemonTest.KilledAtRandomMomentsNoMotionRepeatsAndEveryPlanHasOneOutcome'
