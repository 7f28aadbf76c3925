#!/usr/bin/env python3
"""obj-to-glb.py: a Wavefront OBJ as a glTF 2.0 binary, for the evidence
scenes of docs/BENCHMARKS.md (the game maps of Calinou/game-maps-obj).
Python 3 standard library only.

  python3 scripts/obj-to-glb.py IN.obj OUT.glb --copyright TEXT [--scale S] [--name NAME]

Positions scaled by S (default 0.05); every material replaced by one grey
diffuse material (baseColorFactor 0.7,0.7,0.7,1, metallic 0, roughness 1);
polygons fan-triangulated; vertex normals (vn) are kept when the OBJ has
them on every face corner, otherwise no NORMAL attribute is written.
Texture coordinates are dropped (the material has no texture). One mesh,
one primitive, one node; vertices are deduplicated by (v, vn) index pair.
--copyright goes into asset.copyright (the source's author and licence).
"""
import argparse
import json
import math
import struct


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--scale", type=float, default=0.05)
    ap.add_argument("--name", default="map")
    ap.add_argument("--copyright", required=True)
    a = ap.parse_args()

    V, VN = [], []
    faces = []  # list of lists of (vi, ni or None)
    polys = {}
    with open(a.input, "r", encoding="utf-8", errors="replace") as f:
        for line in f:
            p = line.split()
            if not p:
                continue
            if p[0] == "v":
                V.append(tuple(float(x) * a.scale for x in p[1:4]))
            elif p[0] == "vn":
                VN.append(tuple(float(x) for x in p[1:4]))
            elif p[0] == "f":
                corners = []
                for c in p[1:]:
                    s = c.split("/")
                    vi = int(s[0])
                    vi = vi - 1 if vi > 0 else len(V) + vi
                    ni = None
                    if len(s) >= 3 and s[2]:
                        ni = int(s[2])
                        ni = ni - 1 if ni > 0 else len(VN) + ni
                    corners.append((vi, ni))
                polys[len(corners)] = polys.get(len(corners), 0) + 1
                faces.append(corners)
    use_n = bool(VN) and all(ni is not None for fc in faces for _, ni in fc)

    index = {}
    pos, nrm, idx = [], [], []
    degenerate = 0
    for fc in faces:
        ids = []
        for vi, ni in fc:
            key = (vi, ni if use_n else None)
            if key not in index:
                index[key] = len(pos)
                pos.append(V[vi])
                if use_n:
                    n = VN[ni]
                    l = math.sqrt(sum(x * x for x in n)) or 1.0
                    nrm.append(tuple(x / l for x in n))
            ids.append(index[key])
        for k in range(1, len(ids) - 1):  # fan
            tri = (ids[0], ids[k], ids[k + 1])
            if len(set(tri)) < 3:
                degenerate += 1
                continue
            idx.extend(tri)

    bin_ = bytearray()
    views, accs = [], []

    def add(data, target, acc):
        while len(bin_) % 4:
            bin_.append(0)
        views.append({"buffer": 0, "byteOffset": len(bin_), "byteLength": len(data), "target": target})
        bin_.extend(data)
        acc["bufferView"] = len(views) - 1
        accs.append(acc)
        return len(accs) - 1

    mn = [min(p[i] for p in pos) for i in range(3)]
    mx = [max(p[i] for p in pos) for i in range(3)]
    attrs = {"POSITION": add(struct.pack("<%df" % (3 * len(pos)), *[c for p in pos for c in p]), 34962,
                             {"componentType": 5126, "count": len(pos), "type": "VEC3", "min": mn, "max": mx})}
    if use_n:
        attrs["NORMAL"] = add(struct.pack("<%df" % (3 * len(nrm)), *[c for n in nrm for c in n]), 34962,
                              {"componentType": 5126, "count": len(nrm), "type": "VEC3"})
    big = len(pos) > 65535
    ind = add(struct.pack("<%d%s" % (len(idx), "I" if big else "H"), *idx), 34963,
              {"componentType": 5125 if big else 5123, "count": len(idx), "type": "SCALAR"})
    while len(bin_) % 4:
        bin_.append(0)
    doc = {
        "asset": {"version": "2.0", "generator": "radm scripts/obj-to-glb.py", "copyright": a.copyright},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": a.name, "mesh": 0}],
        "meshes": [{"name": a.name, "primitives": [{"attributes": attrs, "indices": ind, "material": 0, "mode": 4}]}],
        "materials": [{"name": "grey", "pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.7, 0.7, 1.0],
                                                                "metallicFactor": 0.0, "roughnessFactor": 1.0}}],
        "accessors": accs,
        "bufferViews": views,
        "buffers": [{"byteLength": len(bin_)}],
    }
    text = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    text += b" " * ((4 - len(text) % 4) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(bin_), 0x004E4942) + bytes(bin_)
    with open(a.output, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)
    print("obj: %d v, %d vn, faces by corner count %s; normals %s; glb: %d vertices, %d triangles (%d degenerate dropped), bbox %s..%s"
          % (len(V), len(VN), polys, "kept" if use_n else "omitted", len(pos), len(idx) // 3, degenerate, mn, mx))


if __name__ == "__main__":
    main()
