#!/usr/bin/env bash
# Installs what is missing, builds, and runs ptp with the given arguments from the current
# directory (e.g. `bash scripts/ptp.sh render` writes ./ptp.png and prints the summary).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bash "$here/scripts/build.sh"
exec "$here/build/ptp" "$@"
