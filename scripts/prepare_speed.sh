#!/usr/bin/env bash
# Speed and peak memory of `ptp prepare` (docs/stream.md "Its speed"): each mesh at 1024x768, 45 deg,
# default D_min (eq. 15), the default edge refinement; per mesh the UTS triangles, the wall and
# CPU seconds (all threads) of the whole run and of each stage (prepare.seconds /
# prepare.cpu_seconds), the main thread's CPU seconds of each stage (prepare.main_thread_cpu_seconds:
# near the stage's CPU seconds, the stage ran on one core), UTS triangles per wall and per CPU
# second, the peak RSS and the .uts sha256
# (to check a speed change kept the output byte for byte). On a shared machine the wall times are
# upper bounds; the CPU seconds are the steadier figure.
# Usage: scripts/prepare_speed.sh [build/ptp] [../shared/meshes] [outdir]
# MESHES="a.obj b.ply" picks meshes (default: bunny, teapot, sibenik).
set -euo pipefail
source "$(dirname "$0")/mesh_args.sh" "$@"
list="${MESHES:-stanford_bunny.obj utah_teapot.obj sibenik.ply}"
for f in $list; do
  src="$meshes/$f"
  if [[ "$f" == *.gz ]]; then src="$out/${f%.gz}"; gzip -dc "$meshes/$f" > "$src"; fi
  name="${f%%.*}"
  /usr/bin/time -f "%e %U %S %M" -o "$out/$name.time" \
    "$ptp" prepare --mesh "$src" --width 1024 --height 768 --quiet -o "$out/$name.uts" --json "$out/$name.json"
  sha256sum "$out/$name.uts" | cut -c1-16 > "$out/$name.sha"
  rm -f "$out/$name.uts"
  [[ "$f" == *.gz ]] && rm -f "$src"
done
python3 - "$out" $list <<'PY'
import json, sys, os
out = sys.argv[1]
stage_names = ("load", "refine", "quantise", "encode", "write", "summary")
print("| mesh | UTS tris | wall s | CPU s | CPU s: %s | main thread | 10^6 tris / wall s | 10^6 tris / CPU s | peak RSS MB (B/tri) | .uts sha256 |" % " / ".join(stage_names))
print("|---|---:|---:|---:|---|---|---:|---:|---:|---|")
for f in sys.argv[2:]:
    name = f.split(".")[0]
    j = json.load(open(os.path.join(out, name + ".json")))
    wall, user, sys_, rss_kb = open(os.path.join(out, name + ".time")).read().split()[-4:]
    cpu = float(user) + float(sys_)
    n = j["uts"]["triangles"]
    c = j["prepare"]["cpu_seconds"]
    stages = " / ".join("%.2f" % c.get(k, 0.0) for k in stage_names)
    m = j["prepare"].get("main_thread_cpu_seconds", {})
    main = " / ".join("%.2f" % m.get(k, 0.0) for k in stage_names)
    rss = int(rss_kb) * 1024
    sha = open(os.path.join(out, name + ".sha")).read().strip()
    print("| %s | %d | %.1f | %.1f | %s | %s | %.2f | %.2f | %d (%.0f) | %s |" % (
        name, n, float(wall), cpu, stages, main, n / float(wall) / 1e6, n / cpu / 1e6, rss / 2**20, rss / n, sha))
PY
