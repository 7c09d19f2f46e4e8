#!/usr/bin/env bash
# Every test: installs what is missing, builds, runs the whole suite, then builds again with
# AddressSanitizer + UndefinedBehaviorSanitizer and runs it there too.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
bash deploy/build.sh
ctest --test-dir build --output-on-failure --timeout 300 -j2
# Optimised (-O2 -g): the sanitizers still instrument every access, and the imaging tests
# (thousands of rendered and detected images) finish in minutes rather than tens of minutes.
BUILD_DIR=build-asan CMAKE_BUILD_TYPE=RelWithDebInfo bash deploy/build.sh -DVGM_SANITIZE=ON -DVGM_BUILD_BENCHMARKS=OFF
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build-asan --output-on-failure --timeout 600 -j2
