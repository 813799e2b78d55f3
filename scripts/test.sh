#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite under CTest; then the sanitizer
# stage: the core subset of the suite and the fuzz replays again under AddressSanitizer +
# UndefinedBehaviorSanitizer (scripts/test-sanitize.sh --core, into build-asan; what it covers and
# how long it takes: docs/robustness.md). Arguments go to the first ctest.
# PTP_SANITIZE_STAGE=0 skips the sanitizer stage (a quick local run; CI keeps it).
set -euo pipefail
cd "$(dirname "$0")/.."
t0=$(date +%s)
bash scripts/build.sh
(cd build && ctest --output-on-failure -j"$(nproc)" "$@")
t1=$(date +%s)
echo "test.sh: build and suite took $(( t1 - t0 )) s"
if [ "${PTP_SANITIZE_STAGE:-1}" != 0 ]; then
  bash scripts/test-sanitize.sh --core
  echo "test.sh: sanitizer stage took $(( $(date +%s) - t1 )) s (total $(( $(date +%s) - t0 )) s)"
fi
