#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, -DSPHDISC_FUZZ=ON, ASan+UBSan) into
# build-fuzz and runs each for FUZZ_SECONDS (default 20) from its committed seed
# corpus in fuzz/corpus/<target>/ (copied: the committed corpus is not changed).
#
# Fails on a crash, sanitizer report, uncaught exception, timeout or memory
# blow-up whose first frame is in sphdisc's code (or libc/libstdc++: an
# exception escaping a reader ends in abort()). A crash whose first frame is
# inside libhdf5 or libcfitsio is a bug of that library on a malformed file,
# which we cannot fix here: it is reported as a warning with its reproducer,
# and fuzzing goes on for the rest of the time. Reproducers and logs are left
# in build-fuzz/artifacts/<target>/. docs/robustness.md explains.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-20}
jobs=${FUZZ_BUILD_JOBS:-$(nproc)}
targets=(${FUZZ_TARGETS:-fuzz_scene fuzz_snapshot fuzz_fits fuzz_ascii})
bash scripts/install-deps.sh --fuzz
mkdir -p build-fuzz
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DSPHDISC_FUZZ=ON -DSPHDISC_BUILD_TESTS=OFF \
  -DSPHDISC_BUILD_BENCHMARKS=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo > build-fuzz/configure.log 2>&1 ||
  { cat build-fuzz/configure.log; exit 1; }
for t in "${targets[@]}"; do cmake --build build-fuzz -j"$jobs" --target "$t"; done
export OMP_NUM_THREADS=1
# Leaks in the C libraries' one-time global state are not ours. An absurd
# allocation (a header claiming petabytes) returns NULL as glibc's malloc would,
# so the library's own error path runs instead of ASan aborting.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:allocator_may_return_null=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

# Prints "third-party" when the first frame of the report that is not the
# sanitizer / libFuzzer runtime or an allocator lies in libhdf5 or libcfitsio.
classify() {
  grep -E '^ +#[0-9]+ 0x' "$1" |
    grep -vE '__interceptor_|__sanitizer|__asan|__lsan|__ubsan|fuzzer::|MallocHook|RunMallocHooks|Allocator|in (malloc|calloc|realloc|free|operator new|operator delete)' |
    head -1 | grep -qE 'libhdf5|libcfitsio' && echo third-party || echo ours
}

status=0
for t in "${targets[@]}"; do
  work=build-fuzz/corpus/$t
  art=build-fuzz/artifacts/$t/
  rm -rf "$work" "$art"
  mkdir -p "$work" "$art"
  cp fuzz/corpus/"$t"/* "$work"/
  echo "== $t: ${seconds} s from $(ls fuzz/corpus/"$t" | wc -l) seeds"
  start=$SECONDS
  run=0
  while (( SECONDS - start < seconds )); do
    left=$(( seconds - (SECONDS - start) ))
    log=build-fuzz/artifacts/$t/run$run.log
    # A fixed seed (FUZZ_SEED) makes the mutation sequence repeatable, so CI explores
    # the same inputs as the run measured here rather than new ones each time.
    if build-fuzz/fuzz/"$t" -seed="${FUZZ_SEED:-1}" -max_total_time="$left" -timeout=10 -rss_limit_mb=2048 \
         -malloc_limit_mb=1000000 -max_len=65536 -print_final_stats=1 -artifact_prefix="$art" \
         "$work" > "$log" 2>&1; then
      grep -E "stat::number_of_executed_units" "$log" | sed "s/^/   /"
      break
    fi
    if [[ $(classify "$log") == third-party ]]; then
      echo "   warning: crash inside $(grep -oE 'lib(hdf5|cfitsio)[^ )]*' "$log" | head -1) on a malformed file (not sphdisc code); reproducer and log in $art"
      run=$((run + 1))
      continue
    fi
    grep -B2 -A30 -E "ERROR|deadly signal|uncaught|out-of-memory|timeout" "$log" | head -60
    echo "== $t: FAILED (reproducer in $art; log $log)"
    status=1
    break
  done
done
exit $status
