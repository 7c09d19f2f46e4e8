#!/usr/bin/env bash
# Regenerates docs/results.md from vgm runs on the simulated testbed (a few minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
bash deploy/build.sh
rm -rf build/results
/usr/bin/python3 tools/results/make_results.py build/tools/vgm/vgm data/testbed build/results docs/results.md "$@"
