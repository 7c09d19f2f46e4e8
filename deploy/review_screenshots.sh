#!/usr/bin/env bash
# The screenshots in docs/review/: the window tests' (a fresh calibration, a click designation,
# a refused match, an approval, a lost race) and the window and sheet on the sol story of deploy/stack.sh.
# Offscreen, no display needed. Expects a build in BUILD_DIR (default build/).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD_DIR:-build}
out=docs/review
mkdir -p "$out"
export QT_QPA_PLATFORM=offscreen
VGM_SCREENSHOT_DIR="$PWD/$out" "$build/tests/ground_client/review_window_tests" \
  --gtest_filter='*Designates*:*Refused*:*Approval*:*Drawn*' >/dev/null
rm -rf "$build/stack-shots"  # no stale tokens.env from an earlier run
STACK_DIR="$build/stack-shots" bash deploy/stack.sh --keep >"$build/stack-shots.log" 2>&1 &
stack=$!
trap 'kill $stack 2>/dev/null || true; pkill -P $stack 2>/dev/null || true' EXIT
for _ in $(seq 1 1200); do
  [ -f "$build/stack-shots/tokens.env" ] && break
  kill -0 $stack 2>/dev/null || { cat "$build/stack-shots.log" >&2; exit 1; }
  sleep 0.5
done
# shellcheck disable=SC1091
. "$build/stack-shots/tokens.env"
VGM_TOKEN=$PLANNER "$build/ground_client/vgm-review" --server "$VGM_SERVER" --target 1 \
  --screenshots "$out" 2>/dev/null
VGM_TOKEN=$VIEWER "$build/ground_client/vgm-review" --server "$VGM_SERVER" --sheet 1 \
  --out "$out/sheet.png" 2>/dev/null
echo "screenshots in $out"
