#!/usr/bin/env bash
# The whole `radm bake` on the built-in Cornell box at several sizes: bytes
# per section against float32 F, the error figures beside the seconds of each
# stage, as a markdown table (docs/BENCHMARKS.md "Whole bake").
#   bash scripts/bench-bake.sh [N...]      (default: 1024 2048 4096)
set -euo pipefail
cd "$(dirname "$0")/.."
RADM=${RADM:-build/tools/radm/radm}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(1024 2048 4096)
for n in "${sizes[@]}"; do
  for b in 3 inf; do
    "$RADM" bake examples/cornell/cornell.gltf -o "$OUT/c$n-$b.gltf" --patches "$n" --bounces "$b" \
      --json --quiet > "$OUT/c$n-$b.json" 2>/dev/null
  done
done
python3 - "$OUT" "${sizes[@]}" <<'PY'
import json, sys
out, sizes = sys.argv[1], sys.argv[2:]
print("| N (M) | bounces | bytes | vs float32 F | byte/entry (N^2) | DENS | SPRS | EMIT | PTCH | "
      "radiosity RMS vs uncompressed | worst patch | RMS vs exact | truncation | form factors s | transfer s | compress s | total s |")
print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
for n in sizes:
    for b in ("3", "inf"):
        d = json.load(open(f"{out}/c{n}-{b}.json"))
        by, e, s = d["bytes"], d["error"], d["seconds"]
        N = d["patches"]
        f32 = 4 * N * N
        print(f"| {N} ({d['matrix_size']}) | {d['bounces']} | {by['total']} | 1/{f32 / by['total']:.2f} | "
              f"{by['total'] / (N * N):.3f} | {by.get('DENS', 0)} | {by.get('SPRS', 0)} | {by.get('EMIT', 0)} | "
              f"{by.get('PTCH', 0)} | {100 * e['radiosity_rel_rms']:.3f}% | {100 * e['radiosity_max_rel']:.2f}% | "
              f"{100 * e['exact_rel_rms']:.3f}% | {100 * d['truncation']:.1f}% | {s.get('form_factors', 0):.2f} | "
              f"{s.get('transfer', 0):.2f} | {s['compress']:.2f} | {s['total']:.1f} |")
PY
