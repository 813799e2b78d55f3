#!/usr/bin/env bash
# Bits per triangle of the encoded stream on the shared meshes (docs/stream.md "Where the bits
# go"): `ptp prepare` of each mesh at 1024x768 and 320x240 (45 deg, default D_min = eq. 15), and
# per run the payload bits per triangle, the input packets' bits per triangle (the real bytes the
# processor's port takes: chunk descriptors, the chunks' words and their padding to 128-bit beats,
# the end packet) and the payload by field.
# Usage: scripts/stream_bits.sh [build/ptp] [../shared/meshes] [outdir]
# MESHES="a.obj b.ply" picks meshes (default: every shared mesh); SIZES="1024x768 320x240";
# METHOD=grid measures the near-equilateral UTS instead of the default edge refinement.
set -euo pipefail
source "$(dirname "$0")/mesh_args.sh" "$@"
method="${METHOD:-refine}"
list="${MESHES:-$(cd "$meshes" && ls *.obj *.ply *.gz)}"
for f in $list; do
  src="$meshes/$f"
  if [[ "$f" == *.gz ]]; then src="$out/${f%.gz}"; gzip -dc "$meshes/$f" > "$src"; fi
  for size in ${SIZES:-1024x768 320x240}; do
    name="${f%%.*}_$size"
    "$ptp" prepare --mesh "$src" --width "${size%x*}" --height "${size#*x}" --uts-method "$method" --quiet \
      -o "$out/$name.uts" --json "$out/$name.json" > /dev/null
    rm -f "$out/$name.uts"
  done
  [[ "$f" == *.gz ]] && rm -f "$src"
done
python3 - "$out" <<'PY'
import json, sys, glob, os
out = sys.argv[1]
print("| mesh | view | UTS tris | mean strip | residual widths, reuse word | payload bits/tri | packet bits/tri | strip header | V1 | V2, V3 | attached | swap | class code | residuals | reuse | descriptors | padding |")
print("|---|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for j in sorted(glob.glob(os.path.join(out, "*.json"))):
    s = json.load(open(j))["uts"]["stream"]; b = s["bits_per_triangle_by_field"]
    name, view = os.path.basename(j)[:-5].rsplit("_", 1)
    print("| %s | %s | %d | %.1f | %s | %.2f | **%.2f** | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |" % (
        name, view, s["payload_bits"] / b["payload"], s["mean_strip_triangles"], "/".join(map(str, s["residual_widths"])) + " r%d" % s.get("reuse_code", 4),
        b["payload"], b["packets"], b["strip_header"], b["first_vertex"], b["start_offsets"], b.get("attached_starts", 0.0), b["swap"],
        b["class_code"], b["residuals"], b.get("reuse", 0.0), b["packet_descriptors"], b["packet_padding"]))
PY
echo "outputs in $out"
