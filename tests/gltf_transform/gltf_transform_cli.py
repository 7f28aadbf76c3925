#!/usr/bin/env python3
"""The glTF-Transform extension for RADM_radiosity_transfer as a user runs it: bake, then
`gltf-transform COMMAND ... --config gltf-transform.config.mjs`, then `radm validate` and
`radm render` of the result against the render of the unprocessed bake.

    gltf_transform_cli.py [paths] setup      the scenes (make_scenes.mjs), their bakes, the
                                              reference renders (ctest fixture)
    gltf_transform_cli.py [paths] CASE...    one case of CASES below each

A case that keeps the bake must: leave no warning about it, write the extension with `nodes`
naming exactly the nodes that hold the baked meshes (by name, in the output's indices), write
the .radm beside the output (or into a .glb's BIN chunk), pass `radm validate`, and render
like the unprocessed bake (the largest and RMS differences below, relative to the reference's
RMS). A case that drops it must warn, write no extension, no extensionsUsed entry and no .radm,
and `radm render` must refuse the output as not baked.
"""
import argparse
import json
import os
import shutil
import struct
import subprocess
import sys

# Renders: small and quick; the CPU backend (no GL needed), the offline display.
RENDER = ["--width", "48", "--height", "48", "--backend", "cpu", "--quiet"]
# Lossless for the geometry: the same triangles in the same places give the same image.
EXACT = (0.0, 0.0)
# Draco and meshopt's quantize store positions in 14 bits over each primitive's bounds: on the
# Cornell box (0.56 m) a vertex moves by at most 0.56 / 16383 / 2 = 1.7e-5 m, 0.02% of the
# 0.08 m voxel, so the image moves by about as much where ray hits land on other texels or
# shadow edges shift. Measured on 48 x 48: draco RMS 4.1e-4, largest 5.2e-3; allowed 5x / 4x.
QUANTIZED = (0.002, 0.02)

BAKED_CORNELL = ["walls", "short_block", "tall_block", "light"]
BAKED_NESTED = BAKED_CORNELL + ["bumps"]

# name: (scene, [gltf-transform commands, run in turn], output name, keeps the bake?,
#        the nodes that must be listed (by name), image tolerance (rms, max), extra check)
CASES = {
    "copy": ("cornell", [["copy"]], "out.gltf", True, BAKED_CORNELL, EXACT, None),
    "draco": ("cornell", [["draco"]], "out.gltf", True, BAKED_CORNELL, QUANTIZED, "draco"),
    "meshopt": ("cornell", [["meshopt"]], "out.gltf", True, BAKED_CORNELL, QUANTIZED, "meshopt"),
    "quantize": ("cornell", [["quantize"]], "out.gltf", True, BAKED_CORNELL, QUANTIZED, "quantize"),
    "prune": ("nested", [["prune"]], "out.gltf", True, BAKED_NESTED, EXACT, "pruned"),
    "dedup": ("cornell", [["dedup"]], "out.gltf", True, BAKED_CORNELL, EXACT, None),
    "weld": ("nested", [["weld"]], "out.gltf", True, BAKED_NESTED, EXACT, "welded"),
    "reorder": ("cornell", [["reorder"]], "out.gltf", True, BAKED_CORNELL, EXACT, None),
    "resize": ("nested", [["resize", "--width", "2", "--height", "2"]], "out.gltf", True, BAKED_NESTED, EXACT,
               "resized"),
    # join merges the white walls and both blocks (one material) into the walls' node.
    "join": ("cornell", [["join"]], "out.gltf", True, ["walls", "light"], EXACT, None),
    # flatten moves the room's children to the scene's root: the same world positions, so the
    # bake holds; "room" is pruned, and the indices of the baked nodes change.
    "flatten": ("nested", [["flatten"]], "out.gltf", True, BAKED_NESTED, EXACT, "flattened"),
    # optimize: dedup, instance, palette, flatten, join, weld, simplify, prune, meshopt.
    "optimize": ("cornell", [["optimize"]], "out.gltf", True, ["walls", "light"], QUANTIZED, "meshopt"),
    # Not the optimize case above (meshopt is optimize's default and its own test): optimize's
    # other steps with Draco at the end, which radm imports today. On the Cornell box it joins
    # and keeps the bake; on the nested scene its weld + simplify collapse the bumps: dropped.
    "optimize_draco": ("cornell", [["optimize", "--compress", "draco"]], "out.gltf", True, ["walls", "light"],
                       QUANTIZED, "draco"),
    "optimize_draco_bumps": ("nested", [["optimize", "--compress", "draco"]], "out.gltf", False, [], None,
                             "simplified"),
    "center": ("nested", [["center"]], "out.gltf", False, [], None, None),
    # weld first, so that simplify has shared vertices to collapse: the bumps lose triangles.
    "simplify": ("nested", [["weld"], ["simplify", "--ratio", "0", "--error", "0.05"]], "out.gltf", False, [], None,
                 "simplified"),
    # A baked .glb names its .radm by uri; glTF-Transform writes a .glb whole, so the .radm
    # goes into the BIN chunk (bufferView); read back from there into a .gltf it is a file again.
    "glb": ("glb", [["copy"]], "out.glb", True, BAKED_CORNELL, EXACT, "embedded"),
    "glb_draco": ("glb", [["draco"]], "out.glb", True, BAKED_CORNELL, QUANTIZED, "embedded"),
    "glb_to_gltf": ("glb", [["copy"], ["copy"]], "out.gltf", True, BAKED_CORNELL, EXACT, None),
}
SCENES = {"cornell": "cornell/cornell.gltf", "nested": "nested/nested.gltf", "glb": "glb/cornell.glb"}
NAME = "RADM_radiosity_transfer"


