"""gltfmini.py: writes small glTF 2.0 scenes by hand (triangles, one material
per primitive, optional point light, optional camera), with the buffer as a
base64 data: URI, for the cases radm-scenegen has no kind for: nearly
coincident and touching quads, degenerate triangles, NaN positions."""
import base64
import json
import struct


def quad(p0, p1, p2, p3):
    """Two triangles (p0 p1 p2) and (p0 p2 p3); counter-clockwise seen from
    the side the face points to."""
    return [(p0, p1, p2), (p0, p2, p3)]


def write(path, prims, light=None, camera=None):
    """prims: list of dicts {"tris": [(a, b, c), ...], "albedo": (r, g, b),
    "emission": (r, g, b) or None}. light: (x, y, z, intensity) point light
    in candela. camera: ((x, y, z) eye looking down -z) or None."""
    blob = bytearray()
    accessors, views, meshes_prims, materials = [], [], [], []
    for i, p in enumerate(prims):
        pos = [c for tri in p["tris"] for v in tri for c in v]
        offset = len(blob)
        blob += struct.pack("<%df" % len(pos), *pos)
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": 4 * len(pos)})
        finite = [c for c in pos if c == c]
        lo = [min(pos[k::3]) for k in range(3)] if len(finite) == len(pos) else [0, 0, 0]
        hi = [max(pos[k::3]) for k in range(3)] if len(finite) == len(pos) else [0, 0, 0]
        accessors.append({"bufferView": i, "componentType": 5126, "count": len(pos) // 3,
                          "type": "VEC3", "min": lo, "max": hi})
        m = {"name": "m%d" % i, "pbrMetallicRoughness": {
            "baseColorFactor": list(p["albedo"]) + [1], "metallicFactor": 0, "roughnessFactor": 1}}
        if p.get("emission"):
            m["emissiveFactor"] = list(p["emission"])
        materials.append(m)
        meshes_prims.append({"attributes": {"POSITION": i}, "material": i})
    doc = {"asset": {"version": "2.0", "generator": "radm tests/stability/gltfmini.py"},
           "scene": 0, "scenes": [{"nodes": [0]}],
           "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": meshes_prims}],
           "materials": materials, "accessors": accessors, "bufferViews": views,
           "buffers": [{"byteLength": len(blob),
                        "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode()}]}
    if light is not None:
        doc["extensionsUsed"] = ["KHR_lights_punctual"]
        doc["extensions"] = {"KHR_lights_punctual": {"lights": [
            {"type": "point", "color": [1, 1, 1], "intensity": light[3]}]}}
        doc["nodes"].append({"translation": list(light[:3]), "extensions": {"KHR_lights_punctual": {"light": 0}}})
        doc["scenes"][0]["nodes"].append(len(doc["nodes"]) - 1)
    if camera is not None:
        doc["cameras"] = [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01, "aspectRatio": 1}}]
        doc["nodes"].append({"translation": list(camera), "camera": 0})
        doc["scenes"][0]["nodes"].append(len(doc["nodes"]) - 1)
    with open(path, "w") as f:
        json.dump(doc, f, allow_nan=True)
