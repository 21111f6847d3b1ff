#!/usr/bin/env bash
# Times the README's first command (scripts/main-job) from a fresh clone with a clean build
# folder and no compiler cache (a newcomer's first run), then the rest of the build that the
# main job no longer waits for (the tests and benchmarks it built before commit 1d4b398).
#   bench/time_main_job.sh [COMMIT] [WORK_DIR]    (defaults: HEAD, /tmp/cairn_main_job_bench)
# Prints one line per phase: wall seconds, process CPU seconds, load average at the end.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
commit="${1:-HEAD}"
work="${2:-/tmp/cairn_main_job_bench}"
rm -rf "$work"
mkdir -p "$work"
git clone -q "$repo" "$work/clone"
git -C "$work/clone" checkout -q "$commit"
cd "$work/clone"
export CCACHE_DISABLE=1
stamp() { date +%s.%N; }
cpu() { awk '{print $14 + $15 + $16 + $17}' /proc/$$/stat; }  # own + waited-for children, clock ticks
ticks=$(getconf CLK_TCK)
t0=$(stamp); c0=$(cpu)
# The first line mentioning the report path is the moment the newcomer has a result.
scripts/main-job "$work/demo" 2>&1 | while IFS= read -r line; do
  printf '%s %s\n' "$(stamp)" "$line"
done > "$work/main-job.log"
t1=$(stamp); c1=$(cpu)
t_report=$(grep -m1 ' report: .*report\.md' "$work/main-job.log" | cut -d' ' -f1)
t_build=$(grep -m1 -E 'Built target cairn$' "$work/main-job.log" | cut -d' ' -f1)
cmake --build build/release -j2 > "$work/rest-of-build.log" 2>&1
t2=$(stamp); c2=$(cpu)
awk -v t0="$t0" -v tb="$t_build" -v tr="$t_report" -v t1="$t1" -v t2="$t2" -v c0="$c0" -v c1="$c1" -v c2="$c2" \
    -v hz="$ticks" -v load="$(cut -d' ' -f1-3 /proc/loadavg)" -v commit="$(git rev-parse --short HEAD)" 'BEGIN {
  printf "commit %s, %s UTC, load average at the end: %s\n", commit, strftime("%Y-%m-%d %H:%M", systime(), 1), load
  printf "main-job: cairn built after %.0f s, report path printed after %.0f s, done after %.0f s (CPU %.0f s)\n",
         tb - t0, tr - t0, t1 - t0, (c1 - c0) / hz
  printf "rest of the build (tests, benchmarks, Python module): %.0f s (CPU %.0f s)\n", t2 - t1, (c2 - c1) / hz
  printf "the former main job (everything built first) would have printed the report path after %.0f s\n",
         tr - t0 + t2 - t1
}'
