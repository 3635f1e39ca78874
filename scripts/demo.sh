#!/usr/bin/env bash
# Quick start 1: install what is missing, build, run the main job.
# Until `graspsim run` lands this runs the most complete pipeline there is:
# inspect the bundled models.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh default >/dev/null
bin=build/default/bin/graspsim
for m in models/*.stl; do
  "$bin" inspect "$m" --quiet
done
