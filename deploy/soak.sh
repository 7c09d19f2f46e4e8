#!/usr/bin/env bash
# The whole stack over SOLS accelerated sols (1 s each; default 500): random designations,
# approvals, rejections and withdrawals, the ground-rover link and the controller link dropped
# now and then; ends with every plan accounted for, both databases passing integrity_check and
# the daemons' resident memory level (SolSoak.RandomOperationsOverManySolsLeaveEveryPlanAccountedFor;
# ctest runs 20 sols).   usage: bash deploy/soak.sh [SOLS]
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/build.sh
VGM_SOAK_SOLS="${1:-500}" build/tests/server/ground_tests \
  --gtest_filter='SolSoak.RandomOperationsOverManySolsLeaveEveryPlanAccountedFor'
