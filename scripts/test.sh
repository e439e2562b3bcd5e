#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
cd build
# Tests run two at a time, each on one OpenMP thread (two-thread OpenMP loops
# sharing two cores with another test would mostly wait at barriers); the tests
# that compare thread counts set OMP_NUM_THREADS themselves.
OMP_NUM_THREADS=1 ctest --output-on-failure -j"$(nproc)" --timeout 900
