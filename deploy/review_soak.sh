#!/usr/bin/env bash
# The review app open on a working stack for MINUTES (default 60): each sol a rock designated,
# the lowest predicted proposal approved, executed and downlinked, the window reloading on its
# 1 s timer and moved to the newest pair and target (ReviewWindow.MemoryLevelsOffOverASolSequence;
# ctest runs it for 40 s). Writes each sol's resident memory to build/review_soak.csv and prints
# it by tenths of the run.   usage: bash deploy/review_soak.sh [MINUTES]
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/build.sh
minutes="${1:-60}"
csv=build/review_soak.csv
VGM_REVIEW_SOAK_S=$((minutes * 60)) VGM_REVIEW_SOAK_CSV="$csv" QT_QPA_PLATFORM=offscreen \
  build/tests/ground_client/review_window_tests \
  --gtest_filter='ReviewWindow.MemoryLevelsOffOverASolSequence'
/usr/bin/python3 - "$csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
print(f"{len(rows)} sols; RSS (kB) at each tenth of the run, and the image cache's bytes:")
for k in range(10):
    r = rows[min(len(rows) - 1, (k + 1) * len(rows) // 10 - 1)]
    print(f"  {float(r['elapsed_s']):7.0f} s  sol {r['sol']:>5}  images {r['images']:>5}  "
          f"RSS {r['rss_kb']:>7}  cache {r['cache_bytes']}")
PY
