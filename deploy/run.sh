#!/usr/bin/env bash
# The main job on its embedded defaults: installs what is missing, builds, and runs the
# geometry demo on the simulated testbed's nominal models (data/testbed).
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
bash deploy/build.sh
./build/tools/vgm/vgm demo data/testbed
