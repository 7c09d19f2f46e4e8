#!/usr/bin/env bash
# Runs vgm's core benchmarks and, in the same run on the same core, mrcal's projection on a
# million points, so the two can be compared side by side (docs/benchmarks.md).
# usage: tests/bench/run_benchmarks.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$here/build}
bench=$build/tests/bench/core_bench
[ -x "$bench" ] || { echo "run_benchmarks: $bench not built (cmake -DVGM_BUILD_BENCHMARKS=ON)" >&2; exit 1; }
echo "== machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
echo "== vgm core_bench (one core)"
taskset -c 0 "$bench" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true 2>&1 |
  grep -E '^(Benchmark|BM_.*_median)'
echo "== vgm science_bench (one core)"
taskset -c 0 "$build/tests/bench/science_bench" --benchmark_repetitions=3 \
  --benchmark_report_aggregates_only=true 2>&1 | grep -E '^(Benchmark|BM_.*_median)'
echo "== vgm imaging_bench (one core)"
taskset -c 0 "$build/tests/bench/imaging_bench" --benchmark_repetitions=3 \
  --benchmark_report_aggregates_only=true 2>&1 | grep -E '^(Benchmark|BM_.*_median)'
echo "== mrcal.project (python3-mrcal $(dpkg-query -W -f='${Version}' python3-mrcal), one core)"
OPENBLAS_NUM_THREADS=1 taskset -c 0 /usr/bin/python3 "$here/tests/bench/mrcal_project_bench.py" "$here"
