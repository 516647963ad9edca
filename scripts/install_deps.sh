#!/usr/bin/env bash
# Installs the Debian 12 packages the project builds and tests with, only those that
# are missing. The one list of dependencies; cmake/Dependencies.cmake finds them.
set -euo pipefail
packages=(
  build-essential cmake pkg-config ccache
  libeigen3-dev libopencv-dev libopencv-contrib-dev libvtk9-dev libhdf5-dev
  libopenimageio-dev libtorch-dev libgloo-dev libwebp-dev liblz4-dev libcli11-dev
  nlohmann-json3-dev libgtest-dev libgmock-dev libbenchmark-dev libopen3d-dev
  xvfb xauth chromium python3 poppler-utils libxml2-utils dpkg-dev
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
    missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install_deps: installing ${missing[*]}"
sudo=""
[ "$(id -u)" -ne 0 ] && sudo="sudo"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
