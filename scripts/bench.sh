#!/usr/bin/env bash
# Run time against error on the real meshes (docs/opcount.md, "run time against error"):
# `ptp bench` per scene at 1024x768 (N_sub 1, 4, 16; M 8, 16, 32, 64; fast, tlm, and the cycle
# model at N_sub 1 only: it simulates ~2 M triangles/s), then every scene once more at 256x192 with
# N_sub 64 (a 1024x768 frame at N_sub 64 holds 50 M samples per buffer, several GB) and the cycle
# model up to N_sub 16. Each run writes its own directory, so a run cut short keeps the finished
# scenes; the tables are concatenated into OUT/bench.md and OUT/bench.csv at the end.
#
# usage: scripts/bench.sh [OUT] [PTP]   (OUT default bench-out, PTP default build/ptp)
#        COVERAGE=bbox,exact scripts/bench.sh ...   (the coverage modes of the models; default bbox)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-bench-out}"
ptp="${2:-$here/build/ptp}"
meshes="$here/../shared/meshes"
scenes=(human_smplx_neutral.obj airplane_yahoojapan.obj stanford_happy_buddha_100k.obj stanford_bunny.obj)
mkdir -p "$out"
[ -x "$ptp" ] || { echo "bench.sh: no ptp binary at $ptp (build first: scripts/build.sh)" >&2; exit 2; }

run() {  # name, then ptp bench arguments
  local name="$1"; shift
  echo "== $name: $*" >&2
  local t0=$SECONDS
  if "$ptp" bench --quiet --coverage "${COVERAGE:-bbox}" --out "$out/$name" "$@"; then
    echo "   $name: $((SECONDS - t0)) s" >&2
  else
    echo "   $name: FAILED after $((SECONDS - t0)) s" >&2
  fi
}

for s in "${scenes[@]}"; do
  run "${s%%.*}_1024" --scenes "$meshes/$s" --width 1024 --height 768 --supersample 1,4,16 --m 8,16,32,64 \
      --models fast,tlm,cycle --cycle-max-nsub 1
done
for s in "${scenes[@]}"; do
  run "${s%%.*}_256" --scenes "$meshes/$s" --width 256 --height 192 --supersample 1,4,16,64 --m 32 \
      --models fast,tlm,cycle --cycle-max-nsub 16
done

# one table and one CSV over every finished run
first=1
: > "$out/bench.csv.tmp"
: > "$out/bench.md.tmp"
for d in "$out"/*/; do
  [ -f "$d/bench.csv" ] || continue
  if [ $first = 1 ]; then
    cat "$d/bench.csv" >> "$out/bench.csv.tmp"
    cat "$d/bench.md" >> "$out/bench.md.tmp"
    first=0
  else
    tail -n +2 "$d/bench.csv" >> "$out/bench.csv.tmp"
    tail -n +3 "$d/bench.md" >> "$out/bench.md.tmp"
  fi
done
mv "$out/bench.csv.tmp" "$out/bench.csv"
mv "$out/bench.md.tmp" "$out/bench.md"
echo "bench.sh: $out/bench.md, $out/bench.csv, per-run directories with PNGs" >&2
