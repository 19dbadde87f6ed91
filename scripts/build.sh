#!/usr/bin/env bash
# Configures and builds pelletcal into build/ (the program is build/bin/pelletcal).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=${BUILD_TYPE:-RelWithDebInfo} ${CMAKE_EXTRA_ARGS:-} >/dev/null
cmake --build build -j "$(nproc)"
