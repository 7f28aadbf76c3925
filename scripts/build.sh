#!/usr/bin/env bash
# Configures and builds into build/ (Release). Extra arguments go to cmake's
# configure step, e.g. bash scripts/build.sh -DRADM_WERROR=ON
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release "$@"
cmake --build "$BUILD_DIR" -j"$(nproc)"
