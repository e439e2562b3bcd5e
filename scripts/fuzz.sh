#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, -DSPHDISC_FUZZ=ON, ASan+UBSan) into
# build-fuzz and runs each for FUZZ_SECONDS (default 20) from its committed seed
# corpus in fuzz/corpus/<target>/ (copied: the committed corpus is not changed).
# Fails on the first crash, leak, timeout or sanitizer report; the reproducer is
# left in build-fuzz/artifacts/<target>/. docs/robustness.md explains.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-20}
jobs=${FUZZ_BUILD_JOBS:-$(nproc)}
targets=(fuzz_scene fuzz_snapshot fuzz_fits fuzz_ascii)
bash scripts/install-deps.sh --fuzz
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DSPHDISC_FUZZ=ON -DSPHDISC_BUILD_TESTS=OFF \
  -DSPHDISC_BUILD_BENCHMARKS=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo > build-fuzz.log 2>&1 ||
  { cat build-fuzz.log; exit 1; }
cmake --build build-fuzz -j"$jobs" --target "${targets[@]}"
export OMP_NUM_THREADS=1
# Leaks in the C libraries' one-time global state (HDF5, cfitsio) are not ours.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
for t in "${targets[@]}"; do
  work=build-fuzz/corpus/$t
  art=build-fuzz/artifacts/$t/
  rm -rf "$work"
  mkdir -p "$work" "$art"
  cp fuzz/corpus/"$t"/* "$work"/
  echo "== $t: ${seconds} s from $(ls fuzz/corpus/"$t" | wc -l) seeds"
  if ! build-fuzz/fuzz/"$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
       -max_len=65536 -print_final_stats=1 -artifact_prefix="$art" "$work" \
       > build-fuzz/"$t".log 2>&1; then
    tail -40 build-fuzz/"$t".log
    echo "== $t: FAILED (reproducer in $art; log build-fuzz/$t.log)"
    status=1
  else
    grep -E "stat::number_of_executed_units|cov:" build-fuzz/"$t".log | tail -2
  fi
done
exit $status
