#!/usr/bin/env bash
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer (CMake option PTP_SANITIZE).
# Any sanitizer report fails (UB does not recover; ASan aborts); leaks are checked (no
# suppressions). detect_stack_use_after_return=0: Debian's SystemC 2.3.4 announces each coroutine
# switch to ASan without saving the fake stack of the stack it leaves, which frees the main
# thread's fake stack under live frames (SEGV in that mode). Its other annotation gap, the lost
# main-stack bounds, is repaired by models/util/sc_run.hpp (docs/robustness.md).
#
#   scripts/test-sanitize.sh [--core]   (default) the core subset, as scripts/test.sh runs it:
#       ptp_tests_core (datapath, formats, stress, the 10^6 property test, mesh loading, streams
#       and .uts files, bus JSON; everything but SystemC and the ptp binary) and the fuzz
#       replays over tests/fuzz/corpus, built at -O1 with only the targets they need
#   scripts/test-sanitize.sh --all [CTEST ARGS]   every target and the whole CTest suite (the
#       SystemC models and the CLI tests too; much longer to build, see docs/robustness.md)
#
# Build directory: $PTP_SAN_DIR (default build-asan). Timings: docs/robustness.md.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=core
if [ "${1:-}" = "--all" ]; then mode=all; shift; elif [ "${1:-}" = "--core" ]; then shift; fi
dir="${PTP_SAN_DIR:-build-asan}"
jobs="${PTP_JOBS:-$(nproc)}"
bash scripts/install-deps.sh
cmake -S . -B "$dir" -DPTP_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" >/dev/null
export ASAN_OPTIONS=detect_leaks=1:detect_stack_use_after_return=0:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
t0=$(date +%s)
if [ "$mode" = all ]; then
  cmake --build "$dir" -j"$jobs"
  echo "sanitizer build (all targets): $(( $(date +%s) - t0 )) s"
  cd "$dir" && exec ctest --output-on-failure -j"$jobs" "$@"
fi
targets="ptp_tests_core ptp_fuzz_replay_uts ptp_fuzz_replay_mesh ptp_fuzz_replay_bus ptp_fuzz_replay_scene"
# shellcheck disable=SC2086
cmake --build "$dir" -j"$jobs" --target $targets
t1=$(date +%s)
echo "sanitizer build (core subset): $(( t1 - t0 )) s"
# the tests that run the ptp binary ([cli]) need the full build: --all runs them
"$dir/tests/ptp_tests_core" "~[cli]" "$@"
for t in uts mesh bus scene; do
  "$dir/tests/ptp_fuzz_replay_$t" tests/fuzz/corpus/"$t"/*
done
echo "sanitizer run (core subset): $(( $(date +%s) - t1 )) s"
