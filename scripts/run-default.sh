#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job: simulate the built-in
# default scene, then observe it. Outputs in out/ (simulation/ and observe/).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)" --target sphdisc
./build/apps/sphdisc pipeline --out out "$@"
