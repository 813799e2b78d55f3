#!/usr/bin/env bash
# The long fixed-vs-double property run: N random sub-pixel triangles (default 10^8) split over
# the cores, each process with its own seed range; prints the disagreement rate and the batches
# with the worst cases, with the command that replays each.
#   scripts/property_run.sh [N=100000000] [first_seed=1]
set -euo pipefail
cd "$(dirname "$0")/.."
n="${1:-100000000}"
seed="${2:-1}"
bash scripts/build.sh >/dev/null
cores=$(nproc)
per=$(( (n + cores - 1) / cores ))
batches=$(( (per + 999999) / 1000000 ))
for c in $(seq 0 $((cores - 1))); do
  build/tests/ptp_property --triangles "$per" --seed $((seed + c * batches)) > "build/property_$c.txt" &
done
wait
cat build/property_*.txt