def run(cmd, expect=0, **kw):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)
    if expect is not None and p.returncode != expect:
        sys.exit(f"FAIL: {' '.join(cmd)}: exit {p.returncode}, expected {expect}\n{p.stdout}{p.stderr}")
    return p


def load_json(path):
    """The JSON of a .gltf, or of a .glb's JSON chunk."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] == b"glTF":
        length, kind = struct.unpack("<II", data[12:20])
        assert kind == 0x4E4F534A, f"{path}: no JSON chunk"
        return json.loads(data[20:20 + length])
    return json.loads(data)


def setup(a):
    src = os.path.join(a.work, "src")
    shutil.rmtree(a.work, ignore_errors=True)
    run([a.node, a.make_scenes, a.cornell, src])
    inputs = {"cornell": a.cornell, "nested": os.path.join(src, "nested.gltf"),
              "glb": os.path.join(src, "cornell.glb")}
    for scene, rel in SCENES.items():
        baked = os.path.join(a.work, "baked", rel)
        run([a.radm, "bake", inputs[scene], "-o", baked, "--patches", "600", "--quiet"])
        run([a.radm, "validate", baked])
        run([a.radm, "render", baked, "-o", os.path.join(a.work, f"{scene}-reference.exr")] + RENDER)
    # The reference scenes must be what the cases assume.
    ext = load_json(os.path.join(a.work, "baked", SCENES["glb"]))["extensions"][NAME]
    assert "uri" in ext and "bufferView" not in ext, f"radm bake of a .glb should name its .radm by uri: {ext}"
    print("setup: scenes baked and rendered in", a.work)


def triangles(doc):
    n = 0
    for mesh in doc["meshes"]:
        for prim in mesh["primitives"]:
            if "indices" in prim:
                n += doc["accessors"][prim["indices"]]["count"] // 3
            else:
                n += doc["accessors"][prim["attributes"]["POSITION"]]["count"] // 3
    return n


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    return struct.unpack(">II", head[16:24])


def case(a, name):
    scene, commands, out_name, keeps, want_nodes, tol, extra = CASES[name]
    work = os.path.join(a.work, name)
    shutil.rmtree(work, ignore_errors=True)
    src = os.path.join(a.work, "baked", SCENES[scene])
    log = ""
    for i, cmd in enumerate(commands):
        last = i == len(commands) - 1
        step = os.path.join(work, f"step{i}")
        os.makedirs(step, exist_ok=True)
        out = os.path.join(step, out_name if last else "out" + os.path.splitext(src)[1])
        p = run([a.node, a.gltf_transform] + cmd[:1] + [src, out] + cmd[1:] + ["--config", a.config])
        log += p.stdout + p.stderr
        src = out
    doc = load_json(out)
    before = load_json(os.path.join(a.work, "baked", SCENES[scene]))
    folder = os.path.dirname(out)
    warned = [l for l in log.splitlines() if NAME in l and "warn" in l]
    radm_files = [f for f in os.listdir(folder) if f.endswith(".radm")]
    ext = doc.get("extensions", {}).get(NAME)
    if not keeps:
        assert warned, f"{name}: the bake was dropped without a warning:\n{log}"
        assert ext is None, f"{name}: the extension was kept after the geometry moved: {ext}"
        assert NAME not in doc.get("extensionsUsed", []), f"{name}: extensionsUsed still names {NAME}"
        assert not radm_files, f"{name}: a .radm was written for a dropped bake: {radm_files}"
        p = run([a.radm, "render", out, "-o", os.path.join(work, "render.exr")] + RENDER, expect=1)
        assert "not a baked scene" in p.stderr, p.stderr
        if extra == "simplified":
            assert triangles(doc) < triangles(before), f"{name}: simplify removed no triangle, the case tests nothing"
        print(f"{name}: dropped as it must be: {warned[0].strip()}")
        return
    assert not warned, f"{name}: unexpected warning about the bake:\n" + "\n".join(warned)
    assert ext is not None, f"{name}: the extension is gone:\n{log}"
    assert NAME in doc["extensionsUsed"] and NAME not in doc.get("extensionsRequired", []), doc["extensionsUsed"]
    nodes = doc["nodes"]
    listed = sorted(nodes[i].get("name") for i in ext["nodes"])
    assert listed == sorted(want_nodes), f"{name}: nodes {ext['nodes']} are {listed}, expected {sorted(want_nodes)}"
    assert ext["nodes"] == sorted(set(ext["nodes"])), f"{name}: nodes not sorted and unique: {ext['nodes']}"
    assert all("mesh" in nodes[i] for i in ext["nodes"]), f"{name}: a listed node has no mesh"
    for key in ("sha256", "byteLength", "gridOrigin", "voxelSize", "gridDims", "patchCount"):
        assert ext[key] == before["extensions"][NAME][key], f"{name}: {key} changed: {ext[key]}"
    if out_name.endswith(".glb"):
        assert "bufferView" in ext and "uri" not in ext, f"{name}: a .glb must carry the .radm in its BIN chunk: {ext}"
        view = doc["bufferViews"][ext["bufferView"]]
        assert view.get("buffer") == 0 and "byteStride" not in view and "target" not in view, view
        assert not radm_files, f"{name}: a .radm file beside a .glb that embeds it: {radm_files}"
    else:
        assert ext.get("uri") == os.path.splitext(out_name)[0] + ".radm", f"{name}: uri {ext.get('uri')}"
        assert radm_files == [ext["uri"]], f"{name}: .radm files beside the output: {radm_files}"
        assert os.path.getsize(os.path.join(folder, ext["uri"])) == ext["byteLength"]
    checks = {
        "draco": lambda: "KHR_draco_mesh_compression" in doc.get("extensionsRequired", []),
        "meshopt": lambda: "EXT_meshopt_compression" in doc.get("extensionsRequired", []),
        "quantize": lambda: "KHR_mesh_quantization" in doc.get("extensionsRequired", []),
        "pruned": lambda: len(doc.get("textures", [])) < len(before.get("textures", [])),
        "welded": lambda: sum(x["count"] for x in doc["accessors"]) < sum(x["count"] for x in before["accessors"]),
        "resized": lambda: png_size(os.path.join(folder, doc["images"][0]["uri"])) == (2, 2),
        # ... and every baked node's index moved down by one (the room was the second node).
        "flattened": lambda: (all(n.get("name") != "room" for n in nodes) and not any("children" in n for n in nodes)
                              and ext["nodes"] == [i - 1 for i in before["extensions"][NAME]["nodes"]]),
        "embedded": lambda: True,
    }
    if extra:
        assert checks[extra](), f"{name}: the transform did not do what the case tests ({extra})"
    run([a.radm, "validate", out])
    image = os.path.join(work, "render.exr")
    run([a.radm, "render", out, "-o", image] + RENDER)
    ref = os.path.join(a.work, f"{scene}-reference.exr")
    p = run([a.imgdiff, image, ref, "--size", "48x48", "--rms", str(tol[0]), "--max", str(tol[1])], expect=None)
    if p.returncode != 0:
        sys.exit(f"FAIL: {name}: the render differs from the unprocessed bake's beyond rms {tol[0]}, "
                 f"max {tol[1]}: {p.stdout}{p.stderr}")
    print(f"{name}: kept, nodes {ext['nodes']} = {listed}; render vs the unprocessed bake: {p.stdout.strip()}")


def main():
    ap = argparse.ArgumentParser()
    for opt in ("radm", "imgdiff", "node", "gltf-transform", "config", "make-scenes", "cornell", "work"):
        ap.add_argument("--" + opt, required=True)
    ap.add_argument("what", nargs="+")
    a = ap.parse_args()
    for what in a.what:
        if what == "setup":
            setup(a)
        elif what in CASES:
            case(a, what)
        else:
            sys.exit(f"unknown case {what}; cases: setup {' '.join(CASES)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
