#!/bin/bash
# The declared alpha_ss against the measured one (docs/paper.md "Why the viscous
# disc's alpha is ~0.2"): the default scene to t = 22 at each alpha_ss, one
# thread, nice 15, snapshots at t = 12.57 and 18.85 (and 22), then `sphdisc
# structure` of each. Usage:
#   scripts/alpha_sweep.sh RUNS_DIR LABEL "ALPHA..." [--set KEY=VALUE ...]
# writes RUNS_DIR/LABEL/a<ALPHA>/ (run), .../s<N>/ (structure of snapshot N)
# and .../time.txt (/usr/bin/time -v).
set -euo pipefail
runs=$1 label=$2 alphas=$3
shift 3
root=$(cd "$(dirname "$0")/.." && pwd)
sphdisc=${SPHDISC:-$root/build/apps/sphdisc}
for a in $alphas; do
  d=$runs/$label/a$a
  mkdir -p "$d"
  visc=(--set viscosity.enabled=false)
  [ "$a" != 0 ] && visc=(--set viscosity.enabled=true --set "viscosity.alpha_ss=$a")
  OMP_NUM_THREADS=1 /usr/bin/time -v -o "$d/time.txt" nice -n 15 "$sphdisc" simulate \
    "$root/data/scenes/default.toml" --set time.snapshot_interval=0 \
    --set 'time.snapshots=[12.5664,18.8496]' "${visc[@]}" "$@" --out "$d/run" --quiet --overwrite
  for n in 0 1 2; do
    [ -f "$d/run/snapshot_00$n.h5" ] || continue
    OMP_NUM_THREADS=1 nice -n 15 "$sphdisc" structure "$d/run/snapshot_00$n.h5" --out "$d/s$n" \
      --no-particle-files > /dev/null
  done
done
