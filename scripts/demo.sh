#!/usr/bin/env bash
# Quick start 1: install what is missing, build, run the main job: `graspsim run`
# on the bundled default scene (scenes/space_station.yaml). Outputs go to
# graspsim_out/ (or the folder given as $1); extra arguments go to `graspsim run`.
# On a terminal the build shows its progress on one line (ninja's [done/all] and
# the file); elsewhere it is quiet. A failed build prints the end of its log.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-graspsim_out}"
shift || true
log="$(mktemp -t graspsim-build.XXXXXX)"
status=0
if [ -t 2 ]; then
  echo "demo: installing what is missing and building graspsim (the first time: about 10 minutes on 2 cores)" >&2
  width=$(( ${COLUMNS:-$(tput cols 2>/dev/null || echo 80)} - 1 ))
  scripts/build.sh default 2>&1 | tee "$log" | while IFS= read -r line; do
    case "$line" in
      "["*/*"]"*) printf '\r\033[K%s' "${line:0:$width}" >&2 ;;
      *"Setting up "* | *"Unpacking "*) printf '\r\033[K%s' "${line:0:$width}" >&2 ;;
    esac
  done || status=$?
  printf '\r\033[K' >&2
else
  scripts/build.sh default >"$log" 2>&1 || status=$?
fi
if [ "$status" -ne 0 ]; then
  tail -n 40 "$log" >&2
  echo "demo: the build failed (exit $status); its whole log: $log" >&2
  exit "$status"
fi
rm -f "$log"
exec build/default/bin/graspsim run scenes/space_station.yaml --out "$out" "$@"
