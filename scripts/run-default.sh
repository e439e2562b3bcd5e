#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job: simulate the built-in
# default scene, then observe it. Outputs in out/ (simulation/ and observe/).
set -euo pipefail
cd "$(dirname "$0")/.."
# OpenMP threads that spin for long at barriers make a run many times slower
# when another process shares the cores (measured: the default scene on 2
# threads at load ~4 took 134 s with libgomp's default spin count, 9.5 s with
# 10000); a short spin keeps the uncontended speed.
export GOMP_SPINCOUNT=${GOMP_SPINCOUNT:-10000}
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)" --target sphdisc
# Remakes out/ each time (the demo); a run of your own goes to a folder of its
# own, which sphdisc then protects (docs/robustness.md, "Output folders").
./build/apps/sphdisc pipeline --out out --overwrite "$@"
