#!/usr/bin/env bash
# bench-distributed.sh: the distributed bake against the single-process one
# (docs/DISTRIBUTED.md "Measured"): the built-in Cornell box at each size,
# baked once by `radm bake` and once by `mpirun -n P radm bake --distributed`
# for each P (oversubscribed: on a small machine the ranks share its cores, so
# the times say little and the per-rank peak memory is the figure), one after
# the other with nothing else running, as a markdown table: stage seconds,
# the per-rank estimate and peak RSS (rank 0 apart: it finishes the bake), and
# the decoded transfer's distance from the single-process bake.
#   bash scripts/bench-distributed.sh [N...]       (default: 4096 8192)
#   RANKS="1 2 4" SCENE=path.glb bash scripts/bench-distributed.sh ...
set -euo pipefail
cd "$(dirname "$0")/.."
RADM=${RADM:-build/tools/radm/radm}
DIFF=${DIFF:-build/tests/distributed/radm_transfer_diff}
SCENE=${SCENE:-examples/cornell/cornell.gltf}
RANKS=${RANKS:-1 2 4}
OUT=${OUT:-$(mktemp -d)}
mkdir -p "$OUT"
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(4096 8192)
export OMPI_MCA_btl_vader_single_copy_mechanism=none OMPI_MCA_btl=self,vader
if [ "$(id -u)" = 0 ]; then export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1; fi
for n in "${sizes[@]}"; do
  "$RADM" bake "$SCENE" -o "$OUT/s$n/s.gltf" --patches "$n" --no-exact --json --quiet > "$OUT/s$n.json"
  for p in $RANKS; do
    mpirun --oversubscribe -n "$p" "$RADM" bake --distributed "$SCENE" -o "$OUT/p$p-$n/s.gltf" --patches "$n" \
      --json --quiet > "$OUT/p$p-$n.json"
    "$DIFF" "$OUT/s$n/s.radm" "$OUT/p$p-$n/s.radm" > "$OUT/p$p-$n.diff"
  done
done
python3 - "$OUT" "$RANKS" "${sizes[@]}" <<'PY'
import json, sys
out, ranks, sizes = sys.argv[1], sys.argv[2].split(), sys.argv[3:]
M = 2.0 ** 20
print("| N | M | P | total s | form factors s | matrix s (redistribute) | analysis s | transfer s | slabs s | compress s "
      "| verify s | est. / peak per rank MiB | est. / peak rank 0 MiB | transfer vs 1 process |")
print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
for n in sizes:
    s = json.load(open(f"{out}/s{n}.json"))
    t = s["seconds"]
    print("| %d | %d | 1 process | %.0f | %.1f | %.1f | %.1f | %.1f | – | %.1f | %.1f | – | %.0f / %.0f | – |" % (
        s["patches"], s["matrix_size"], t["total"], t["form_factors"], t["matrix"], t.get("analysis", 0),
        t["transfer"], t["compress"], t["verify"], s["memory"]["estimate"] / M, s["memory"]["peak_rss"] / M))
    for p in ranks:
        d = json.load(open(f"{out}/p{p}-{n}.json"))
        f = json.load(open(f"{out}/p{p}-{n}.diff"))
        t, x = d["seconds"], d["distributed"]
        rest = x["peak_rss"][1:] or [0]
        print("| %d | %d | %s | %.0f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %s | %.0f / %.0f | %.2g |" % (
            d["patches"], d["matrix_size"], p, t["total"], t["form_factors"], t["redistribute"], t.get("analysis", 0),
            t["transfer"], t["slabs"], t["compress"], t["verify"],
            "%.0f / %.0f" % (x["bytes_per_rank"] / M, max(rest) / M) if int(p) > 1 else "–",
            x["bytes_rank0"] / M, x["peak_rss"][0] / M, f["rel_fro"]))
PY
