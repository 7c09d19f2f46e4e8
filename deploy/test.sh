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
# intercept_tls_get_addr=0: GCC 12's sanitizer runtime takes a dynamic TLS block that happens to
# start 16 bytes past a page for a pre-2.25 glibc header and reads a bogus range from before it;
# LeakSanitizer's tracer then faults at exit ("Tracer caught signal 11"), at random, in processes
# that dlopen libraries with TLS (Qt's plugins). Fixed in GCC 14 / LLVM 17.
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:intercept_tls_get_addr=0 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build-asan --output-on-failure --timeout 600 -j2
