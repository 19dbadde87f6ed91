#!/usr/bin/env bash
# Installs the Debian packages pelletcal needs. Idempotent: packages already present are
# skipped, so running it again costs one dpkg query.
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libeigen3-dev libnlopt-cxx-dev libgsl-dev libhdf5-dev zlib1g-dev
  libcli11-dev libtomlplusplus-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libopenmpi-dev openmpi-bin hdf5-tools
  python3
)
# PELLETCAL_TEST_TOOLS=1 (CI) adds the programs some tests use and skip without: Chromium opens
# the HTML reports headless (tests/cli/html_browser_test.cpp); meshio (with h5py) reads the
# snapshot time series back and ParaView's pvbatch runs the documented recipe
# (tests/cli/paraview_test.cpp).
if [ "${PELLETCAL_TEST_TOOLS:-0}" = 1 ]; then
  packages+=(chromium python3-meshio python3-h5py paraview python3-paraview)
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo_cmd apt-get update -qq
  $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
echo "dependencies: all ${#packages[@]} packages present"
