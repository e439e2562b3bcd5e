#!/usr/bin/env bash
# The runs users wait on, measured back to back in one run on one machine
# (docs/performance.md, "Where users wait"): the paper's two models at its h with
# block steps (the viscous one with the RKL2 split), the U Gem tomogram by MEM and
# FBP, and the default scene on 1 and 2 threads. Prints one markdown table with
# wall and CPU (user + system) seconds of each command and the load before and
# after it: on a shared machine only the CPU column compares across rows.
# Usage: scripts/waiting_table.sh [BUILD_DIR] [SCRATCH_DIR]
#   (defaults: build in the repository, a fresh folder under /tmp)
# About 8 minutes of CPU on one core of the machine in docs/performance.md.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
scratch=${2:-$(mktemp -d "${TMPDIR:-/tmp}/waiting_table.XXXXXX")}
sphdisc=$build/apps/sphdisc
[ -x "$sphdisc" ] || { echo "waiting_table.sh: $sphdisc: not built (cmake --build $build --target sphdisc)" >&2; exit 2; }
export GOMP_SPINCOUNT=${GOMP_SPINCOUNT:-10000}
mkdir -p "$scratch"
rows=()
# run LABEL THREADS COMMAND...: times one command and keeps a table row.
run() {
  local label=$1 threads=$2; shift 2
  local before after
  before=$(cut -d' ' -f1 /proc/loadavg)
  OMP_NUM_THREADS=$threads /usr/bin/time -f '%e %U %S' -o "$scratch/time" "$@" > "$scratch/log" 2>&1 ||
    { echo "waiting_table.sh: $label failed:" >&2; tail -3 "$scratch/log" >&2; exit 1; }
  after=$(cut -d' ' -f1 /proc/loadavg)
  read -r wall user sys < "$scratch/time"
  rows+=("| $label | $threads | $wall | $(awk -v u="$user" -v s="$sys" 'BEGIN { printf "%.2f", u + s }') | $before -> $after |")
  echo "${rows[-1]}" >&2
}
block='time.stepping="block"'
run "lanzafame2003-inviscid.toml, h = 0.005, block steps, t = 22" 1 \
  "$sphdisc" simulate "$root/data/scenes/lanzafame2003-inviscid.toml" --out "$scratch/inviscid" --overwrite --quiet \
  --set "$block"
run "lanzafame2003-viscous.toml, same, RKL2 split viscosity" 1 \
  "$sphdisc" simulate "$root/data/scenes/lanzafame2003-viscous.toml" --out "$scratch/viscous" --overwrite --quiet \
  --set "$block" --set 'viscosity.integrator="rkl2"'
spectra=$root/data/observed/ugem99/ugem0all.fas
ugem=(--rest-wavelength 6562.8 --gamma 36 --q 0.35 --k1 107 --inclination 70)
run "tomogram U Gem (28 spectra), --method mem, 100 x 100" 1 \
  "$sphdisc" tomogram "$spectra" --method mem "${ugem[@]}" --out "$scratch/mem.fits" --overwrite
run "the same, --method fbp" 1 \
  "$sphdisc" tomogram "$spectra" --method fbp "${ugem[@]}" --out "$scratch/fbp.fits" --overwrite
for t in 1 2; do
  run "data/scenes/default.toml, t = 22" "$t" \
    "$sphdisc" simulate "$root/data/scenes/default.toml" --out "$scratch/default$t" --overwrite --quiet
done
echo
echo "$(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; $(date -u '+%Y-%m-%d %H:%M UTC');" \
  "revision $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown); GOMP_SPINCOUNT=$GOMP_SPINCOUNT"
echo
echo "| run | threads | wall s | CPU s | load (1 min) before -> after |"
echo "|---|---|---|---|---|"
printf '%s\n' "${rows[@]}"
echo
echo "outputs: $scratch"
