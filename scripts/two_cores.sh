#!/usr/bin/env bash
# What a second thread gives, measured against what each core gives alone
# (docs/performance.md, "Two cores that are not alike"). On a virtual machine
# the cores need not run at one speed: on the machine of docs/performance.md
# one of the two took up to 1.4 times the other's time for the same 1-thread
# run, for minutes at a time, and an unpinned 1-thread run lands on either. So
# each round runs the benchmark pinned to each core in turn (taskset, 1
# thread), then on all of them, and prints the speed-up against the fastest
# and the slowest core, and the efficiency: the all-core run's rate against
# the sum of the cores' rates alone (1 where the cores add up in full, the
# bound of any split of the work; a speed-up of 1.9 over the fastest core
# needs cores within about 5% of each other as well as efficiency near 1).
# Usage: scripts/two_cores.sh [BUILD_DIR] [ROUNDS] [BENCHMARK_FILTER...]
#   defaults: build in the repository, 5 rounds, the periodic box with fixed
#   and adaptive h and the default scene (BM_Scene on data/scenes/default.toml)
# The wall time is bench_runs' wall_s (the timed steps). About 3 minutes with
# the defaults.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
rounds=${2:-5}
shift $(($# > 2 ? 2 : $#))
filters=("$@")
[ ${#filters[@]} -gt 0 ] || filters=('BM_Box/32/0/' 'BM_Box/32/1/' 'BM_Scene')
bench=$build/bench/bench_runs
[ -x "$bench" ] || { echo "two_cores.sh: $bench: not built (cmake --build $build --target bench_runs)" >&2; exit 2; }
command -v taskset > /dev/null || { echo "two_cores.sh: taskset (util-linux) not found" >&2; exit 2; }
[[ $rounds =~ ^[1-9][0-9]*$ ]] || { echo "two_cores.sh: ROUNDS: expected a positive integer, got '$rounds'" >&2; exit 2; }
mapfile -t cpus < <(taskset -c -p $$ | sed 's/.*: *//' | tr ',' '\n' |
  awk -F- '{ if (NF == 2) for (c = $1; c <= $2; ++c) print c; else print $1 }')
[ ${#cpus[@]} -ge 2 ] || { echo "two_cores.sh: this process may run on ${#cpus[@]} core(s); two or more needed" >&2; exit 2; }
export GOMP_SPINCOUNT=${GOMP_SPINCOUNT:-10000}
export SPHDISC_BENCH_SCENE=${SPHDISC_BENCH_SCENE:-$root/data/scenes/default.toml}
# wall FILTER THREADS [CPU]: bench_runs' wall_s for one run.
wall() {
  local out
  if [ $# -eq 3 ]; then
    out=$(OMP_NUM_THREADS=$2 taskset -c "$3" "$bench" --benchmark_filter="$1" 2>&1)
  else
    out=$(OMP_NUM_THREADS=$2 "$bench" --benchmark_filter="$1" 2>&1)
  fi
  grep -oE 'wall_s=[0-9.e+-]+' <<< "$out" | head -1 | cut -d= -f2 | grep . ||
    { echo "two_cores.sh: $1: no wall_s in bench_runs' output:" >&2; tail -3 <<< "$out" >&2; exit 1; }
}
echo "$(lscpu | sed -n 's/^Model name: *//p'), cores ${cpus[*]}; $(date -u '+%Y-%m-%d %H:%M UTC');" \
  "revision $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown); GOMP_SPINCOUNT=$GOMP_SPINCOUNT;" \
  "load $(cut -d' ' -f1-3 /proc/loadavg)"
echo
header="| benchmark | round |"
rule="|---|---|"
for c in "${cpus[@]}"; do header+=" core $c, 1 thread, s |"; rule+="---|"; done
echo "$header ${#cpus[@]} threads, s | speed-up over the fastest core | over the slowest | efficiency |"
echo "$rule---|---|---|---|"
for f in "${filters[@]}"; do
  for ((r = 1; r <= rounds; ++r)); do
    alone=()
    for c in "${cpus[@]}"; do alone+=("$(wall "$f" 1 "$c")"); done
    all=$(wall "$f" "${#cpus[@]}")
    awk -v f="$f" -v r="$r" -v all="$all" -v alone="${alone[*]}" 'BEGIN {
      n = split(alone, t, " "); lo = t[1]; hi = t[1]; rate = 0; row = ""
      for (k = 1; k <= n; ++k) { if (t[k] < lo) lo = t[k]; if (t[k] > hi) hi = t[k]; rate += 1 / t[k]; row = row sprintf(" %.3f |", t[k]) }
      printf "| %s | %d |%s %.3f | %.2f | %.2f | %.2f |\n", f, r, row, all, lo / all, hi / all, (1 / all) / rate }'
  done
done
echo
echo "load $(cut -d' ' -f1-3 /proc/loadavg)"
