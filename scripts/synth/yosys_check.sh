#!/bin/bash
# CTest rtl.yosys: Yosys 0.55 (npm @yowasp/yosys; scripts/install-deps.sh installs it) synthesises
# every hw/rtl/*.sv (scripts/synth/cost.sh: generic `synth`, `stat -tech cmos`, `ltp -noff`); any
# Yosys error fails. Each design's measured row is then held against the row of the same design in
# docs/hw.md's cost table (the line `| \`DESIGN\` | ...`): coarse multipliers and dividers exactly,
# gate cells, flip-flop bits, transistors and logic depth within TOL_PCT percent (default 2; Yosys
# is pinned, so a change means the RTL changed). A design without a row fails: measure it and add it.
# A design whose row says `| \`DESIGN\` | not read by Yosys 0.55: WHY |` (none since the K = 2
# dispatcher and writer have named unit ports and scalar per-unit registers, 14g) must still be
# rejected by Yosys; once Yosys reads it the check fails, asking for its measured row.
# Exit 77 (CTest SKIP_RETURN_CODE) only when Yosys or nodejs is absent.
# Usage: scripts/synth/yosys_check.sh [REPO_ROOT]     (YOSYS_NPM_DIR: default ~/.cache/ptp-yosys)
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=${1:-$(cd "$HERE/../.." && pwd)}
TOL=${TOL_PCT:-2}
export YOSYS_NPM_DIR=${YOSYS_NPM_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/ptp-yosys}
if ! command -v node >/dev/null || [ ! -f "$YOSYS_NPM_DIR/node_modules/@yowasp/yosys/gen/bundle.js" ]; then
  echo "rtl.yosys: SKIPPED: no Yosys (npm @yowasp/yosys in $YOSYS_NPM_DIR, run by nodejs): bash scripts/install-deps.sh installs it"
  exit 77
fi
shopt -s nullglob
all=("$ROOT"/hw/rtl/*.sv)
[ ${#all[@]} -gt 0 ] || { echo "rtl.yosys: no hw/rtl/*.sv" >&2; exit 1; }
files=(); unread=()
for f in "${all[@]}"; do
  b=$(basename "$f" .sv)
  if grep -qE "^\| \`$b\` \| not read by Yosys" "$ROOT/docs/hw.md"; then unread+=("$f"); else files+=("$f"); fi
done
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for f in ${unread[@]+"${unread[@]}"}; do
  b=$(basename "$f" .sv)
  if COST_DIR="$out/unread" "$HERE/cost.sh" "$f" > /dev/null 2> "$out/$b.err"; then
    echo "rtl.yosys: $b: docs/hw.md says Yosys does not read it, but Yosys synthesised it: measure it and replace the row"
    exit 1
  fi
  echo "rtl.yosys: $b: still not read by Yosys, as docs/hw.md says ($(grep -m1 ERROR "$out/$b.err" | sed 's/^ *//'))"
done
[ ${#files[@]} -gt 0 ] || { echo "rtl.yosys: no design Yosys reads"; exit 0; }
t0=$(date +%s)
# The Fig. 3 blocks, the stream decoder and the frame-buffer writer: read, elaborated and their multipliers and dividers
# counted (the coarse pass); their gate-level rows in docs/hw.md are scripts/synth/cost.sh's (minutes of CPU a block,
# which would take the suite past its 15 minutes), not re-measured here.
export COST_COARSE_ONLY=${COST_COARSE_ONLY-vertex_unit index_unit splitter tn_unit fact_unit decoder fb_writer fb_writer_k2}
# Top (K = 1 and 2): read and elaborated only (its coarse pass is the blocks' together, minutes of CPU); its row in
# docs/hw.md is cost.sh's, measured outside CTest.
export COST_FRONTEND_ONLY=${COST_FRONTEND_ONLY-top top_k2}
# The splitter's coarse pass without the SAT-based resource sharing (`share` took minutes of CPU on
# it: docs/hw.md), so its multipliers and dividers are counted unshared.
export COST_NOSHARE=${COST_NOSHARE-splitter}
COST_DIR="$out" "$HERE/cost.sh" "${files[@]}" | tee "$out/table.md"
echo "rtl.yosys: Yosys synthesised ${#files[@]} files in $(( $(date +%s) - t0 )) s"
python3 - "$out/table.md" "$ROOT/docs/hw.md" "$TOL" <<'PY'
import re, sys
measured, docs, tol = sys.argv[1], sys.argv[2], float(sys.argv[3])
def rows(path):
    r = {}
    for line in open(path, encoding="utf-8"):
        m = re.match(r"^\|\s*`?([A-Za-z0-9_]+)`?\s*\|((?:[^|]*\|){6})\s*$", line.strip())
        if m:
            vals = [c.strip().replace(",", "").rstrip("+") for c in m.group(2).split("|")[:6]]
            if all(re.fullmatch(r"\d+|-", v) for v in vals) and re.fullmatch(r"\d+", vals[0]):
                r[m.group(1)] = [int(v) if v != "-" else None for v in vals]
    return r
got, want = rows(measured), rows(docs)
names = ["$mul/$macc", "$div/$mod", "gate cells", "flip-flop bits", "transistors", "logic depth"]
bad = 0
for d, g in got.items():
    if d not in want:
        print(f"rtl.yosys: {d}: no row `| `{d}` | ...` in docs/hw.md's cost table: add the measured row")
        bad = 1
        continue
    w = want[d]
    for k, (a, b) in enumerate(zip(g, w)):
        if a is None:  # not measured here (the coarse pass only)
            continue
        ok = b is not None and (a == b if k < 2 else abs(a - b) <= tol / 100 * b)
        if not ok:
            print(f"rtl.yosys: {d}: {names[k]} measured {a}, docs/hw.md says {b} (tolerance {'0' if k < 2 else tol} %)")
            bad = 1
if not got:
    print("rtl.yosys: no design measured"); bad = 1
if not bad:
    print(f"rtl.yosys: {len(got)} designs match docs/hw.md's cost table (within {tol} %)")
sys.exit(bad)
PY
