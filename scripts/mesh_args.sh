# Sourced by the mesh-table scripts (prepare_speed.sh, stream_bits.sh, uts_figures.sh), which share
# one usage: SCRIPT [build/ptp] [../shared/meshes] [outdir]. Sets `here` (the repository), `ptp`,
# `meshes` and `out` (a fresh temporary folder when not given; created).
# Use: source "$(dirname "$0")/mesh_args.sh" "$@"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ptp="${1:-$here/build/ptp}"
meshes="${2:-$here/../shared/meshes}"
out="${3:-$(mktemp -d)}"
mkdir -p "$out"
