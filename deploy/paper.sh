#!/usr/bin/env bash
# The paper's comparison on the simulated testbed (data/testbed): installs what is missing,
# builds, then runs the geometry demo, a data set from a simulated truth, Table 1 / Fig. 6
# (static) and Figs. 7-8 (online).
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
bash deploy/build.sh
vgm=./build/tools/vgm/vgm
$vgm demo data/testbed
echo
rm -rf build/main_dataset
$vgm simulate data/testbed --out build/main_dataset --seed 1
echo
$vgm evaluate build/main_dataset --algorithms flight,hips,epec,dhtune,epec-interp,joint
echo
$vgm evaluate build/main_dataset --online --sizes 1,10,50
