#!/usr/bin/env bash
# Builds and runs the performance benchmarks (docs/performance.md), with 1 and
# 2 OpenMP threads, and prints a summary:
#   * SPH kernels on a disc (bench_kernels): density, density + force, one
#     whole step, for N = 1e4 .. 1e6 at a fixed neighbour count
#     (particle-updates per second and ns per particle-update: flat = O(N));
#     physical viscosity off / on with alpha_ss = 0 / alpha_ss = 1;
#     M4 vs Wendland C2; bytes per particle;
#   * whole runs (bench_runs): the default scene to t = 2 pi (one orbit);
#   * observables (bench_observe): line profiles, model map, FBP on 1e6 particles.
# Usage: scripts/bench.sh [BUILD_DIR]     (default: build-perf in the repository)
#   BENCH_OUT=DIR      where the JSON results go (default BUILD_DIR/bench-results)
#   BENCH_THREADS="1 2" thread counts to run
#   BENCH_FILTER=REGEX  only these kernel benchmarks (Google Benchmark filter)
# Record the load: the script prints `uptime` before and after every program.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build-perf}
out=${BENCH_OUT:-$build/bench-results}
threads=${BENCH_THREADS:-1 2}
filter=${BENCH_FILTER:-.}
py=/usr/bin/python3
# libgomp's default spin-wait (300,000 spins at every barrier) makes a waiting
# thread burn the core another process needs; on a shared machine that turns a
# 2-thread speed-up of 1.95 into a slowdown (docs/performance.md). Short spins,
# as scripts/test.sh and run-default.sh use:
export GOMP_SPINCOUNT=${GOMP_SPINCOUNT:-10000}

cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$build" -j2 --target sphdisc bench_kernels bench_runs bench_observe > /dev/null
mkdir -p "$out"

echo "== machine"
lscpu | grep -E '^(Model name|CPU\(s\)|Thread\(s\) per core|Core\(s\) per socket|L3 cache)' || true
echo "date: $(date -u '+%Y-%m-%d %H:%M UTC')   revision: $(git -C "$root" rev-parse --short HEAD)"
echo "load: $(uptime)   GOMP_SPINCOUNT=$GOMP_SPINCOUNT"

for t in $threads; do
  echo "== bench_kernels, OMP_NUM_THREADS=$t"
  OMP_NUM_THREADS=$t "$build/bench/bench_kernels" --benchmark_filter="$filter" \
    --benchmark_counters_tabular=true --benchmark_out="$out/kernels_t$t.json" --benchmark_out_format=json
  echo "load: $(uptime)"
done
for t in $threads; do
  echo "== bench_runs, OMP_NUM_THREADS=$t"
  OMP_NUM_THREADS=$t "$build/bench/bench_runs" --benchmark_filter=BM_DefaultSceneOneOrbit \
    --benchmark_counters_tabular=true --benchmark_out="$out/runs_t$t.json" --benchmark_out_format=json
  echo "load: $(uptime)"
done
for t in $threads; do
  echo "== sphdisc simulate, default scene to t = 2 pi (with its outputs), OMP_NUM_THREADS=$t"
  rm -rf "$out/orbit_t$t"
  OMP_NUM_THREADS=$t /usr/bin/time -f "wall %e s, user %U s, max RSS %M kB" \
    "$build/apps/sphdisc" simulate "$root/data/scenes/default.toml" --out "$out/orbit_t$t" \
    --set time.end=6.283185307179586 --set time.checkpoint_wall_s=0 --quiet 2>&1 | grep -E 'steps|wall'
  echo "load: $(uptime)"
done
for t in $threads; do
  echo "== bench_observe (1e6 particles), OMP_NUM_THREADS=$t"
  OMP_NUM_THREADS=$t "$build/bench/bench_observe" --benchmark_counters_tabular=true \
    --benchmark_out="$out/observe_t$t.json" --benchmark_out_format=json
  echo "load: $(uptime)"
done

echo "== summary"
"$py" - "$out" $threads <<'EOF'
import json, sys, os
out, threads = sys.argv[1], sys.argv[2:]
def load(name):
    p = os.path.join(out, name)
    return json.load(open(p)) if os.path.exists(p) else None
res = {}
for t in threads:
    k = load(f"kernels_t{t}.json")
    if not k: continue
    print(f"bytes per particle: {k['context'].get('bytes_per_particle')}")
    for b in k["benchmarks"]:
        if b.get("error_occurred"): continue
        res.setdefault(b["name"], {})[t] = b
print(f"{'benchmark':44s}" + "".join(f"{'upd/s t='+t:>16s}{'ns/upd t='+t:>14s}" for t in threads) + "  speed-up")
for name, by in res.items():
    if "updates_per_s" not in next(iter(by.values())): continue
    row = f"{name:44s}"
    for t in threads:
        b = by.get(t)
        row += f"{b['updates_per_s']:16.0f}{b['ns_per_update']:14.1f}" if b else " " * 30
    if len(threads) > 1 and all(t in by for t in threads[:2]):
        row += f"  {by[threads[1]]['updates_per_s'] / by[threads[0]]['updates_per_s']:.2f}"
    print(row)
for t in threads:
    r = load(f"runs_t{t}.json")
    if not r: continue
    for b in r["benchmarks"]:
        if b.get("error_occurred"): continue
        ups = f", {b['updates_per_s']:.0f} updates/s" if 'updates_per_s' in b else ""
        print(f"{b['name']} ({b.get('label', '')}) threads={t}: {b['real_time']:.2f} s for t = {b['sim_time']:.4f}, "
              f"{b['steps']:.0f} (big) steps, N_end {b['N_end']:.0f}{ups}")
for t in threads:
    o = load(f"observe_t{t}.json")
    if not o: continue
    for b in o["benchmarks"]:
        extra = "".join(f", {c} {b[c]:.3g}" for c in ("particle_phases_per_s", "particles_per_s") if c in b)
        print(f"{b['name']} threads={t}: {b['real_time']:.1f} {b['time_unit']}{extra}")
EOF
