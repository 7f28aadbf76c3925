#!/usr/bin/env python3
"""add-light.py: adds KHR_lights_punctual lights (and optionally a camera) to
a .gltf or .glb, as an artist would before baking. Python 3 standard library
only; the output keeps the input's form, the buffers are untouched (a .gltf
output must sit beside the input's .bin files, or use data: URIs).

  python3 scripts/add-light.py IN OUT [--sun DX DY DZ LUX] [--point X Y Z CANDELA]
                               [--color R G B] [--camera X Y Z YAW PITCH]

--no-lights: the input's own punctual lights are taken out first (its
emissive materials stay). --sun: a directional light shining along (DX, DY, DZ) with LUX; --point: a
point light at (X, Y, Z) with CANDELA; --color applies to the lights that
follow it (default white). --camera: a perspective camera at (X, Y, Z) turned
YAW degrees about +y (0 looks along -z) and PITCH degrees up; it becomes the
first camera (radm render and pathtrace use camera 0). Options repeat.
"""
import argparse
import json
import math
import struct
import sys


def read(path):
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] != b"glTF":
        return json.loads(data.decode("utf-8")), None
    length = struct.unpack_from("<I", data, 8)[0]
    off, doc, binchunk = 12, None, None
    while off < length:
        clen, ctype = struct.unpack_from("<II", data, off)
        chunk = data[off + 8:off + 8 + clen]
        if ctype == 0x4E4F534A:
            doc = json.loads(chunk.decode("utf-8"))
        elif ctype == 0x004E4942:
            binchunk = chunk
        off += 8 + clen
    if doc is None:
        sys.exit("add-light: %s: a .glb without a JSON chunk" % path)
    return doc, binchunk


def write(path, doc, binchunk, glb):
    text = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    if not glb:
        with open(path, "wb") as f:
            f.write(text)
        return
    text += b" " * ((4 - len(text) % 4) % 4)
    out = struct.pack("<II", len(text), 0x4E4F534A) + text
    if binchunk is not None:
        b = binchunk + b"\0" * ((4 - len(binchunk) % 4) % 4)
        out += struct.pack("<II", len(b), 0x004E4942) + b
    with open(path, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, 12 + len(out)) + out)


def quat_look(dx, dy, dz):
    """Rotation taking -z to the unit direction (dx, dy, dz)."""
    n = math.sqrt(dx * dx + dy * dy + dz * dz)
    d = (dx / n, dy / n, dz / n)
    f = (0.0, 0.0, -1.0)
    c = (f[1] * d[2] - f[2] * d[1], f[2] * d[0] - f[0] * d[2], f[0] * d[1] - f[1] * d[0])
    w = 1.0 + f[0] * d[0] + f[1] * d[1] + f[2] * d[2]
    if w < 1e-9:  # opposite: half a turn about y
        return [0.0, 1.0, 0.0, 0.0]
    q = [c[0], c[1], c[2], w]
    m = math.sqrt(sum(x * x for x in q))
    return [x / m for x in q]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--no-lights", action="store_true")
    ap.add_argument("--sun", nargs=4, type=float, action="append", default=[], metavar=("DX", "DY", "DZ", "LUX"))
    ap.add_argument("--point", nargs=4, type=float, action="append", default=[], metavar=("X", "Y", "Z", "CD"))
    ap.add_argument("--color", nargs=3, type=float, default=[1.0, 1.0, 1.0], metavar=("R", "G", "B"))
    ap.add_argument("--camera", nargs=5, type=float, metavar=("X", "Y", "Z", "YAW", "PITCH"))
    a = ap.parse_args()
    glb_in, glb_out = a.input.lower().endswith(".glb"), a.output.lower().endswith(".glb")
    if glb_in != glb_out:
        sys.exit("add-light: the output keeps the input's form (.gltf or .glb)")
    doc, binchunk = read(a.input)
    if a.no_lights:
        doc.get("extensions", {}).pop("KHR_lights_punctual", None)
        for n in doc.get("nodes", []):
            n.get("extensions", {}).pop("KHR_lights_punctual", None)
            if "extensions" in n and not n["extensions"]:
                del n["extensions"]
    ext = doc.setdefault("extensions", {}).setdefault("KHR_lights_punctual", {"lights": []})
    used = doc.setdefault("extensionsUsed", [])
    if "KHR_lights_punctual" not in used:
        used.append("KHR_lights_punctual")
    scene = doc["scenes"][doc.get("scene", 0)]
    nodes = doc.setdefault("nodes", [])
    for dx, dy, dz, lux in a.sun:
        ext["lights"].append({"type": "directional", "color": a.color, "intensity": lux, "name": "sun"})
        nodes.append({"name": "sun", "rotation": quat_look(dx, dy, dz),
                      "extensions": {"KHR_lights_punctual": {"light": len(ext["lights"]) - 1}}})
        scene["nodes"].append(len(nodes) - 1)
    for x, y, z, cd in a.point:
        ext["lights"].append({"type": "point", "color": a.color, "intensity": cd, "name": "lamp"})
        nodes.append({"name": "lamp", "translation": [x, y, z],
                      "extensions": {"KHR_lights_punctual": {"light": len(ext["lights"]) - 1}}})
        scene["nodes"].append(len(nodes) - 1)
    if a.camera:
        x, y, z, yaw, pitch = a.camera
        yr, pr = math.radians(yaw), math.radians(pitch)
        d = (-math.sin(yr) * math.cos(pr), math.sin(pr), -math.cos(yr) * math.cos(pr))
        cams = doc.setdefault("cameras", [])
        cams.insert(0, {"type": "perspective", "perspective": {"yfov": 1.0, "znear": 0.05, "aspectRatio": 1.0}})
        for n in nodes:  # every camera index moves up by one
            if "camera" in n:
                n["camera"] += 1
        nodes.append({"name": "view", "camera": 0, "translation": [x, y, z], "rotation": quat_look(*d)})
        scene["nodes"].append(len(nodes) - 1)
    write(a.output, doc, binchunk, glb_out)


if __name__ == "__main__":
    main()
