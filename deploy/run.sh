#!/usr/bin/env bash
# The main job on its embedded defaults: installs what is missing, builds, then runs the whole
# operations stack on one machine (simulated testbed, vgm-roverd, vgm-groundd with SQLite) and
# prints the sol-by-sol story. deploy/paper.sh runs the paper's comparison instead.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
bash deploy/build.sh
bash deploy/stack.sh
