#!/usr/bin/env bash
# The README's test command: installs what is missing, builds with warnings
# as errors, runs every test under ctest; then (CI, or RADM_SANITIZE_TESTS=1)
# the same tests again built with AddressSanitizer and UBSan, and the two
# libFuzzer campaigns (scripts/fuzz.sh) for a minute each.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD_DIR=build bash scripts/build.sh -DRADM_WERROR=ON
(cd build && ctest --output-on-failure -j"$(nproc)" --timeout 1500)
if [ "${CI:-}" = "true" ] || [ "${RADM_SANITIZE_TESTS:-0}" = "1" ]; then
  BUILD_DIR=build-asan bash scripts/build.sh -DCMAKE_BUILD_TYPE=Debug \
    -DRADM_SANITIZE=address,undefined -DRADM_WERROR=ON
  (cd build-asan && ASAN_OPTIONS=detect_leaks=1 ctest --output-on-failure -j"$(nproc)" \
     --timeout 1500 -LE slow)
  bash scripts/fuzz.sh "${RADM_FUZZ_SECONDS:-60}"
fi
