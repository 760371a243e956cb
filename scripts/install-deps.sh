#!/usr/bin/env bash
# Installs every build and test dependency of tofsim from Debian 12's archive.
# Idempotent: packages already present are skipped by apt-get.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libembree-dev libtbb-dev
  libcoin-dev
  libassimp-dev
  libtomlplusplus-dev libeigen3-dev libcli11-dev libfmt-dev libspdlog-dev nlohmann-json3-dev
  libopenexr-dev libpng-dev libmuparser-dev zlib1g-dev libstb-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  pybind11-dev python3-dev python3-numpy
  libimgui-dev libglfw3-dev libgl-dev libgl1-mesa-dri xvfb xauth
  python3-distributed
  blender  # the Blender add-on's headless test (blender/tests)
  python3-matplotlib  # bench/multipath_error.py --plot (docs/images)
  clang libclang-rt-14-dev clang-format clang-tidy
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if ((${#missing[@]})); then
  SUDO=""
  [[ $(id -u) -eq 0 ]] || SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
echo "install-deps: all ${#packages[@]} packages present"
