#!/usr/bin/env bash
# Quick start 1: install what is missing, build, run the main job: `graspsim run`
# on the bundled default scene (scenes/space_station.yaml). Outputs go to
# graspsim_out/ (or the folder given as $1); extra arguments go to `graspsim run`.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-graspsim_out}"
shift || true
scripts/build.sh default >/dev/null
exec build/default/bin/graspsim run scenes/space_station.yaml --out "$out" "$@"
