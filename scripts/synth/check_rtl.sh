#!/bin/bash
# CI's check of hw/rtl/ (no synthesizer needed):
#   1. every hw/rtl/*.sv names, in its header, the hash of the hw/ sources it was generated from
#      (scripts/synth/hw_hash.sh: blocks.cpp and the hw/ files it includes);
#      a mismatch with scripts/synth/hw_hash.sh fails ("regenerate with scripts/synth.sh");
#   2. Verilator (--lint-only, its default warnings fatal) accepts every file;
#   3. with YOSYS_NPM_DIR set, Yosys synthesises every file (scripts/synth/cost.sh) and prints the
#      cost table (CTest runs this as rtl.yosys instead, scripts/synth/yosys_check.sh, which also holds
#      the cost against docs/hw.md).
# Usage: scripts/synth/check_rtl.sh [REPO_ROOT]
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=${1:-$(cd "$HERE/../.." && pwd)}
shopt -s nullglob
files=("$ROOT"/hw/rtl/*.sv)
[ ${#files[@]} -gt 0 ] || { echo "check_rtl.sh: no hw/rtl/*.sv" >&2; exit 1; }
want=$("$HERE/hw_hash.sh" "$ROOT")
bad=0
for f in "${files[@]}"; do
  got=$(sed -n 's|^// ptp-hw-sha256: ||p' "$f" | head -1)
  if [ "$got" != "$want" ]; then
    echo "check_rtl.sh: ${f#$ROOT/} was generated from other hw/ sources (hash ${got:-none}, hw/ now $want): regenerate with scripts/synth.sh" >&2
    bad=1
  fi
done
[ $bad -eq 0 ] || exit 1
echo "check_rtl.sh: ${#files[@]} files match the hw/ sources ($want)"
# Designs linted without Verilator's WIDTH warning: ICSC writes some constants narrower than the
# operand they are assigned to or compared with (`phase == 1'h0` for a 32-bit phase, `ONE = 2'sh1 <<<
# R_FRAC` for a 64-bit ONE), which SystemVerilog extends by its rules (same value); every other
# warning stays fatal (docs/hw.md).
NO_MULTIDRIVEN=" decoder top top_k2 "
NO_WIDTH=" fb_writer fb_writer_k2 vertex_unit splitter tn_unit fact_unit decoder dispatch dispatch_k2 top top_k2 "  # (splitter, tn_unit: when their RTL is in hw/rtl/)
if command -v verilator >/dev/null; then
  for f in "${files[@]}"; do
    b=$(basename "$f" .sv)
    w=()
    case "$NO_WIDTH" in *" $b "*) w=(-Wno-WIDTH) ;; esac
    # ICSC gives every element of an sc_vector of modular interfaces (the decoder's history cells,
    # hw/modules/dec_hist_cell.hpp, in decoder.sv and in Top's) its own clock port (`posedge
    # hcell__clk[sct_i]`, each assigned clk), so Verilator sees one array written under 64 clocks:
    # MULTIDRIVEN (docs/hw.md, I14)
    case "$NO_MULTIDRIVEN" in *" $b "*) w+=(-Wno-MULTIDRIVEN) ;; esac
    # the memory macros a design instantiates (ICSC black boxes) come from their behavioural models, as library files
    verilator --lint-only ${w[@]+"${w[@]}"} "$f" -v "$HERE/ptp_fb_bank_ram.sv" -v "$HERE/ptp_dec_fifo_ram.sv" || { echo "check_rtl.sh: Verilator rejects ${f#$ROOT/}" >&2; exit 1; }
  done
  echo "check_rtl.sh: Verilator lint passes on ${#files[@]} files"
else
  echo "check_rtl.sh: verilator not found (apt-get install verilator): lint skipped" >&2
fi
if [ -n "${YOSYS_NPM_DIR:-}" ]; then
  "$HERE/cost.sh" "${files[@]}"
else
  echo "check_rtl.sh: YOSYS_NPM_DIR not set: Yosys synthesis skipped" >&2
fi
