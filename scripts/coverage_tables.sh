#!/usr/bin/env bash
# Issue 13's tables: every shared mesh, both coverage modes, at N_sub 1, 4, 16 and 64, each frame
# against the exact UTS (Embree on the processor's own rays: `ptp render --reference exact-uts`).
#   scripts/coverage_tables.sh [OUT_DIR] [WIDTH] [HEIGHT] [NSUB_LIST] [BUILD_DIR]
# defaults: cov_tables 256 192 "1 4 16 64" build. Meshes: ../shared/meshes/*.{obj,ply,off,stl}
# (the .gz ones decompressed into OUT_DIR, never into the repository) and the default scene.
# Writes OUT_DIR/coverage.csv and OUT_DIR/coverage.md (a markdown table), one JSON per run.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-cov_tables}
W=${2:-256}
H=${3:-192}
NSUBS=${4:-"1 4 16 64"}
B=${5:-build}
MESHES=${PTP_MESH_DIR:-../shared/meshes}
[ -x "$B/ptp" ] || { echo "coverage_tables: $B/ptp not built" >&2; exit 2; }
mkdir -p "$OUT"
scenes=(default)
for f in "$MESHES"/*; do
  case "$f" in
    *.gz) g="$OUT/$(basename "${f%.gz}")"; [ -f "$g" ] || gzip -dc "$f" > "$g"; scenes+=("$g") ;;
    *.obj|*.ply|*.off|*.stl) scenes+=("$f") ;;
  esac
done
for s in "${scenes[@]}"; do
  name=$(basename "$s"); name=${name%.*}
  for n in $NSUBS; do
    for c in bbox exact; do
      j="$OUT/${name}_n${n}_${c}.json"
      [ -s "$j" ] && continue
      args=(render --width "$W" --height "$H" --supersample "$n" --coverage "$c" --reference exact-uts
            --png "" --json "$j" --quiet --threads 2)
      [ "$s" = default ] || args+=(--mesh "$s")
      if ! "$B/ptp" "${args[@]}" 2> "$OUT/${name}_n${n}_${c}.err"; then
        echo "coverage_tables: $name N_sub $n $c failed: $(head -c 300 "$OUT/${name}_n${n}_${c}.err")" >&2
      fi
    done
  done
done
python3 - "$OUT" <<'PY'
import glob, json, os, sys
out = sys.argv[1]
rows = []
for f in sorted(glob.glob(os.path.join(out, "*_n*_*.json"))):
    j = json.load(open(f))
    m = j["reference"]["metrics_model_vs_reference"]
    c = m["coverage"]
    rows.append(dict(scene=os.path.basename(f).rsplit("_n", 1)[0], nsub=j["supersample"], mode=j["coverage"],
                     uts=j["uts"]["triangles"], hit_ref=c["hit_b"], only_model=c["only_a"], only_ref=c["only_b"],
                     holes=c["holes_inside"], extra_pct=100.0 * c["only_a_fraction_of_b"],
                     beyond_lmax_pct=100.0 * m["depth_beyond_lmax"]["fraction_of_both"],
                     within_lmax_pct=100.0 * (1 - m["depth_beyond_lmax"]["fraction_of_both"]),
                     split=j["triangles_split"], children=j["split_children"], limited=j["split_limited"],
                     rejected=j["exact_rejected"], model_s=j["model_seconds"],
                     sil_mean=m["silhouette_px"]["a_to_b"]["mean"], normal_mean=m["normal_two_sided_deg"]["mean"]))
rows.sort(key=lambda r: (r["scene"], r["nsub"], r["mode"]))
keys = list(rows[0].keys()) if rows else []
with open(os.path.join(out, "coverage.csv"), "w") as fh:
    fh.write(",".join(keys) + "\n")
    for r in rows: fh.write(",".join(str(r[k]) for k in keys) + "\n")
with open(os.path.join(out, "coverage.md"), "w") as fh:
    fh.write("| scene | N_sub | mode | UTS triangles | ref hits | holes inside | only model (extra %) | only ref | |Δdepth| > L_max | split → children (limited) | model s |\n")
    fh.write("|---|---|---|---|---|---|---|---|---|---|---|\n")
    for r in rows:
        fh.write(f"| {r['scene']} | {r['nsub']} | {r['mode']} | {r['uts']:,} | {r['hit_ref']:,} | {r['holes']} | "
                 f"{r['only_model']} ({r['extra_pct']:.3f} %) | {r['only_ref']} | {r['beyond_lmax_pct']:.3f} % | "
                 f"{r['split']:,} → {r['children']:,} ({r['limited']}) | {r['model_s']:.3f} |\n")
print(open(os.path.join(out, "coverage.md")).read())
PY
