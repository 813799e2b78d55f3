#!/bin/bash
# iCE40 fit and Fmax of hw/rtl/ray_index.sv: Yosys 0.55 (npm, scripts/synth/yosys.mjs) synth_ice40 on
# the design inside scripts/synth/ice40_wrap.sv (pins: a shift register in, a fold out), then
# Debian's nextpnr-ice40 (apt-get install nextpnr-ice40) on an HX8K (ct256).
#   YOSYS_NPM_DIR=DIR scripts/synth/fmax_ice40.sh [OUT_DIR]
# Prints the logic cells used and nextpnr's "Max frequency for clock". ($scopeinfo cells, which Yosys 0.55
# keeps for the flattened hierarchy, are deleted first: nextpnr 0.4 has no place for them.)
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
OUT=${1:-$(mktemp -d)}
mkdir -p "$OUT"
command -v nextpnr-ice40 >/dev/null || { echo "fmax_ice40.sh: nextpnr-ice40 not found (apt-get install nextpnr-ice40)" >&2; exit 2; }
cd "$OUT"
printf 'read_verilog -sv ray_index.sv ice40_wrap.sv\nsynth_ice40 -top ice40_wrap\ndelete t:$scopeinfo\nwrite_json wrap.json\ntee -q -o ice40_stat.txt stat\n' > ice40.ys
node "$HERE/yosys.mjs" ice40.ys "$ROOT/hw/rtl/ray_index.sv" "$HERE/ice40_wrap.sv" > yosys.log 2>&1 ||
  { tail -20 yosys.log >&2; exit 1; }
nextpnr-ice40 --hx8k --package ct256 --json wrap.json --freq 12 --seed 1 --timing-allow-fail > nextpnr.log 2>nextpnr-ice40 --hx8k --package ct256 --json wrap.json --freq 12 --seed 1 > nextpnr.log 2>&1 ||1 ||
  { tail -20 nextpnr.log >&2; exit 1; }
grep -E "SB_LUT4|SB_CARRY|SB_DFF" ice40_stat.txt
grep -E "ICESTORM_LC:" nextpnr.log | tail -1
grep -E "Max frequency for clock" nextpnr.log | tail -1
