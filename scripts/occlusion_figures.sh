#!/usr/bin/env bash
# Issue 16's figures: occlusion culling on and off for sibenik, sponza and conference from outside
# (render's default camera) and inside, and the knots-and-bunny scene along its camera path, at
# 1024x768 over AGP 8x and PCIe x16 (tlm). "first" is a first frame (the occluder pass), "next" the
# same view again (pass 1 from the previous frame's read-back).
# Usage: scripts/occlusion_figures.sh [BUILD_DIR] [WORK_DIR] > table.md
# WORK_DIR keeps the prepared .uts files (about 5 min for the three meshes here) and the JSON.
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}
W=${2:-/tmp/ptp_occlusion}
PTP="$B/ptp"
[ -x "$PTP" ] || { echo "build first: bash scripts/build.sh" >&2; exit 1; }
mkdir -p "$W"
M=../shared/meshes
for m in sibenik.ply sponza_dabrovic.obj.gz conference.ply.gz; do
  n=${m%%.*}
  [ -f "$W/$n.uts" ] && continue
  src="$M/$m"
  if [[ $m == *.gz ]]; then gunzip -c "$M/$m" > "$W/${m%.gz}"; src="$W/${m%.gz}"; fi
  "$PTP" prepare --mesh "$src" -o "$W/$n.uts" --width 1024 --height 768 --quiet
done
run() {  # name extra...
  local name=$1; shift
  for bus in agp8x pcie16; do
    "$PTP" render "$@" --model tlm --bus $bus --width 1024 --height 768 --png '' --frames 2 --occlusion --json "$W/${name}_${bus}_on.json" --quiet > /dev/null
    "$PTP" render "$@" --model tlm --bus $bus --width 1024 --height 768 --png '' --no-occlusion --json "$W/${name}_${bus}_off.json" --quiet > /dev/null
  done
}
run sibenik_out --uts "$W/sibenik.uts"
run sibenik_in --uts "$W/sibenik.uts" --eye -12,-8,0 --look-at 10,-8,0
run sponza_out --uts "$W/sponza_dabrovic.uts"
run sponza_in --uts "$W/sponza_dabrovic.uts" --eye -10,2,0 --look-at 10,4,0
run conference_out --uts "$W/conference.uts"
run conference_in --uts "$W/conference.uts" --eye 300,300,-200 --look-at 1500,200,-193
for bus in agp8x pcie16; do
  "$PTP" render --scene scripts/scenes/knots_and_bunny.json --model tlm --bus $bus --width 1024 --height 768 --png '' --occlusion --json "$W/path_${bus}_on.json" --quiet > /dev/null
  "$PTP" render --scene scripts/scenes/knots_and_bunny.json --model tlm --bus $bus --width 1024 --height 768 --png '' --no-occlusion --json "$W/path_${bus}_off.json" --quiet > /dev/null
done
python3 scripts/occlusion_table.py "$W"
