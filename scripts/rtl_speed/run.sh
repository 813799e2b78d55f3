#!/bin/bash
# The vertex unit simulated three ways in SystemC, N clocks at one vertex a clock (rtl_speed.cpp):
# the SystemC module, Verilator --cc clocked from an SC_METHOD (what --model rtl does), Verilator
# --sc. Prints CPU seconds per form. Usage: scripts/rtl_speed/run.sh [BUILD_DIR] [CLOCKS]
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
B=${1:-$HERE/../../build-rtl-speed}
N=${2:-1000000}
# Verilator's CMake package finds Debian's SystemC through these
export SYSTEMC_INCLUDE=${SYSTEMC_INCLUDE:-/usr/include} SYSTEMC_LIBDIR=${SYSTEMC_LIBDIR:-/usr/lib/x86_64-linux-gnu}
mkdir -p "$B"
cmake -S "$HERE" -B "$B" -DCMAKE_BUILD_TYPE=Release > "$B/run.log" 2>&1 || { cat "$B/run.log"; exit 1; }
cmake --build "$B" -j2 >> "$B/run.log" 2>&1 || { tail -30 "$B/run.log"; exit 1; }
export SYSTEMC_DISABLE_COPYRIGHT_MESSAGE=1
"$B/rtl_speed" systemc "$N"
"$B/rtl_speed" cc "$N"
"$B/rtl_speed_sc" "$N"
