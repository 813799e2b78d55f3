#!/usr/bin/env bash
# Issue 8's figures: triangles and bytes sent with each skip on and off, frame time over PCIe x16
# (tlm), against Table 2's N_T^max, for the human and the aircraft at the paper's distances and
# for a view that shows only part of the object. Usage: scripts/skip_figures.sh [BUILD_DIR] > table.md
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}
PTP="$B/ptp"
[ -x "$PTP" ] || { echo "build first: bash scripts/build.sh" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "| scene | D, m | N_sub | view | skips | level | triangles sent | of stream | sent % | bytes sent | processed (after splits) | frame ms (pcie16) | Table 2 N_T^max |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
run() {  # name scene dist nsub view ntmax extra...
  local name=$1 scene=$2 dist=$3 nsub=$4 view=$5 ntmax=$6; shift 6
  for skips in "on" "no-backface" "no-cull"; do
    local flags=()
    [ "$skips" = "no-backface" ] && flags=(--no-backface)
    [ "$skips" = "no-cull" ] && flags=(--no-cull)
    "$PTP" render --scene "$scene" --supersample "$nsub" --levels 3 --model tlm --bus pcie16 --png "" \
      --json "$tmp/j.json" --quiet "$@" "${flags[@]}"
    python3 - "$tmp/j.json" "$name" "$dist" "$nsub" "$view" "$skips" "$ntmax" <<'PY'
import json, sys
j = json.load(open(sys.argv[1])); _, _, name, dist, nsub, view, skips, ntmax = sys.argv
c = j["cull"]; o = j["objects"][0]
print(f"| {name} | {dist} | {nsub} | {view} | {skips} | {o['level']} | {j['triangles_in']:,} | {c['triangles_stream']:,} | "
      f"{100*j['triangles_in']/max(1,o['level0_triangles']):.1f} | {c['stream_bytes_sent']:,} | {j['triangles_processed']:,} | "
      f"{1000*j['frame_seconds']:.2f} | {ntmax} |")
PY
  done
}
H=scripts/scenes/human.json
A=scripts/scenes/aircraft.json
# Eyes on +z in front of the object's box (the default camera is at D_min from the box's front face).
run human "$H" 2 1 whole 1.1e6
run human "$H" 2 4 whole 4.4e6
run human "$H" 5 4 whole 1.1e6 --eye 0,0.9,5.2 --view 0,0,-1
run human "$H" 10 1 whole 1.1e6 --eye 0,0.9,10.18 --view 0,0,-1   # beyond Table 2: levels of detail
run human "$H" 2 1 quarter 1.1e6 --eye 0.9,1.8,2.18 --view 0,0,-1
run aircraft "$A" 20 1 whole 4.2e6
run aircraft "$A" 45 4 whole 4.2e6 --eye -0.87,5.16,60.7 --view 0,0,-1
run aircraft "$A" 90 16 whole 4.2e6 --eye -0.87,5.16,105.7 --view 0,0,-1
run aircraft "$A" 90 1 whole 4.2e6 --eye -0.87,5.16,105.7 --view 0,0,-1   # beyond Table 2: levels
run aircraft "$A" 20 1 quarter 4.2e6 --eye 16.5,9,35.7 --view 0,0,-1
