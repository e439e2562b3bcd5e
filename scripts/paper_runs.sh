#!/bin/bash
# The runs behind docs/paper.md: both models of Lanzafame (2003) at each rung,
# one thread each (bitwise the same on two). Usage:
#   scripts/paper_runs.sh RUNS_DIR RUNG [MODEL...]
# RUNG: paper005  the paper's scenes as shipped (its injector layout, h = 0.005)
#       nozzle010 the same scenes with the nozzle stream (radius 0.0074635, the
#                 paper's flux) at h = 0.01, accretion radius kept at 0.02
#       nozzle005 the nozzle stream at the paper's h = 0.005
#       nozzle0025 the nozzle stream at h = 0.0025 (~6,400 s of CPU time per
#                 model, measured to t = 5.8 and projected: docs/paper.md)
# MODEL: inviscid, viscous (default both). Each run writes RUNS_DIR/RUNG/MODEL
# and its wall time (/usr/bin/time -v) to RUNS_DIR/RUNG/MODEL.time.
set -euo pipefail
runs=$1 rung=$2
shift 2
models=("$@")
[ ${#models[@]} -gt 0 ] || models=(inviscid viscous)
root=$(cd "$(dirname "$0")/.." && pwd)
sphdisc=${SPHDISC:-$root/build/apps/sphdisc}
mkdir -p "$runs/$rung"
for m in "${models[@]}"; do
  scene=$root/data/scenes/lanzafame2003-$m.toml
  set_args=()
  case $rung in
    paper005) ;;
    nozzle010|nozzle005|nozzle0025)
      # The nozzle layout refuses the paper layout's keys: a copy without them.
      h=0.01 acc=2
      [ "$rung" = nozzle005 ] && h=0.005 acc=4
      [ "$rung" = nozzle0025 ] && h=0.0025 acc=8
      grep -v -E '^(injectors|distance_h|layout) ' "$scene" > "$runs/$rung/$m.toml"
      scene=$runs/$rung/$m.toml
      set_args=(--set 'injection.layout="nozzle"' --set "sph.h=$h" --set "boundaries.accretion_radius_h=$acc")
      ;;
    *) echo "paper_runs.sh: unknown rung '$rung' (paper005, nozzle010, nozzle005, nozzle0025)" >&2; exit 2 ;;
  esac
  OMP_NUM_THREADS=1 /usr/bin/time -v -o "$runs/$rung/$m.time" \
    nice -n 10 "$sphdisc" simulate "$scene" "${set_args[@]}" --out "$runs/$rung/$m" --quiet
done
