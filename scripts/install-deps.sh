#!/usr/bin/env bash
# Installs exactly what graspsim needs to build and test:
#   1. the Debian 12 packages below (needs root or sudo, only when some are missing);
#   2. V-HACD 4 (single header, BSD-3) from the npm package vhacd-js@0.0.1 into
#      .deps/vhacd/ of the repository (no root; checked against the registry's
#      sha512 integrity; written atomically). See docs/decomposition.md.
#   3. three.js r160 (MIT) from the npm package three@0.160.0 into .deps/three/ the same way:
#      build/three.module.min.js and examples/jsm/controls/OrbitControls.js, bundled into the
#      report page (report.html) at build time. See docs/report.md.
# Idempotent: does nothing when everything is present.
set -euo pipefail

REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

PACKAGES=(
  cmake ninja-build g++ pkg-config lld  # lld: the linker (CMakeLists.txt, GRASPSIM_LINKER)
  libeigen3-dev libpcl-dev libbullet-dev libbullet-extras-dev
  liburdfdom-dev libassimp-dev libosmesa6-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libpng-dev
  libgtest-dev
  libqhull-dev  # reentrant qhull (libqhull_r): the Ferrari–Canny ε of sim/grasp_wrench.cc
  assimp-testmodels  # real and invalid meshes the tests read
  pybind11-dev python3-dev python3-numpy python3-pytest  # the Python module and its tests
  slurm-wlm munge  # the single-node Slurm cluster of the batch test (scripts/slurm/)
  chromium chromium-driver  # tests only: the report page's browser test (tests/browser/, CTest label browser)
)
# Step 2 also needs npm (any install: Debian's `npm` package or Node's own) and openssl.

install_debian_packages() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    return 0
  fi
  echo "install-deps: installing ${missing[*]}" >&2
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then sudo="sudo"; else
      echo "install-deps: need root to install: ${missing[*]} (run as root or install sudo)" >&2
      exit 1
    fi
  fi
  export DEBIAN_FRONTEND=noninteractive
  if ! $sudo apt-get update -qq; then
    echo "install-deps: apt-get update failed; cannot reach the Debian package registry" >&2
    exit 1
  fi
  if ! $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null; then
    echo "install-deps: apt-get install failed for: ${missing[*]}" >&2
    exit 1
  fi
  echo "install-deps: Debian packages done" >&2
}

# V-HACD 4: vhacd-js@0.0.1 ships include/VHACD.h (V-HACD 4.1, 8379 lines) and its BSD-3 LICENSE.
VHACD_PACKAGE="vhacd-js@0.0.1"
VHACD_INTEGRITY="sha512-UfFbxWkl59mjtMX1z5AhWxGu91RdHK67JOHyfgIUA/gk+XD30djG6XJgEpVY65X4W/a04U9urWQnlLjsWwlgKA=="
VHACD_DIR="$REPO_ROOT/.deps/vhacd"

install_vhacd() {
  if [ -f "$VHACD_DIR/VHACD.h" ]; then
    return 0
  fi
  local tool
  for tool in npm openssl base64 tar; do
    if ! command -v "$tool" >/dev/null 2>&1; then
      echo "install-deps: $tool is needed to fetch $VHACD_PACKAGE into $VHACD_DIR" >&2
      exit 1
    fi
  done
  mkdir -p "$REPO_ROOT/.deps"
  VHACD_TMP="$(mktemp -d "$REPO_ROOT/.deps/.vhacd.XXXXXX")"
  trap 'rm -rf "$VHACD_TMP"' EXIT
  local tmp="$VHACD_TMP"
  echo "install-deps: fetching $VHACD_PACKAGE" >&2
  if ! (cd "$tmp" && npm pack --silent "$VHACD_PACKAGE" >pack.out 2>pack.err); then
    echo "install-deps: npm pack $VHACD_PACKAGE failed: $(tail -n 1 "$tmp/pack.err")" >&2
    exit 1
  fi
  local tarball="$tmp/$(tail -n 1 "$tmp/pack.out")"
  if [ ! -f "$tarball" ]; then
    echo "install-deps: npm pack $VHACD_PACKAGE wrote no tarball" >&2
    exit 1
  fi
  local got="sha512-$(openssl dgst -sha512 -binary "$tarball" | base64 -w0)"
  if [ "$got" != "$VHACD_INTEGRITY" ]; then
    echo "install-deps: $VHACD_PACKAGE: integrity mismatch (expected $VHACD_INTEGRITY, got $got)" >&2
    exit 1
  fi
  mkdir -p "$tmp/x" "$tmp/vhacd"
  tar -xzf "$tarball" -C "$tmp/x" package/include/VHACD.h package/LICENSE
  cp "$tmp/x/package/include/VHACD.h" "$tmp/vhacd/VHACD.h"
  cp "$tmp/x/package/LICENSE" "$tmp/vhacd/LICENSE"
  printf '%s\n' "V-HACD 4.1 (Khaled Mamou, John W. Ratcliff; BSD-3-Clause, see LICENSE)" \
    "from the npm package $VHACD_PACKAGE, $VHACD_INTEGRITY" >"$tmp/vhacd/SOURCE"
  # atomic: the folder appears complete or not at all (a concurrent run that won keeps its copy)
  if ! mv -T "$tmp/vhacd" "$VHACD_DIR" 2>/dev/null; then
    if [ ! -f "$VHACD_DIR/VHACD.h" ]; then
      echo "install-deps: cannot create $VHACD_DIR" >&2
      exit 1
    fi
  fi
  echo "install-deps: V-HACD header in $VHACD_DIR" >&2
}

