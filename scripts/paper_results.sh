#!/bin/bash
# The small files docs/paper.md's figures need, from one run's outputs:
#   scripts/paper_results.sh RUN_DIR RESULT_DIR [SCENE.toml] [SNAPSHOT.h5]
# RESULT_DIR/structure  sphdisc structure of the last snapshot, or of SNAPSHOT
#                       (a run still going: docs/paper.md says which t; per-particle files kept)
# RESULT_DIR/observe    sphdisc observe of it: line profiles at the scene's three phases,
#                       the back-projected Doppler map, the overlays (FITS and CSV)
# RESULT_DIR/diagnostics.csv  the run's diagnostics up to the snapshot's time
# SCENE: the scene whose [observe] section sets the observer (default: the
# paper's inviscid scene; both paper scenes have the same [observe]).
set -euo pipefail
run=$1 res=$2
root=$(cd "$(dirname "$0")/.." && pwd)
scene=${3:-$root/data/scenes/lanzafame2003-inviscid.toml}
sphdisc=${SPHDISC:-$root/build/apps/sphdisc}
snap=${4:-$(ls "$run"/snapshot_*.h5 | sort | tail -1)}
mkdir -p "$res"
"$sphdisc" structure "$snap" --out "$res/structure" --overwrite > /dev/null
"$sphdisc" observe "$snap" --config "$scene" --out "$res/observe" --overwrite \
  --products line_profiles,doppler_map_fbp,overlays --map-pixels 128 > /dev/null
# Left out: the trailed spectra behind the map (an intermediate), the per-particle
# Mach selections (particles.csv holds them) and the folders' locks.
rm -f "$res/observe/trailed_spectra.fits" "$res/structure/radial_mach_selections.csv" \
  "$res/structure/.sphdisc.lock" "$res/observe/.sphdisc.lock"
# Up to the snapshot's time (a run still going has written rows beyond it): the
# diagnostics, and structure's copy of their accretion columns.
t=$(awk -F, '$1 == "time" { print $2 }' "$res/structure/summary.csv")
upto() { awk -F, -v t="$t" '/^#/ || $1 == "time" || $1 + 0 <= t + 1e-9' "$1"; }
upto "$run/diagnostics.csv" > "$res/diagnostics.csv"
upto "$res/structure/accretion.csv" > "$res/structure/accretion.csv.part"
mv "$res/structure/accretion.csv.part" "$res/structure/accretion.csv"
echo "$res: from $snap"
