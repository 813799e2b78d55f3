#!/usr/bin/env bash
# Issue 13: the no-lost-sample and exact-coverage property at 10^7 random sub-pixel triangles per
# N_sub (1, 4, 16, 64, 256) and per coverage mode, against the 128-bit reference of
# tests/test_coverage.cpp. The suite runs the same test with 20000 per N_sub.
#   scripts/coverage_run.sh [TRIANGLES_PER_NSUB] [BUILD_DIR]
#   PTP_COVERAGE_NSUB=256 scripts/coverage_run.sh ...   (only these N_sub, a comma list)
# Prints one line per N_sub and mode (rays inside, lost, extra, split children, limited); exits
# non-zero if any ray is lost or any exact claim differs from the reference.
set -euo pipefail
N=${1:-10000000}
B=${2:-build}
cd "$(dirname "$0")/.."
[ -x "$B/tests/ptp_tests" ] || { echo "coverage_run: $B/tests/ptp_tests not built" >&2; exit 2; }
start=$(date +%s)
# (the raw Catch output, with a line per N_sub and mode as each finishes, also goes to $COVERAGE_LOG)
PTP_COVERAGE_TRIANGLES=$N "$B/tests/ptp_tests" "[coverage][eq13]" -s 2>&1 | tee "${COVERAGE_LOG:-/dev/null}" |
  grep -E "N_sub [0-9]+ (bbox|exact):|passed|failed|FAILED" | sort -u
rc=${PIPESTATUS[0]}
echo "triangles per N_sub and mode: $N (N_sub ${PTP_COVERAGE_NSUB:-1,4,16,64,256}); wall time $(( $(date +%s) - start )) s"
exit "$rc"
