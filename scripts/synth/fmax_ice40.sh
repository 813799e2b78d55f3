#!/bin/bash
# iCE40 fit and Fmax of a design of hw/rtl/: Yosys 0.55 (npm, scripts/synth/yosys.mjs) synth_ice40 on
# the design inside a pin wrapper (a shift register in, a fold out: scripts/synth/ice40_wrap.sv for
# ray_index, ice40_wrap_pipe.sv for ray_index_pipeP, for a Fig. 3 block the one ice40_wrap_gen.py
# writes from its ports; fb_bank with ice40_fb_bank_ram.sv, its macro's interface on 2^10 words of
# block RAM, in place of the 2^18-word macro), then Debian's nextpnr-ice40
# (apt-get install nextpnr-ice40) on an HX8K (ct256), seed 1, --freq FREQ MHz asked (default 12).
#   YOSYS_NPM_DIR=DIR scripts/synth/fmax_ice40.sh [DESIGN] [OUT_DIR]      (DESIGN default ray_index)
# Prints the logic cells used and nextpnr's "Max frequency for clock". ($scopeinfo cells, which Yosys 0.55
# keeps for the flattened hierarchy, are deleted first: nextpnr 0.4 has no place for them.)
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
DESIGN=${1:-ray_index}
OUT=${2:-$(mktemp -d)}
FREQ=${FREQ:-12}
[ -f "$ROOT/hw/rtl/$DESIGN.sv" ] || { echo "fmax_ice40.sh: no hw/rtl/$DESIGN.sv (scripts/synth.sh $DESIGN)" >&2; exit 2; }
mkdir -p "$OUT"
WDIR=$HERE
case "$DESIGN" in
  ray_index) WRAP=ice40_wrap.sv ;;
  ray_index_pipe*) WRAP=ice40_wrap_pipe.sv ;;
  # any other design (a Fig. 3 block): the wrapper generated from its ports
  *) WRAP=ice40_wrap_gen.sv; WDIR=$OUT; python3 "$HERE/ice40_wrap_gen.py" "$ROOT/hw/rtl/$DESIGN.sv" > "$OUT/$WRAP" ;;
esac
# a memory macro the design instantiates: its iCE40 stand-in (a block RAM of the macro's interface)
EXTRA=()
case "$DESIGN" in fb_bank) EXTRA=("$HERE/ice40_fb_bank_ram.sv") ;; esac
command -v nextpnr-ice40 >/dev/null || { echo "fmax_ice40.sh: nextpnr-ice40 not found (apt-get install nextpnr-ice40)" >&2; exit 2; }
cd "$OUT"
extra_names=""; for e in ${EXTRA[@]+"${EXTRA[@]}"}; do extra_names+=" $(basename "$e")"; done
printf 'read_verilog -sv %s.sv %s%s\nsynth_ice40 -top ice40_wrap\ndelete t:$scopeinfo\nwrite_json wrap.json\ntee -q -o ice40_stat.txt stat\n' "$DESIGN" "$WRAP" "$extra_names" > ice40.ys
node "$HERE/yosys.mjs" ice40.ys "$ROOT/hw/rtl/$DESIGN.sv" "$WDIR/$WRAP" ${EXTRA[@]+"${EXTRA[@]}"} > yosys.log 2>&1 ||
  { tail -20 yosys.log >&2; exit 1; }
# --timing-allow-fail: a design slower than FREQ is reported, not an error
nextpnr-ice40 --hx8k --package ct256 --json wrap.json --freq "$FREQ" --seed 1 --timing-allow-fail > nextpnr.log 2>&1 ||
  { tail -20 nextpnr.log >&2; exit 1; }
grep -E "SB_LUT4|SB_CARRY|SB_DFF|SB_RAM" ice40_stat.txt
grep -E "ICESTORM_LC:" nextpnr.log | tail -1
grep -E "Max frequency for clock" nextpnr.log | tail -1
