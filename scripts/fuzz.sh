#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan + coverage) and runs one for a while.
#   scripts/fuzz.sh uts  [seconds=60]     the .uts reader and stream decoder
#   scripts/fuzz.sh mesh [seconds=60]     mesh loading (OBJ, PLY, OFF, STL)
#   scripts/fuzz.sh bus  [seconds=60]     the bus JSON loader (--bus FILE.json)
#   scripts/fuzz.sh scene [seconds=60]    the scene JSON parser (--scene FILE.json)
# New inputs go to build-fuzz/corpus-<target>; a crash leaves crash-* files in build-fuzz/. Copy
# each crash into tests/fuzz/corpus/<target>/ (it becomes a regression test replayed by CTest)
# and fix the code.
set -euo pipefail
cd "$(dirname "$0")/.."
target="${1:-uts}"
secs="${2:-60}"
case "$target" in
  uts|mesh|bus|scene) ;;
  *) echo "fuzz.sh: unknown target '$target' (uts, mesh, bus or scene)" >&2; exit 2 ;;
esac
bash scripts/install-deps.sh
for p in clang-14 libclang-rt-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || { apt-get update -q && apt-get install -y -q "$p"; }
done
cmake -S . -B build-fuzz -DPTP_FUZZ=ON -DPTP_TESTS=ON -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target "ptp_fuzz_${target}"
mkdir -p "build-fuzz/corpus-${target}"
cd build-fuzz
exec "./tests/ptp_fuzz_${target}" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
  "corpus-${target}" "../tests/fuzz/corpus/${target}"
