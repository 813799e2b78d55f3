#!/bin/sh
# The hash that heads every file of hw/rtl/: sha256 over the names and contents of the synthesised
# sources (hw/modules, hw/datapath: *.hpp *.h *.cpp) and the elaboration tops (scripts/synth/blocks.cpp),
# in C-locale order. Usage: scripts/synth/hw_hash.sh [REPO_ROOT]
set -eu
ROOT=${1:-$(cd "$(dirname "$0")/../.." && pwd)}
cd "$ROOT"
{ find hw/modules hw/datapath -type f \( -name '*.hpp' -o -name '*.h' -o -name '*.cpp' \); echo scripts/synth/blocks.cpp; } |
  LC_ALL=C sort | xargs sha256sum | sha256sum | cut -d' ' -f1
