#!/usr/bin/env bash
# bench-scenes.sh: the real-scene evidence of docs/BENCHMARKS.md ("Real
# scenes"): each scene baked with the defaults (timed, peak memory), then
# `radm compare` against a 256-spp path-traced reference of the same view.
#
#   SPONZA=path/to/sponza_lamp.glb bash scripts/bench-scenes.sh [OUT_DIR]
#
# SPONZA: Crytek Sponza as in the Khronos glTF sample models (CC BY 3.0,
# Frank Meinl, Crytek) with a KHR_lights_punctual point light of 150 cd at
# (0, 4, -0.3) m and a camera down the nave; without it the Sponza rows are
# skipped. The sun variant is the same file with the lamp taken out and a
# 20 lux sun along (0.25, -1, 0.15) added (scripts/add-light.py); the engine
# is 2CylinderEngine from Debian's assimp-testmodels with a 200000 cd point
# light at (0, 400, 300) (its units are millimetres, read as metres).
# Prints one line per scene; OUT_DIR (default bench-scenes-out) keeps the
# bakes, the --json objects and the compare pictures.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-bench-scenes-out}
radm=${RADM:-build/tools/radm/radm}
[ -x "$radm" ] || { echo "bench-scenes: $radm not built (bash scripts/build.sh)" >&2; exit 2; }
mkdir -p "$out"
engine=/usr/share/assimp/models/glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb
scenes=("cornell:examples/cornell/cornell.gltf")
if [ -f "$engine" ]; then
  python3 scripts/add-light.py "$engine" "$out/engine.glb" --point 0 400 300 200000
  scenes+=("engine:$out/engine.glb")
fi
if [ -n "${SPONZA:-}" ]; then
  python3 scripts/add-light.py "$SPONZA" "$out/sponza_sun.glb" --no-lights --sun 0.25 -1 0.15 20
  scenes+=("sponza_lamp:$SPONZA" "sponza_sun:$out/sponza_sun.glb")
fi
printf '%-12s %8s %8s %8s %9s %8s %8s %8s %8s %8s\n' scene patches voxel_m bake_s peak_MiB rows_max \
  ratio with without removed
for sc in "${scenes[@]}"; do
  name=${sc%%:*} file=${sc#*:} ext=${sc##*.}
  /usr/bin/time -v "$radm" bake "$file" -o "$out/$name/$name.$ext" --json --quiet \
    >"$out/$name.json" 2>"$out/$name.time"
  "$radm" compare "$out/$name/$name.$ext" -o "$out/compare-$name" --spp 256 --json --quiet >"$out/$name.compare.json"
  python3 - "$out/$name.json" "$out/$name.compare.json" "$out/$name.time" "$name" <<'EOF'
import json, re, sys
b, c = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", open(sys.argv[3]).read()).group(1))
print("%-12s %8d %8.4g %8.1f %9.0f %8.5f %8.3f %7.2f%% %7.2f%% %7.0f%%" % (
    sys.argv[4], b["patches"], b["voxel_size"], b["seconds"]["total"], rss / 1024.0,
    b["form_factors"]["rowsum_max"], c["mean_indirect_ratio"], 100 * c["block_rel_rms_with"],
    100 * c["block_rel_rms_without"], 100 * c["error_removed"]))
EOF
done
