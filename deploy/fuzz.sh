#!/usr/bin/env bash
# Fuzzes every reader that meets outside bytes (tests/fuzz/) with libFuzzer, SECONDS each:
#   bash deploy/fuzz.sh [SECONDS] [TARGET ...]     (default 60 s, every target)
# Builds build-fuzz/ with clang (-fsanitize=fuzzer,address,undefined). Each target starts from
# its corpus in the repo (read only) and keeps what it finds in build-fuzz/corpus/<target>/; a
# crash is written to build-fuzz/crashes/<target>/ and fails the run: add the input to
# tests/fuzz/corpus/<target>/ once fixed, and ctest replays it ever after.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH="${1:-60}"
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(camera_model arm_model samples png signed_plan ground_config rover_config
  modbus_reply ground_rpc rover_rpc)
bash deploy/install-deps.sh clang libclang-rt-14-dev
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DVGM_FUZZ=ON -DVGM_SANITIZE=ON -DVGM_WERROR=OFF -DVGM_BUILD_BENCHMARKS=OFF >/dev/null
ninja -C build-fuzz "${TARGETS[@]/#/fuzz_}"
failed=0
for t in "${TARGETS[@]}"; do
  mkdir -p "build-fuzz/corpus/$t" "build-fuzz/crashes/$t"
  echo "== fuzz_$t: ${SECONDS_EACH} s"
  if ! ASAN_OPTIONS=intercept_tls_get_addr=0 "build-fuzz/tests/fuzz/fuzz_$t" \
      -max_total_time="$SECONDS_EACH" -max_len=65536 -timeout=10 -rss_limit_mb=4096 \
      -artifact_prefix="build-fuzz/crashes/$t/" \
      "build-fuzz/corpus/$t" "tests/fuzz/corpus/$t" 2>"build-fuzz/fuzz_$t.log"; then
    echo "fuzz_$t: FAILED, see build-fuzz/fuzz_$t.log and build-fuzz/crashes/$t/" >&2
    tail -20 "build-fuzz/fuzz_$t.log" >&2
    failed=1
  else
    grep -E "^#[0-9]+ +DONE|Done [0-9]+ runs" "build-fuzz/fuzz_$t.log" | tail -1 || true
  fi
done
exit $failed