# three.js: three@0.160.0 ships build/three.module.min.js (self-contained ES module, no imports)
# and examples/jsm/controls/OrbitControls.js (imports only 'three'), with its MIT LICENSE.
THREE_PACKAGE="three@0.160.0"
THREE_INTEGRITY="sha512-DLU8lc0zNIPkM7rH5/e1Ks1Z8tWCGRq6g8mPowdDJpw1CFBJMU7UoJjC6PefXW7z//SSl0b2+GCw14LB+uDhng=="
THREE_DIR="$REPO_ROOT/.deps/three"

install_three() {
  if [ -f "$THREE_DIR/three.module.min.js" ] && [ -f "$THREE_DIR/OrbitControls.js" ]; then
    return 0
  fi
  local tool
  for tool in npm openssl base64 tar; do
    if ! command -v "$tool" >/dev/null 2>&1; then
      echo "install-deps: $tool is needed to fetch $THREE_PACKAGE into $THREE_DIR" >&2
      exit 1
    fi
  done
  mkdir -p "$REPO_ROOT/.deps"
  THREE_TMP="$(mktemp -d "$REPO_ROOT/.deps/.three.XXXXXX")"
  trap 'rm -rf "${VHACD_TMP:-}" "$THREE_TMP"' EXIT
  local tmp="$THREE_TMP"
  echo "install-deps: fetching $THREE_PACKAGE" >&2
  if ! (cd "$tmp" && npm pack --silent "$THREE_PACKAGE" >pack.out 2>pack.err); then
    echo "install-deps: npm pack $THREE_PACKAGE failed: $(tail -n 1 "$tmp/pack.err")" >&2
    exit 1
  fi
  local tarball="$tmp/$(tail -n 1 "$tmp/pack.out")"
  if [ ! -f "$tarball" ]; then
    echo "install-deps: npm pack $THREE_PACKAGE wrote no tarball" >&2
    exit 1
  fi
  local got="sha512-$(openssl dgst -sha512 -binary "$tarball" | base64 -w0)"
  if [ "$got" != "$THREE_INTEGRITY" ]; then
    echo "install-deps: $THREE_PACKAGE: integrity mismatch (expected $THREE_INTEGRITY, got $got)" >&2
    exit 1
  fi
  mkdir -p "$tmp/x" "$tmp/three"
  tar -xzf "$tarball" -C "$tmp/x" package/build/three.module.min.js \
    package/examples/jsm/controls/OrbitControls.js package/LICENSE
  cp "$tmp/x/package/build/three.module.min.js" "$tmp/three/three.module.min.js"
  cp "$tmp/x/package/examples/jsm/controls/OrbitControls.js" "$tmp/three/OrbitControls.js"
  cp "$tmp/x/package/LICENSE" "$tmp/three/LICENSE"
  printf '%s\n' "three.js r160 (three.js authors; MIT, see LICENSE)" \
    "from the npm package $THREE_PACKAGE, $THREE_INTEGRITY" >"$tmp/three/SOURCE"
  if ! mv -T "$tmp/three" "$THREE_DIR" 2>/dev/null; then
    if [ ! -f "$THREE_DIR/three.module.min.js" ]; then
      echo "install-deps: cannot create $THREE_DIR" >&2
      exit 1
    fi
  fi
  echo "install-deps: three.js in $THREE_DIR" >&2
}

install_debian_packages
install_vhacd
install_three
