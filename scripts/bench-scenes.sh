#!/usr/bin/env bash
# bench-scenes.sh: the real-scene evidence of docs/BENCHMARKS.md ("Real
# scenes"): each scene baked with the defaults (timed, peak memory), then
# `radm compare --per-patch` against a 256-spp path-traced reference of the
# same view; with --convergence also baked at --patches 4096 and 16384 and
# compared against the same reference.
#
#   bash scripts/bench-scenes.sh [--convergence] [--compare-only | --keep-references] [--out DIR] [NAME=FILE ...]
#
# --compare-only keeps the bakes and references already in DIR and runs the
# compares again, the per-patch figures included (after a change to the
# display alone: its figure at the patches changes with it). --keep-references bakes again and runs every compare
# (per-patch figures included) against the path-traced references already in
# DIR (after a change to the bake alone: the path tracer's image is the same).
#
# Without NAME=FILE arguments: the Cornell box (examples/) and, when Debian's
# assimp-testmodels is installed, 2CylinderEngine with a 200000 cd point
# light at (0, 400, 300) (its units are millimetres, read as metres). Any
# other scene is given as NAME=FILE (a .gltf or .glb with its lights and a
# camera; docs/BENCHMARKS.md lists the ones measured, their sources and
# licences, and how each was lit). SPONZA=path/to/sponza_lamp.glb in the
# environment adds Sponza with its lamp and the same file with the lamp
# taken out and a 20 lux sun along (0.25, -1, 0.15) (scripts/add-light.py).
#
# Prints one line per scene (and per size with --convergence); DIR (default
# bench-scenes-out) keeps the bakes, the --json objects, the references
# (DIR/NAME/reference.exr) and the compare pictures (DIR/NAME/compare/compare.png).
set -euo pipefail
cd "$(dirname "$0")/.."
out=bench-scenes-out conv=0 again=0 keepref=0 scenes=()
while [ $# -gt 0 ]; do
  case $1 in
    --convergence) conv=1 ;;
    --compare-only) again=1 ;;
    --keep-references) keepref=1 ;;
    --out) out=${2:?bench-scenes: --out needs DIR}; shift ;;
    *=*) scenes+=("$1") ;;
    *) echo "bench-scenes: expected --convergence, --compare-only, --keep-references, --out DIR or NAME=FILE, got '$1'" >&2; exit 2 ;;
  esac
  shift
done
radm=${RADM:-build/tools/radm/radm}
[ -x "$radm" ] || { echo "bench-scenes: $radm not built (bash scripts/build.sh)" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "bench-scenes: needs GNU time (/usr/bin/time: apt-get install time)" >&2; exit 2; }
mkdir -p "$out"
[ "$again" = 1 ] && [ "$keepref" = 1 ] && { echo "bench-scenes: --compare-only and --keep-references exclude each other" >&2; exit 2; }
if [ ${#scenes[@]} -eq 0 ]; then
  scenes=("cornell=examples/cornell/cornell.gltf")
  engine=/usr/share/assimp/models/glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb
  if [ -f "$engine" ]; then
    python3 scripts/add-light.py "$engine" "$out/engine.glb" --point 0 400 300 200000
    scenes+=("engine=$out/engine.glb")
  fi
fi
if [ -n "${SPONZA:-}" ]; then
  python3 scripts/add-light.py "$SPONZA" "$out/sponza_sun.glb" --no-lights --sun 0.25 -1 0.15 20
  scenes+=("sponza_lamp=$SPONZA" "sponza_sun=$out/sponza_sun.glb")
fi

# figures NAME BAKE.json COMPARE.json TIME: one line of the table
figures() {
  python3 - "$@" <<'EOF'
import json, re, sys
name, b, c, t = sys.argv[1], json.load(open(sys.argv[2])), json.load(open(sys.argv[3])), sys.argv[4]
m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", open(t).read()) if t != "-" else None
pp = c.get("per_patch") or {}
def ppr(k):
    return "%.3f" % pp[k]["ratio"] if k in pp and pp[k]["ratio"] is not None else "-"
def pc(v):  # a figure in percent; JSON null (no block eligible) as "-"
    return "-" if v is None else "%.2f%%" % (100 * v)
def num(v):
    return "-" if v is None else "%.3f" % v
e = b["error"]
print("%-14s %6d %8.4g %7.1f %8s %6s %7s %7s %7s %7s %6s %6s %6s %6s %6s" % (
    name, b["patches"], b["voxel_size"], b["seconds"]["total"], "%.0f" % (int(m.group(1)) / 1024.0) if m else "-",
    num(c["mean_indirect_ratio"]), pc(c["block_rel_rms_with"]), pc(c["block_rel_rms_without"]),
    pc(c["indirect_block_rel_rms"]), pc(c["artefact_share"]), ppr("exact"), ppr("file"), ppr("display"),
    num(e["radiosity_max_rel"]), num(e["radiosity_max_rel_lit"])))
EOF
}

printf '%-14s %6s %8s %7s %8s %6s %7s %7s %7s %7s %6s %6s %6s %6s %6s\n' scene patches voxel_m bake_s peak_MiB \
  ratio with without ind_err artef pp_exa pp_file pp_disp maxrel lit
for sc in "${scenes[@]}"; do
  name=${sc%%=*} file=${sc#*=}
  ext=${file##*.}
  d="$out/$name"
  mkdir -p "$d"
  if [ "$again" = 1 ]; then
    [ -f "$d/reference.exr" ] || cp "$d/compare/reference.exr" "$d/reference.exr" ||
      { echo "bench-scenes: $d has no reference (run without --compare-only first)" >&2; exit 1; }
    "$radm" compare "$d/$name.$ext" -o "$d/compare" --reference "$d/reference.exr" --per-patch --json --quiet \
      >"$d/compare.json"
  else
    ref=(--spp 256)
    if [ "$keepref" = 1 ]; then
      [ -f "$d/reference.exr" ] || { echo "bench-scenes: $d has no reference (run without --keep-references first)" >&2; exit 1; }
      ref=(--reference "$d/reference.exr")
    fi
    /usr/bin/time -v "$radm" bake "$file" -o "$d/$name.$ext" --json --quiet >"$d/bake.json" 2>"$d/bake.time"
    "$radm" compare "$d/$name.$ext" -o "$d/compare" "${ref[@]}" --per-patch --json --quiet >"$d/compare.json"
    [ "$keepref" = 1 ] || cp "$d/compare/reference.exr" "$d/reference.exr"
  fi
  figures "$name" "$d/bake.json" "$d/compare.json" "$d/bake.time"
  if [ "$conv" = 1 ]; then
    for n in 4096 16384; do
      mkdir -p "$d/p$n"
      [ "$again" = 1 ] || /usr/bin/time -v "$radm" bake "$file" -o "$d/p$n/$name.$ext" --patches "$n" --json \
        --quiet >"$d/bake$n.json" 2>"$d/bake$n.time"
      "$radm" compare "$d/p$n/$name.$ext" -o "$d/compare$n" --reference "$d/reference.exr" --json \
        --quiet >"$d/compare$n.json"
      figures "$name@$n" "$d/bake$n.json" "$d/compare$n.json" "$d/bake$n.time"
    done
  fi
done
