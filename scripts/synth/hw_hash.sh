#!/bin/sh
# The hash that heads every file of hw/rtl/: sha256 over the names and contents of the sources the
# synthesised designs come from — scripts/synth/blocks.cpp (the elaboration tops) and every hw/ file it
# includes, followed through #include "hw/..." — in C-locale order. A hw/ file no design includes
# (hw/datapath/processor.hpp, the fast model's loop) does not change it.
# Usage: scripts/synth/hw_hash.sh [REPO_ROOT]
set -eu
ROOT=${1:-$(cd "$(dirname "$0")/../.." && pwd)}
cd "$ROOT"
python3 - <<'PY' | LC_ALL=C sort | xargs sha256sum | sha256sum | cut -d' ' -f1
import re
todo, seen = ["scripts/synth/blocks.cpp"], set()
while todo:
    f = todo.pop()
    if f in seen:
        continue
    seen.add(f)
    for inc in re.findall(r'^\s*#\s*include\s*"(hw/[^"]+)"', open(f, encoding="utf-8").read(), re.M):
        todo.append(inc)
print("\n".join(sorted(seen)))
PY
