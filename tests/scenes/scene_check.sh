#!/bin/sh
# scene_check.sh: the scene tests' driver (run by ctest, see CMakeLists.txt).
#
#   scene_check.sh validate SCENEGEN SRCROOT OUTDIR FILE -- ARGS...
#       writes OUTDIR/FILE with `SCENEGEN ARGS -o OUTDIR/FILE` and runs the
#       Khronos glTF-Validator over it (zero errors, zero warnings).
#   scene_check.sh committed SCENEGEN SRCROOT OUTDIR
#       regenerates examples/cornell/cornell.gltf + .bin into OUTDIR and
#       compares their bytes with the committed copies.
#   scene_check.sh determinism SCENEGEN SRCROOT OUTDIR
#       writes several scenes twice and compares the bytes of both runs.
#   scene_check.sh rejects SCENEGEN SRCROOT OUTDIR
#       the validator script itself fails on a warning (an unexpected
#       property) and on an error (the .bin missing), so a clean pass means
#       something.
#   scene_check.sh status SCENEGEN SRCROOT OUTDIR CODE -- ARGS...
#       runs SCENEGEN ARGS and expects exit status CODE.
#
# When node or the npm packages are missing (scripts/setup.sh installs both):
# exit 1 under CI=true, where a missing tool is a failure; exit 77 (ctest
# SKIP_RETURN_CODE, shown as "Skipped") elsewhere.
set -u
mode=$1 gen=$2 src=$3 out=$4
shift 4

fail() { echo "FAIL: $*" >&2; exit 1; }

missing() {
  if [ "${CI:-}" = "true" ]; then
    echo "FAIL: $1 not found (CI=true: a missing tool fails the test): $2" >&2; exit 1
  fi
  echo "SKIP: $1 not found: $2"; exit 77
}

need_node() {
  command -v node >/dev/null 2>&1 ||
    missing node "apt-get install nodejs npm, or run bash scripts/setup.sh"
  [ -d "$src/tools/node/node_modules/gltf-validator" ] ||
    missing "$src/tools/node/node_modules/gltf-validator" "run bash scripts/setup.sh (npm ci in tools/node)"
}

case $mode in
validate)
  file=$1
  shift
  [ "${1:-}" = "--" ] && shift
  need_node
  mkdir -p "$out" || exit 1
  rm -f "$out/$file"
  "$gen" "$@" -o "$out/$file" || fail "radm-scenegen $* -o $out/$file exited $?"
  node "$src/tools/node/validate.mjs" "$out/$file"
  rc=$?
  [ $rc -eq 0 ] || fail "glTF-Validator: $out/$file has errors or warnings (exit $rc)"
  ;;
committed)
  mkdir -p "$out" || exit 1
  rm -f "$out/cornell.gltf" "$out/cornell.bin"
  "$gen" cornell -o "$out/cornell.gltf" || fail "radm-scenegen cornell exited $?"
  for f in cornell.gltf cornell.bin; do
    cmp "$out/$f" "$src/examples/cornell/$f" ||
      fail "examples/cornell/$f differs from the generator's output; regenerate it: radm-scenegen cornell -o examples/cornell/cornell.gltf"
  done
  echo "examples/cornell equals radm-scenegen cornell"
  ;;
determinism)
  for run in a b; do
    mkdir -p "$out/$run" || exit 1
    "$gen" cornell -o "$out/$run/cornell.gltf" &&
    "$gen" cornell --grey --scale 0.001 -o "$out/$run/grey.gltf" &&
    "$gen" cornell --embed -o "$out/$run/embed.gltf" &&
    "$gen" cornell -o "$out/$run/cornell.glb" &&
    "$gen" closed-box --albedo 0.99 --light point -o "$out/$run/box.gltf" &&
    "$gen" two-rooms -o "$out/$run/two.gltf" || fail "radm-scenegen exited $?"
  done
  n=0
  for f in "$out"/a/*; do
    cmp "$f" "$out/b/${f##*/}" || fail "two runs differ: $f"
    n=$((n + 1))
  done
  [ $n -eq 10 ] || fail "expected 10 files per run, got $n"
  echo "$n files identical over two runs"
  ;;
rejects)
  need_node
  mkdir -p "$out" || exit 1
  "$gen" cornell -o "$out/good.gltf" || fail "radm-scenegen exited $?"
  sed 's/"version":"2.0",/"version":"2.0","unexpected":1,/' "$out/good.gltf" > "$out/warning.gltf"
  cp "$out/good.bin" "$out/warning.bin" 2>/dev/null
  grep -q '"unexpected":1' "$out/warning.gltf" || fail "could not plant the unexpected property"
  node "$src/tools/node/validate.mjs" "$out/warning.gltf"
  rc=$?
  [ $rc -eq 1 ] || fail "validate.mjs passed a file with a warning (exit $rc, want 1)"
  rm -f "$out/good.bin"
  node "$src/tools/node/validate.mjs" "$out/good.gltf"
  rc=$?
  [ $rc -eq 1 ] || fail "validate.mjs passed a glTF whose .bin is missing (exit $rc, want 1)"
  echo "validate.mjs rejects a warning and a missing buffer"
  ;;
status)
  want=$1
  shift
  [ "${1:-}" = "--" ] && shift
  mkdir -p "$out" || exit 1
  "$gen" "$@"
  rc=$?
  [ $rc -eq "$want" ] || fail "radm-scenegen $* exited $rc, expected $want"
  echo "radm-scenegen $* exited $rc as expected"
  ;;
*)
  echo "usage: scene_check.sh validate|committed|determinism|rejects|status SCENEGEN SRCROOT OUTDIR ..." >&2
  exit 2
  ;;
esac
