#!/bin/sh
# Table 2 of the paper, measured (issue 12 item 5; docs/bus.md "Table 2, measured"): the SMPL-X
# human at D_min 2 m and the airplane scaled to 700 m2 rendered at the paper's settings (800x600,
# theta = 45 deg, gamma = theta/800, every row's D and N_sub), every Table 1 bus.
# Usage: scripts/table2_measured.sh [OUT.json] [extra ptp tables options, e.g. --uts-method grid]
# Needs build/ptp (scripts/build.sh) and ../shared/meshes beside the worktree. Minutes of CPU
# and about 2 GB of memory (the aircraft's UTS is about 10^7 triangles).
set -e
cd "$(dirname "$0")/.."
OUT=${1:-table2_measured.json}
[ $# -gt 0 ] && shift
exec build/ptp tables --measured --json "$OUT" "$@"
