#!/usr/bin/env bash
# Prepares every shared mesh as a UTS at the D_min where it fills the screen (eq. 15; 1024x768,
# 45 deg; docs/stream.md "Measured") and prints the table of docs/stream.md: input and UTS
# triangles, the eq. (19) estimate and the ratio, longest edge / L_max, bits per triangle, how the
# UTS was built (remesh+grid, or the edge-refinement fallback), prepare wall time and peak RSS;
# then the same for the SMPL-X human at the Table 2 settings (D_min = 2 m, 800x600).
# DISTANCE=N also builds today's edge refinement of each mesh and reports the two-sided sampled
# distance between the two surfaces (N samples each way; slow).
# ACCURACY=1 also renders each mesh at 320x240 against the truth (ptp render --compare truth,
# docs/accuracy.md) and reports the samples lost (hit by the truth, missed by the UTS), the holes
# inside among them and the mean normal error.
# METHOD=refine measures the edge refinement (the default of ptp prepare) instead of the grid.
# Usage: scripts/uts_figures.sh [build/ptp] [../shared/meshes] [outdir]
set -euo pipefail
source "$(dirname "$0")/mesh_args.sh" "$@"
extra=(--uts-method "${METHOD:-grid}")
[[ -n "${DISTANCE:-}" ]] && extra+=(--distance-samples "$DISTANCE")
run() {  # run NAME SRC ARGS...: prepare, with wall and peak RSS from /usr/bin/time
  local name="$1" src="$2"; shift 2
  /usr/bin/time -f "%e %M" -o "$out/$name.time" "$ptp" prepare --mesh "$src" -o "$out/$name.uts" \
    --json "$out/$name.json" "${extra[@]}" "$@" > /dev/null
}
shopt -s nullglob  # a folder with only some of the formats (a few meshes while iterating)
for f in "$meshes"/*.obj "$meshes"/*.ply "$meshes"/*.gz; do
  name=$(basename "$f")
  src="$f"
  if [[ "$name" == *.gz ]]; then src="$out/${name%.gz}"; gzip -dc "$f" > "$src"; fi
  run "${name%%.*}" "$src"
  if [[ -n "${ACCURACY:-}" ]]; then
    "$ptp" render --mesh "$src" --width 320 --height 240 --uts-method "${METHOD:-grid}" --compare truth \
      --json "$out/${name%%.*}.acc" > /dev/null
  fi
  [[ "$name" == *.gz ]] && rm -f "$src"
  rm -f "$out/${name%%.*}.uts"
done
run table2_human_smplx "$meshes/human_smplx_neutral.obj" --dmin 2 --width 800 --height 600
rm -f "$out/table2_human_smplx.uts"
python3 - "$out" <<'PY'
import json, sys, glob, os
out = sys.argv[1]
print("| mesh | input tris | UTS tris | eq. 19 | ratio | longest edge / L_max | bits/tri | built by | n (mean) | prepare s | peak RSS MB | bytes/UTS tri | distance to refined (max, p99.9, mean) / L_max | 320x240 vs truth: lost (holes inside), normal mean deg |")
print("|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---|---|")
for j in sorted(glob.glob(os.path.join(out, "*.json"))):
    d = json.load(open(j)); u = d["uts"]; s = u["stream"]; b = u.get("build", {})
    wall, rss_kb = open(j[:-5] + ".time").read().split()[-2:]
    rss = float(rss_kb) * 1024
    how = b.get("method", "")
    if "fallback_reason" in b: how += " (" + b["fallback_reason"] + ")"
    dist = ""
    if "distance_to_refined" in d:
        t = d["distance_to_refined"]
        dist = "%.3f, %.3f, %.4f" % (t["two_sided_max_l_max"], max(t["uts_to_refined_p999_l_max"], t["refined_to_uts_p999_l_max"]),
                                     max(t["uts_to_refined_mean_l_max"], t["refined_to_uts_mean_l_max"]))
    acc = ""
    if os.path.exists(j[:-5] + ".acc"):
        c = json.load(open(j[:-5] + ".acc"))["compare"]["metrics"]
        acc = "%d (%d), %.2f" % (c["coverage"]["only_b"], c["coverage"]["holes_inside"], c["normal_deg"]["mean"])
    n = "%d" % b.get("grid_n", 0)
    if b.get("grid_n_mean"): n = "%d (%.1f)" % (b["grid_n"], b["grid_n_mean"])
    name = os.path.basename(j)[:-5]
    print("| %s | %d | %d | %.3g | %.2f | %.3f | %.2f | %s | %s | %.1f | %.0f | %.0f | %s | %s |" % (
        name, u["input_triangles"], u["triangles"], u["n_t_eq19"], u["triangles"] / u["n_t_eq19"],
        u["longest_edge_over_l_max"], s["bits_per_triangle"], how, n, u["prep_seconds"],
        rss / 1e6, rss / max(1, u["triangles"]), dist, acc))
PY
echo "outputs in $out"
