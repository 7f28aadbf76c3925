#!/usr/bin/env bash
# The README's main-job command: installs what is missing, builds, and runs
# `radm demo` on the built-in Cornell box (outputs under demo-out/).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
./build/tools/radm/radm demo -o demo-out
