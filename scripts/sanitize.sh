#!/usr/bin/env bash
# The test suite under AddressSanitizer and UndefinedBehaviorSanitizer
# (-DSPHDISC_SANITIZE=ON) in build-asan. SANITIZE_TESTS is a ctest -R regex
# choosing the tests (default: all); CI picks a fast subset (.ci/run).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build-asan -DSPHDISC_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DSPHDISC_BUILD_BENCHMARKS=OFF
cmake --build build-asan -j"$(nproc)" ${SANITIZE_TARGETS:+--target $SANITIZE_TARGETS}
# Leaks in the C libraries' one-time global state are not ours; everything else
# (out of bounds, use after free, UB) fails the run.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
cd build-asan
ctest --output-on-failure -j"$(nproc)" --timeout 1800 ${SANITIZE_TESTS:+-R "$SANITIZE_TESTS"}
