#!/usr/bin/env bash
# Quick start 2: install what is missing, build, run every test with CTest.
# Exits non-zero on any failure. Usage: scripts/test.sh [preset] (default, asan)
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-default}"
scripts/build.sh "$preset"
ctest --preset "$preset" -j "$(nproc)" --timeout 900
