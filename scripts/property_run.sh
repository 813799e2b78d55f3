#!/usr/bin/env bash
# The long fixed-vs-double property run: N random sub-pixel triangles (default 10^8) split over
# the cores, each process with its own seed range; prints the disagreement rate and the batches
# with the worst cases, with the command that replays each.
#   scripts/property_run.sh [N=100000000] [first_seed=1]
# Build directory: $PTP_BUILD_DIR (default build, Release); only ptp_property is built there.
# Processes: $PTP_JOBS (default nproc). Results and timing: docs/robustness.md.
set -euo pipefail
cd "$(dirname "$0")/.."
n="${1:-100000000}"
seed="${2:-1}"
dir="${PTP_BUILD_DIR:-build}"
bash scripts/install-deps.sh
cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$dir" -j"$(nproc)" --target ptp_property >/dev/null
cores="${PTP_JOBS:-$(nproc)}"
per=$(( (n + cores - 1) / cores ))
batches=$(( (per + 999999) / 1000000 ))
t0=$(date +%s)
for c in $(seq 0 $((cores - 1))); do
  "$dir/tests/ptp_property" --triangles "$per" --seed $((seed + c * batches)) > "$dir/property_$c.txt" &
done
wait
for c in $(seq 0 $((cores - 1))); do
  echo "== process $c (seeds $((seed + c * batches)) .. $((seed + (c + 1) * batches - 1)))"
  cat "$dir/property_$c.txt"
done
echo "wall seconds: $(( $(date +%s) - t0 ))"
