#!/usr/bin/env bash
# The libFuzzer campaigns, as CI runs them (scripts/test.sh under CI=true):
# builds the two fuzz targets with clang, AddressSanitizer and UBSan in
# build-fuzz/, then runs each for SECONDS (default 60) from its seeds and
# the inputs earlier campaigns saved:
#   radm_fuzz_parse  the .radm parser and validator (formats/radm/fuzz)
#   radm_fuzz_gltf   the glTF/glb reader, the scene import and the
#                    extension check (tests/gltf/fuzz)
# Exit 1 on a crash, a leak, a sanitizer report or a hang (-timeout), with
# the input saved as build-fuzz/artifacts/TARGET-*; copy it into the
# target's crashes/ folder once fixed.
#   bash scripts/fuzz.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH="${1:-60}"
BUILD_DIR="${FUZZ_BUILD_DIR:-build-fuzz}"
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DRADM_FUZZ=ON -DRADM_SANITIZE=address,undefined -DRADM_BUILD_GL=OFF >/dev/null
cmake --build "$BUILD_DIR" --target radm_fuzz_parse radm_fuzz_gltf -j"$(nproc)" >/dev/null
mkdir -p "$BUILD_DIR/artifacts"

campaign() { # NAME BINARY MAX_LEN SEEDS... (-dict=... may come first among them)
  local name="$1" bin="$2" max_len="$3"
  shift 3
  local corpus="$BUILD_DIR/corpus-$name"
  mkdir -p "$corpus"
  echo "fuzz: $name for ${SECONDS_EACH} s" >&2
  ASAN_OPTIONS=detect_leaks=1 "$bin" -max_total_time="$SECONDS_EACH" -max_len="$max_len" -timeout=20 \
    -rss_limit_mb=4096 -print_final_stats=1 -artifact_prefix="$BUILD_DIR/artifacts/$name-" \
    "$corpus" "$@" 2>"$BUILD_DIR/$name.log" || {
    tail -n 60 "$BUILD_DIR/$name.log" >&2
    echo "fuzz: $name found a failure; its input is in $BUILD_DIR/artifacts/" >&2
    return 1
  }
  grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb|cov:" "$BUILD_DIR/$name.log" | tail -n 3 >&2
}

campaign parse "$BUILD_DIR/formats/radm/radm_fuzz_parse" 16384 -dict=formats/radm/fuzz/radm.dict \
  formats/radm/fuzz/seeds formats/radm/fuzz/crashes
campaign gltf "$BUILD_DIR/tests/gltf/radm_fuzz_gltf" 65536 tests/gltf/fuzz/seeds tests/gltf/fuzz/crashes
