#!/usr/bin/env bash
# Installs exactly the Debian 12 packages graspsim needs to build and test.
# Idempotent: does nothing when all are present. Needs root (or sudo) to install.
set -euo pipefail

PACKAGES=(
  cmake ninja-build g++ pkg-config
  libeigen3-dev libpcl-dev libbullet-dev libbullet-extras-dev
  liburdfdom-dev libassimp-dev libosmesa6-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libpng-dev
  libgtest-dev libbenchmark-dev
  assimp-testmodels  # real and invalid meshes the tests read
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "install-deps: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install-deps: need root to install: ${missing[*]} (run as root or install sudo)" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
if ! $SUDO apt-get update -qq; then
  echo "install-deps: apt-get update failed; cannot reach the Debian package registry" >&2
  exit 1
fi
if ! $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null; then
  echo "install-deps: apt-get install failed for: ${missing[*]}" >&2
  exit 1
fi
echo "install-deps: done" >&2
