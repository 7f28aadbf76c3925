#!/usr/bin/env bash
# bench-validate.sh: what one `radm validate` / `radm info` of a .radm costs a
# pipeline that runs it per asset: the lean radm against radm-full (every
# command, the heavy libraries) on the same file, wall time per call (the
# mean of RUNS calls, process start and dynamic linking included) and the
# shared libraries each loads.
#
#   bash scripts/bench-validate.sh [BUILD_DIR] [FILE.radm] [RUNS]
set -euo pipefail
build=${1:-build}
file=${2:-$build/tests/fixtures/cornell-small.radm}
runs=${3:-200}
bin=$build/tools/radm
[ -x "$bin/radm" ] && [ -x "$bin/radm-full" ] || { echo "bench-validate: no $bin/radm and radm-full (build first)" >&2; exit 1; }
[ -f "$file" ] || { echo "bench-validate: no $file" >&2; exit 1; }
printf '| executable | shared libraries | validate ms | info ms |\n| --- | ---: | ---: | ---: |\n'
for exe in radm radm-full; do
  libs=$(ldd "$bin/$exe" | wc -l)
  row="| \`$exe\` | $libs"
  for cmd in validate info; do
    "$bin/$exe" "$cmd" "$file" > /dev/null # warm the page cache
    t0=$(date +%s%N)
    for _ in $(seq "$runs"); do "$bin/$exe" "$cmd" "$file" > /dev/null; done
    t1=$(date +%s%N)
    row="$row | $(awk -v a="$t0" -v b="$t1" -v n="$runs" 'BEGIN { printf "%.2f", (b - a) / n / 1e6 }')"
  done
  echo "$row |"
done
