#!/bin/bash
# One rung's result directories for docs/paper.md, both models at the same snapshot:
#   scripts/paper_rung.sh RUNS_DIR RUNG [SNAPSHOT_NAME] [RESULTS_DIR]
# e.g. scripts/paper_rung.sh /work/runs/p0025 nozzle0025
# For MODEL = inviscid, viscous: scripts/paper_results.sh RUNS_DIR/RUNG/MODEL
# RESULTS_DIR/RUNG/MODEL with the snapshot SNAPSHOT_NAME (e.g. snapshot_001.h5; default: each
# run's last), written first to a scratch folder and moved into place only when both models
# are done and at the same time (so a failure leaves the committed rung as it was). Then,
# where RESULTS_DIR is the repository's data/results, the rung's figures are redrawn
# (docs/figures/RUNG, when docs/paper.md shows them) and the table of docs/paper.md is printed
# (scripts/paper_table.py). RESULTS_DIR default: data/results.
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: scripts/paper_rung.sh RUNS_DIR RUNG [SNAPSHOT_NAME] [RESULTS_DIR]" >&2; exit 2; }
runs=$1 rung=$2 snap_name=${3:-} root=$(cd "$(dirname "$0")/.." && pwd)
results=${4:-$root/data/results}
sphdisc=${SPHDISC:-$root/build/apps/sphdisc}
[ -x "$sphdisc" ] || { echo "paper_rung.sh: $sphdisc: not built (cmake --build build --target sphdisc)" >&2; exit 2; }
scratch=$(mktemp -d "${TMPDIR:-/tmp}/paper_rung.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
times=()
for m in inviscid viscous; do
  run=$runs/$rung/$m
  snap=()
  if [ -n "$snap_name" ]; then
    snap=("$run/$snap_name")
    [ -f "$snap" ] || { echo "paper_rung.sh: $snap: no such snapshot" >&2; exit 2; }
  fi
  ls "$run"/snapshot_*.h5 > /dev/null 2>&1 || { echo "paper_rung.sh: $run: no snapshot_*.h5" >&2; exit 2; }
  SPHDISC=$sphdisc "$root/scripts/paper_results.sh" "$run" "$scratch/$m" "" "${snap[@]}"
  times+=("$(awk -F, '$1 == "time" { print $2 }' "$scratch/$m/structure/summary.csv")")
done
if [ "${times[0]}" != "${times[1]}" ]; then
  echo "paper_rung.sh: the models' snapshots are at different times (inviscid t = ${times[0]}," \
    "viscous t = ${times[1]}): name one SNAPSHOT_NAME both runs have" >&2
  exit 2
fi
mkdir -p "$results/$rung"
for m in inviscid viscous; do
  rm -rf "$results/$rung/$m"
  mv "$scratch/$m" "$results/$rung/$m"
done
echo "$results/$rung: both models at t = ${times[0]}"
if [ "$(cd "$results" && pwd)" = "$root/data/results" ]; then
  if [ -d "$root/docs/figures/$rung" ]; then
    SPHDISC=$sphdisc "$root/scripts/paper_figures.sh"
  fi
  /usr/bin/python3 "$root/scripts/paper_table.py" "$results"
fi
