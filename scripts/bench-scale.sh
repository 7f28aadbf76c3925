#!/usr/bin/env bash
# bench-scale.sh: how the bake grows with N (docs/BENCHMARKS.md "Scaling"):
# the built-in Cornell box baked with --bounces inf at each size, one after
# the other with nothing else running, as a markdown table: patches N and M
# (the ones that exchange light, the transfer's size), the seconds of every
# stage, the plan's estimate beside them, the memory estimate against the
# measured peak, the form-factor row sums and the error figures.
#   bash scripts/bench-scale.sh [N...]      (default: 2048 4096 8192 16384)
#   SCENE=path.glb bash scripts/bench-scale.sh ...   (another scene)
set -euo pipefail
cd "$(dirname "$0")/.."
RADM=${RADM:-build/tools/radm/radm}
SCENE=${SCENE:-examples/cornell/cornell.gltf}
OUT=${OUT:-$(mktemp -d)}
mkdir -p "$OUT"
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(2048 4096 8192 16384)
for n in "${sizes[@]}"; do
  "$RADM" bake "$SCENE" -o "$OUT/s$n.gltf" --patches "$n" --bounces inf --json --quiet \
    > "$OUT/s$n.json" 2> "$OUT/s$n.err" || { echo "bench-scale: N=$n failed: $(tail -1 "$OUT/s$n.err")" >&2; exit 1; }
done
python3 - "$OUT" "${sizes[@]}" <<'PY'
import json, sys
out, sizes = sys.argv[1], sys.argv[2:]
G = 2.0 ** 30
print("| target | N | M | form factors s | transfer s | analysis s | compress s | verify s | other s | total s (plan) "
      "| peak GiB | estimate GiB | est / peak | rows max | radiosity RMS | worst patch |")
print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
for n in sizes:
    d = json.load(open(f"{out}/s{n}.json"))
    s, m, e = d["seconds"], d["memory"], d["error"]
    main = ("form_factors", "transfer", "analysis", "compress", "verify")
    other = s["total"] - sum(s.get(k, 0) for k in main)
    print("| %s | %d | %d | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.0f (%.0f) | %.2f | %.2f | %.3f | %.5f | %.4f%% | %.2f%% |" % (
        n, d["patches"], d["matrix_size"], s["form_factors"], s["transfer"], s["analysis"], s["compress"],
        s["verify"], other, s["total"], d["plan"]["seconds"]["total"], m["peak_rss"] / G, m["estimate"] / G,
        m["estimate"] / m["peak_rss"], d["form_factors"]["rowsum_max"], 100 * e["radiosity_rel_rms"],
        100 * e["radiosity_max_rel"]))
PY
