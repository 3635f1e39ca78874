#!/usr/bin/env bash
# Configure and build a CMake preset (default: "default"). Installs missing
# dependencies first.
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-default}"
scripts/install-deps.sh
[ -f "build/$preset/build.ninja" ] || cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset"
