#!/bin/bash
# Cost of the generated RTL, measured by Yosys 0.55 (npm @yowasp/yosys, run with nodejs through
# scripts/synth/yosys.mjs): per file of hw/rtl/ (or the files given) the generic gate-level
# synthesis (`synth`) and one table row: coarse multipliers (incl. by constants) and dividers (before techmap), gate
# cells, flip-flop bits, `stat -tech cmos` transistor estimate, `ltp -noff` logic depth. A memory macro
# a design instantiates (ptp_fb_bank_ram, ptp_dec_fifo_ram: ICSC black boxes) is read as a black box (-lib): its bits
# are the macro's, not counted as cells or flip-flops.
#   scripts/synth/cost.sh [FILE.sv...]      (YOSYS_NPM_DIR: where npm installed @yowasp/yosys)
# COST_COARSE_ONLY="DESIGN..." stops those designs after the coarse pass (`synth -run :fine`: read,
# elaborated, multipliers and dividers counted), their gate columns "-" (CTest rtl.yosys does so for
# the Fig. 3 blocks, whose gate-level synthesis takes minutes of CPU each: docs/hw.md).
# COST_FRONTEND_ONLY="DESIGN..." only reads and elaborates those designs (`read_verilog`, `hierarchy
# -check`: Yosys reads the file), every column "-" (CTest rtl.yosys does so for Top, whose coarse pass
# is the blocks' together, minutes of CPU: its row in docs/hw.md is this script's, docs/hw.md).
# COST_NOSHARE="DESIGN..." runs those designs' coarse pass without Yosys' SAT-based resource sharing
# (`synth -noshare`: CTest rtl.yosys does so for the splitter, where `share` alone takes minutes of
# CPU; its multiplier count is then the unshared one, docs/hw.md).
# Output: a markdown table on stdout; the full Yosys reports in $COST_DIR (default a temp dir).
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
FILES=("$@")
[ ${#FILES[@]} -gt 0 ] || FILES=("$ROOT"/hw/rtl/*.sv)
OUT=${COST_DIR:-$(mktemp -d)}
mkdir -p "$OUT"
echo "| design | \$mul, \$macc | \$div, \$mod | gate cells | flip-flop bits | transistors (stat -tech cmos; + = flip-flops not counted) | logic depth (ltp -noff, gates) |"
echo "|---|---:|---:|---:|---:|---:|---:|"
for f in "${FILES[@]}"; do
  f=$(realpath "$f")
  b=$(basename "$f" .sv)
  d="$OUT/$b"; mkdir -p "$d"
  coarse_only=0; noshare=""; frontend_only=0
  case " ${COST_COARSE_ONLY:-} " in *" $b "*) coarse_only=1 ;; esac
  case " ${COST_FRONTEND_ONLY:-} " in *" $b "*) frontend_only=1 ;; esac
  case " ${COST_NOSHARE:-} " in *" $b "*) noshare=" -noshare" ;; esac
  {
    echo "read_verilog -sv -lib ptp_fb_bank_ram.sv"
    echo "read_verilog -sv -lib ptp_dec_fifo_ram.sv"
    echo "read_verilog -sv $(basename "$f")"
    echo "hierarchy -check -auto-top"
    if [ $frontend_only -eq 0 ]; then
      echo "synth -run :fine$noshare"
      echo "tee -q -o coarse.txt stat"
    fi
    if [ $coarse_only -eq 0 ] && [ $frontend_only -eq 0 ]; then
      echo "synth -run fine:$noshare"
      echo "tee -q -o gates.txt stat"
      echo "tee -q -o cmos.txt stat -tech cmos"
      echo "tee -q -o ltp.txt ltp -noff"
    fi
  } > "$d/cost.ys"
  if ! (cd "$d" && node "$HERE/yosys.mjs" cost.ys "$f" "$HERE/ptp_fb_bank_ram.sv" "$HERE/ptp_dec_fifo_ram.sv" > yosys.log 2>&1); then
    echo "cost.sh: Yosys failed on $f:" >&2; grep -iE "error|syntax" -A2 "$d/yosys.log" | head -20 >&2; exit 1
  fi
  if [ $frontend_only -eq 1 ]; then  # read and elaborated only: no column measured
    echo "| $b | - | - | - | - | - | - |"
    continue
  fi
  mul=$(awk '$1 ~ /^\$(mul|macc|macc_v2)$/{s+=$2} END{print s+0}' "$d/coarse.txt")
  div=$(awk '$1~/^\$(div|mod|divfloor|modfloor)$/{s+=$2} END{print s+0}' "$d/coarse.txt")
  if [ $coarse_only -eq 1 ]; then  # the front end and the coarse pass only: the gate columns not measured
    echo "| $b | $mul | $div | - | - | - | - |"
    continue
  fi
  # the top's section of the gate report (the last === block when there are submodules is the design hierarchy)
  cells=$(grep -E "Number of cells" "$d/gates.txt" | tail -1 | awk '{print $NF}')
  ffs=$(awk '$1 ~ /DFF/ {s+=$2} END{print s+0}' "$d/gates.txt")
  tr=$(grep -E "Estimated number of transistors" "$d/cmos.txt" | tail -1 | awk '{print $NF}')
  depth=$(grep -oE "length=[0-9]+" "$d/ltp.txt" | sed 's/length=//' | sort -n | tail -1)
  echo "| $b | $mul | $div | $cells | $ffs | $tr | $depth |"
done
