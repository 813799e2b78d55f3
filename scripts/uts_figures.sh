#!/usr/bin/env bash
# Prepares every shared mesh as a UTS at the D_min where it fills the screen (eq. 15; 1024x768,
# 45 deg) and prints the figures of the host issue as a Markdown table: input and UTS triangles,
# the eq. (19) estimate, bits per triangle, strips, preparation time, quantisation error; then
# peak RSS of prepare and render for the SMPL-X human at D_min = 2 m with N_sub = 16.
# Usage: scripts/uts_figures.sh [build/ptp] [../shared/meshes] [outdir]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
ptp="${1:-$here/build/ptp}"
meshes="${2:-$here/../shared/meshes}"
out="${3:-$(mktemp -d)}"
mkdir -p "$out"
for f in "$meshes"/*.obj "$meshes"/*.ply "$meshes"/*.gz; do
  name=$(basename "$f")
  src="$f"
  if [[ "$name" == *.gz ]]; then src="$out/${name%.gz}"; gzip -dc "$f" > "$src"; fi
  "$ptp" prepare --mesh "$src" -o "$out/${name%%.*}.uts" --json "$out/${name%%.*}.json" > /dev/null
  [[ "$name" == *.gz ]] && rm -f "$src"
done
python3 - "$out" <<'PY'
import json, sys, glob, os
rows = []
for j in sorted(glob.glob(os.path.join(sys.argv[1], "*.json"))):
    d = json.load(open(j)); u = d["uts"]; s = u["stream"]
    rows.append((os.path.basename(d["scene"]), u["input_triangles"], u["triangles"], u["n_t_eq19"],
                 s["bits_per_triangle"], s["strips"], s["mean_strip_triangles"], s["restarts_offset"],
                 u["prep_seconds"], u["quantisation_max_error_l_max"], u["quantisation_rms_error_l_max"],
                 u["d_min"], u["longest_edge_over_l_max"]))
print("| mesh | input tris | UTS tris | eq. 19 | bits/tri | strips | mean strip | offset restarts | prep s | quant max / L_max | quant RMS / L_max | D_min | longest edge / L_max |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for r in rows:
    print("| %s | %d | %d | %.3g | %.2f | %d | %.1f | %d | %.2f | %.4f | %.4f | %.4g | %.3f |" % r)
PY
# Memory: the human at D_min = 2 m, 800x600, N_sub = 16
h="$meshes/human_smplx_neutral.obj"
/usr/bin/time -f "prepare human D_min=2: peak RSS %M KiB, %e s" "$ptp" prepare --mesh "$h" --dmin 2 --width 800 --height 600 -o "$out/human2.uts" > "$out/human2.txt"
grep -E "uts.triangles|bits_per_triangle|bytes_in_memory" "$out/human2.txt"
/usr/bin/time -f "render  human D_min=2 N_sub=16: peak RSS %M KiB, %e s" "$ptp" render --uts "$out/human2.uts" --width 800 --height 600 --supersample 16 --png "$out/human2.png" > "$out/human2_render.txt"
grep -E "samples_total|triangles_processed|model_seconds" "$out/human2_render.txt"
echo "outputs in $out"
