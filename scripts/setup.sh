#!/usr/bin/env bash
# Installs the Debian 12 packages wcs needs (only those missing), then configures and builds, and
# installs the Python package wcs for Debian's python3 into the user's site-packages (so that
# `python3 -c "import wcs"` works from any folder; docs/python.md).
#   BUILD_DIR (default build) and BUILD_TYPE (default Release) choose the build; further
#   arguments go to cmake, e.g. scripts/setup.sh -DWCS_SANITIZE=ON.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(build-essential cmake pkg-config libsundials-dev libeigen3-dev libboost-program-options-dev
          libyaml-cpp-dev nlohmann-json3-dev libmuparser-dev libopenmpi-dev openmpi-bin
          libgtest-dev libbenchmark-dev gnuplot-nox python3 python3-dev python3-numpy pybind11-dev
          python3-pytest python3-matplotlib libsleef-dev librandom123-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo=""
  [[ $(id -u) -ne 0 ]] && sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null
fi

build_dir=${BUILD_DIR:-build}
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}" "$@" >/dev/null
cmake --build "$build_dir" -j"$(nproc)"

# The Python package: Debian's python3 (/usr/bin/python3, whatever python3 comes first on PATH)
# finds it in its user site-packages, python3 -m site --user-site.
if grep -q "^WCS_PYTHON:BOOL=ON" "$build_dir/CMakeCache.txt"; then
  user_base=$(/usr/bin/python3 -m site --user-base)
  cmake --install "$build_dir" --component python --prefix "$user_base" >/dev/null
  echo "setup: Python package wcs installed in $(/usr/bin/python3 -m site --user-site)"
fi
