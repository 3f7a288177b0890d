#!/usr/bin/env bash
# Installs the Debian 12 packages surge needs, only those that are missing (quick when all are
# present). Needs root (or sudo) the first time. Fails with a clear message when it cannot.
set -euo pipefail

PACKAGES=(
  cmake ninja-build g++ pkg-config
  libeigen3-dev libcli11-dev libtomlplusplus-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev googletest
  libvtk9-dev libosmesa6-dev libpng-dev
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "setup: missing packages (${missing[*]}) and not root: run as root or install them" >&2
    exit 1
  fi
fi
echo "setup: installing ${missing[*]}${SUDO:+ (with sudo)}" >&2
export DEBIAN_FRONTEND=noninteractive
if ! $SUDO apt-get update -qq; then
  echo "setup: apt-get update failed (its message is above): no root rights${SUDO:+ through sudo}," \
       "another apt holding the lock, or Debian's package mirror not reachable" >&2
  exit 1
fi
if ! $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null; then
  echo "setup: apt-get install failed for: ${missing[*]}" >&2
  exit 1
fi
echo "setup: done" >&2
