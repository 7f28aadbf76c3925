"""stability.py: the stability suite, `radm bake` on stiff and
extreme scenes as a user runs it. Each case either is handled, with its error
stated and asserted against a bound, or refused with a clear message and its
exit status asserted. docs/STABILITY.md lists the cases and the numbers.

  python3 stability.py --radm RADM --scenegen SCENEGEN --imgdiff IMGDIFF
                       --work DIR CASE

Cases: stiff-0.9, stiff-0.99, stiff-0.999, scale, light, near, degenerate,
tiny, nolight, sealed, and the known-bug cases black, near-emissive,
scenegen-emission (see CMakeLists.txt). Exit 0 when every assertion holds;
1 with the failed assertion on stderr otherwise."""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gltfmini  # noqa: E402
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "harness"))
import radmtest  # noqa: E402

A = None  # the parsed command line


class Failure(Exception):
    pass


def check(cond, what):
    if not cond:
        raise Failure(what)


def run(want, *cmd):
    """Runs cmd in the work folder; asserts its exit status; (stdout, stderr)."""
    p = subprocess.run([str(c) for c in cmd], cwd=A.work, capture_output=True, text=True)
    check(p.returncode == want,
          "%s: exit %d, expected %d\nstdout: %s\nstderr: %s"
          % (" ".join(map(str, cmd)), p.returncode, want, p.stdout[-2000:], p.stderr[-2000:]))
    return p.stdout, p.stderr


def finite_walk(obj):
    radmtest.finite_walk(obj, check)


def bake(scene, out, *opts):
    """radm bake --json; returns (json, stderr) after the no-NaN check."""
    stdout, stderr = run(0, A.radm, "bake", scene, "-o", out, "--json", *opts)
    d = json.loads(stdout)
    finite_walk(d)
    comp = d.get("compression", {})
    if "threshold" in comp and comp["threshold"] is None:
        check(comp.get("sparse_entries", 0) == comp.get("row_corrections", 0),
              "threshold null but a sparse part beyond the row corrections")
    return d, stderr


def gen(kind, out, *opts):
    run(0, A.scenegen, kind, "-o", out, *opts)


def validate(gltf):
    stdout, _ = run(0, A.radm, "validate", gltf)
    check("valid" in stdout, "validate: %s" % stdout)


def render(gltf, image, size=32, *opts):
    stdout, _ = run(0, A.radm, "render", gltf, "-o", image, "--width", size, "--height", size,
                    "--json", "--quiet", *opts)
    d = json.loads(stdout)
    finite_walk(d)
    # The file is readable and of the size asked for.
    run(0, A.imgdiff, image, image, "--size", "%dx%d" % (size, size))
    return d


def close(a, b, rel, absol=0.0):
    return abs(a - b) <= rel * max(abs(a), abs(b)) + absol


def report(name, **numbers):
    print("%s: %s" % (name, json.dumps(numbers, sort_keys=True)))


# --- the cases ---------------------------------------------------------------

def case_stiff(albedo):
    """A closed cube room of albedo a: every row of F sums to 1, so the
    spectral radius of diag(a) F is a and the 3-bounce series leaves out
    about a^3 of the indirect light (the geometric series' tail past k = 3
    over the whole). --bounces inf must stay accurate at a = 0.999."""
    a = float(albedo)
    gen("closed-box", "room.gltf", "--albedo", albedo)
    d3, err3 = bake("room.gltf", "b3.gltf", "--patches", "300", "--bounces", "3")
    ff = d3["form_factors"]
    check(abs(ff["rowsum_mean"] - 1) < 1e-3 and ff["rowsum_max"] < 1 + 2e-3 and ff["rowsum_min"] > 1 - 2e-3,
          "closed room rows do not sum to 1: %s" % ff)
    rho = d3["spectral_radius"]
    check(abs(rho - a) < 2e-3, "spectral radius %g, albedo %g" % (rho, a))
    t = d3["truncation"]
    check(abs(t - rho ** 3) < 0.02, "truncation %g, expected about rho^3 = %g" % (t, rho ** 3))
    check(t > 0.5, "3-bounce truncation %g not large" % t)
    check("leave out" in err3 and "--bounces inf" in err3, "no truncation warning on stderr: %s" % err3)
    check(d3["bounces"] == 3, "bounces %r" % d3["bounces"])
    # What 3 bounces miss shows in the error against the exact solve.
    check(d3["error"]["exact_rel_rms"] > 0.3, "3 bounces in a stiff room: exact_rel_rms %g" % d3["error"]["exact_rel_rms"])
    di, erri = bake("room.gltf", "binf.gltf", "--patches", "300", "--bounces", "inf")
    check(di["bounces"] == "inf" and di["truncation"] == 0, "inf: bounces %r truncation %r" % (di["bounces"], di["truncation"]))
    check("leave out" not in erri, "inf still warns: %s" % erri)
    e = di["error"]
    check(e["exact_rel_rms"] < 0.02, "inf: exact_rel_rms %g >= 2%%" % e["exact_rel_rms"])
    check(e["exact_max_rel"] < 0.05, "inf: exact_max_rel %g >= 5%%" % e["exact_max_rel"])
    # float32 rounding in the transfer grows with the condition number of
    # I - M, 1 / (1 - a): 1e-7 of it (the symmetric inverse gives about half that)
    bound = 1e-7 / (1 - a)
    check(e["uncompressed_exact_rel_rms"] < bound, "inf: uncompressed_exact_rel_rms %g >= %g"
          % (e["uncompressed_exact_rel_rms"], bound))
    check(di["patches"] == d3["patches"] and di["bytes"]["total"] <= 1.1 * d3["bytes"]["total"],
          "inf costs more bytes: %d vs %d" % (di["bytes"]["total"], d3["bytes"]["total"]))
    validate("binf.gltf")
    report("stiff-%s" % albedo, patches=d3["patches"], spectral_radius=rho, truncation=t,
           exact_rel_rms_3=d3["error"]["exact_rel_rms"], exact_rel_rms_inf=e["exact_rel_rms"],
           exact_max_rel_inf=e["exact_max_rel"], uncompressed_exact_rel_rms_inf=e["uncompressed_exact_rel_rms"],
           rowsum=[ff["rowsum_min"], ff["rowsum_mean"], ff["rowsum_max"]])


def case_scale():
    """The Cornell box at 1 mm and 10 km scale: the pipeline is scale-free
    (voxel in metres scales with the scene, form factors are ratios), so the
    same patches, the same error figures and the same images."""
    res = {}
    for s in ("1", "0.001", "10000"):
        gen("cornell", "c%s.gltf" % s, "--scale", s)
        d, _ = bake("c%s.gltf" % s, "b%s.gltf" % s, "--patches", "300", "--quiet")
        validate("b%s.gltf" % s)
        r = render("b%s.gltf" % s, "r%s.exr" % s, 48)
        res[s] = (d, r)
    d1, r1 = res["1"]
    for s in ("0.001", "10000"):
        d, r = res[s]
        check(d["patches"] == d1["patches"], "scale %s: %d patches vs %d" % (s, d["patches"], d1["patches"]))
        check(close(d["voxel_size"], d1["voxel_size"] * float(s), 1e-5), "scale %s: voxel %g" % (s, d["voxel_size"]))
        for k in ("transfer_rel_fro", "radiosity_rel_rms", "exact_rel_rms", "uncompressed_exact_rel_rms"):
            check(close(d["error"][k], d1["error"][k], 1e-3, 1e-7),
                  "scale %s: %s %g vs %g" % (s, k, d["error"][k], d1["error"][k]))
        for k in ("spectral_radius", "truncation"):
            check(close(d[k], d1[k], 1e-4), "scale %s: %s %g vs %g" % (s, k, d[k], d1[k]))
        for k in ("rowsum_mean", "rowsum_max"):
            check(close(d["form_factors"][k], d1["form_factors"][k], 1e-4), "scale %s: %s" % (s, k))
        for c in range(3):
            check(close(r["mean"][c], r1["mean"][c], 1e-4), "scale %s: image mean %s vs %s" % (s, r["mean"], r1["mean"]))
        out, _ = run(0, A.imgdiff, "r%s.exr" % s, "r1.exr", "--size", "48x48", "--rms", "1e-3", "--max", "1e-2")
        report("scale-%s" % s, patches=d["patches"], voxel=d["voxel_size"],
               radiosity_rel_rms=d["error"]["radiosity_rel_rms"], exact_rel_rms=d["error"]["exact_rel_rms"],
               image_vs_1=json.loads(out))
    report("scale-1", patches=d1["patches"], voxel=d1["voxel_size"],
           radiosity_rel_rms=d1["error"]["radiosity_rel_rms"], exact_rel_rms=d1["error"]["exact_rel_rms"])


def emission_scaled(src, dst, factor):
    """The same glTF with every emissive strength times factor (written here,
    not by radm-scenegen --emission: see the scenegen-emission case)."""
    with open(os.path.join(A.work, src)) as f:
        doc = json.load(f)
    n = 0
    for m in doc["materials"]:
        if "emissiveFactor" in m:
            ext = m.setdefault("extensions", {}).setdefault("KHR_materials_emissive_strength", {"emissiveStrength": 1.0})
            ext["emissiveStrength"] = ext["emissiveStrength"] * factor
            n += 1
    check(n > 0, "%s has no emissive material" % src)
    used = doc.setdefault("extensionsUsed", [])
    if "KHR_materials_emissive_strength" not in used:
        used.append("KHR_materials_emissive_strength")
    # The buffer is the .bin beside src; keep the relative uri valid.
    with open(os.path.join(A.work, dst), "w") as f:
        json.dump(doc, f)


def case_light():
    """Emission x 1e-6 and x 1e6: the transfer does not depend on the light
    (same encoded bytes), the relative errors are unchanged, the image
    scales by the factor with no overflow or underflow."""
    gen("cornell", "e1.gltf")
    emission_scaled("e1.gltf", "e1e-6.gltf", 1e-6)
    emission_scaled("e1.gltf", "e1e6.gltf", 1e6)
    res = {}
    for tag in ("1", "1e-6", "1e6"):
        d, _ = bake("e%s.gltf" % tag, "b%s.gltf" % tag, "--patches", "300", "--quiet")
        validate("b%s.gltf" % tag)
        info = json.loads(run(0, A.radm, "info", "--json", "b%s.radm" % tag)[0])
        finite_walk(info)
        r = render("b%s.gltf" % tag, "r%s.exr" % tag, 32)
        res[tag] = (d, info, r)
    d1, i1, r1 = res["1"]
    check(all(m > 0 for m in r1["mean"]), "x1 image black: %s" % r1["mean"])
    for tag, factor in (("1e-6", 1e-6), ("1e6", 1e6)):
        d, info, r = res[tag]
        for k in ("radiosity_rel_rms", "radiosity_max_rel", "exact_rel_rms", "uncompressed_exact_rel_rms"):
            check(close(d["error"][k], d1["error"][k], 0.01, 1e-7),
                  "x%s: %s %g vs %g at x1" % (tag, k, d["error"][k], d1["error"][k]))
        check(info["channel_params"] == i1["channel_params"], "x%s: channel parameters changed: %s vs %s"
              % (tag, info["channel_params"], i1["channel_params"]))
        sec = {s["name"]: s["crc32"] for s in info["sections"]}
        sec1 = {s["name"]: s["crc32"] for s in i1["sections"]}
        for name in ("DENS", "SPRS", "EMIT"):
            if name in sec1:
                check(sec.get(name) == sec1[name], "x%s: section %s differs" % (tag, name))
        for c in range(3):
            check(close(r["mean"][c], r1["mean"][c] * factor, 1e-4),
                  "x%s: image mean %s, x1 %s" % (tag, r["mean"], r1["mean"]))
        report("light-x%s" % tag, radiosity_rel_rms=d["error"]["radiosity_rel_rms"],
               exact_rel_rms=d["error"]["exact_rel_rms"], image_mean=r["mean"], vmax=d["compression"]["vmax"])
    report("light-x1", radiosity_rel_rms=d1["error"]["radiosity_rel_rms"],
           exact_rel_rms=d1["error"]["exact_rel_rms"], image_mean=r1["mean"], vmax=d1["compression"]["vmax"])


VOXEL = 0.25
FLOOR = gltfmini.quad((0, 0, 0), (0, 0, 1), (1, 0, 1), (1, 0, 0))            # y = 0, faces +y


def lid(d):
    return gltfmini.quad((0, d, 0), (1, d, 0), (1, d, 1), (0, d, 1))        # y = d, faces -y


def case_near():
    """Two unit quads face to face 1e-2 and 1e-4 of a voxel apart, the lid
    emissive, and quads touching at an edge (coplanar neighbours and a right
    angle). A gap thinner than a voxel is inside one voxel layer: the layer's
    top and bottom faces do not take the gap's light (the form factors' rays
    give a hit to a face only when it sees that face's side, so the lid's
    underside belongs to no face of the layer), and only the faces of the
    layer's edge voxels, which look into the slit along its open sides, can
    emit a little of it; the rows stay <= 1 and nothing divides by a tiny
    distance."""
    for gap in ("1e-2", "1e-4"):
        gltfmini.write("near%s.gltf" % gap, [{"tris": FLOOR, "albedo": (0.8, 0.8, 0.8)},
                                             {"tris": lid(float(gap) * VOXEL), "albedo": (0.5, 0.5, 0.5),
                                              "emission": (1, 1, 1)}],
                       light=(1.5, 0.5, 0.5, 1.0))
        d, _ = bake("near%s.gltf" % gap, "bnear%s.gltf" % gap, "--voxel", str(VOXEL), "--quiet")
        ff = d["form_factors"]
        check(ff["rowsum_max"] <= 1.01 and ff["raw_rowsum_max"] <= 1.01,
              "gap %s voxel: rows %g (raw %g) > 1" % (gap, ff["rowsum_max"], ff["raw_rowsum_max"]))
        # 4 x 4 voxels per layer: at most the 16 faces below and around its edge look into the slit
        check(d["compression"]["emitter_columns"] <= 16,
              "gap %s voxel: %d emitter columns, more than the layer's edge faces"
              % (gap, d["compression"]["emitter_columns"]))
        check(d["error"]["exact_rel_rms"] < 0.05, "gap %s voxel: exact_rel_rms %g" % (gap, d["error"]["exact_rel_rms"]))
        validate("bnear%s.gltf" % gap)
        render("bnear%s.gltf" % gap, "near%s.exr" % gap, 16)
        report("near-gap-%s" % gap, patches=d["patches"], matrix_size=d["matrix_size"],
               rowsum=[ff["rowsum_min"], ff["rowsum_mean"], ff["rowsum_max"]], error=d["error"],
               spectral_radius=d["spectral_radius"])
    side = gltfmini.quad((1, 0, 0), (1, 0, 1), (2, 0, 1), (2, 0, 0))          # coplanar, shares x = 1
    wall = gltfmini.quad((1, 0, 0), (1, 0, 1), (1, 1, 1), (1, 1, 0))          # x = 1, faces -x
    gltfmini.write("touch.gltf", [{"tris": FLOOR, "albedo": (0.8, 0.8, 0.8)},
                                  {"tris": side, "albedo": (0.6, 0.6, 0.6)},
                                  {"tris": wall, "albedo": (0.7, 0.7, 0.7)}],
                   light=(0.5, 0.7, 0.5, 1.0))
    d, _ = bake("touch.gltf", "btouch.gltf", "--voxel", str(VOXEL), "--quiet")
    ff = d["form_factors"]
    check(ff["rowsum_max"] <= 1.01 and ff["raw_rowsum_max"] <= 1.01, "touching: rows %s" % ff)
    # The floor's faces by the wall see it (a right-angle corner: about 0.2 or more).
    check(ff["rowsum_max"] > 0.15, "touching: no face sees the wall (%s)" % ff)
    check(d["error"]["exact_rel_rms"] < 0.05, "touching: exact_rel_rms %g" % d["error"]["exact_rel_rms"])
    validate("btouch.gltf")
    render("btouch.gltf", "touch.exr", 16)
    report("touching", patches=d["patches"], rowsum=[ff["rowsum_min"], ff["rowsum_mean"], ff["rowsum_max"]],
           error=d["error"])


def case_near_emissive():
    """The lid 1e-4 of a voxel above the floor is emissive and no other light
    is there: the bake succeeds (an emitter that lights nothing is legal;
    it once refused its own output here for want of an emitter column)."""
    gltfmini.write("nearE.gltf", [{"tris": FLOOR, "albedo": (0.8, 0.8, 0.8)},
                                  {"tris": lid(1e-4 * VOXEL), "albedo": (0.5, 0.5, 0.5), "emission": (1, 1, 1)}])
    d, _ = bake("nearE.gltf", "bnearE.gltf", "--voxel", str(VOXEL), "--quiet")
    check(d["form_factors"]["rowsum_max"] <= 1.01, "rowsum_max")
    validate("bnearE.gltf")


def case_degenerate():
    """A zero-area and a collinear triangle beside a good quad: dropped with
    a warning, the bake goes on. A NaN position: refused, exit 1, naming
    the file and the accessor, nothing written."""
    zero = [((0.2, 0, 0.2), (0.2, 0, 0.2), (0.5, 0, 0.5))]
    line = [((0, 0, 0), (0.5, 0, 0.5), (1, 0, 1))]
    gltfmini.write("degen.gltf", [{"tris": FLOOR + zero + line, "albedo": (0.8, 0.8, 0.8)}],
                   light=(0.5, 1.0, 0.5, 1.0))
    d, err = bake("degen.gltf", "bdegen.gltf", "--voxel", str(VOXEL))
    check("degenerate" in err and "degen.gltf" in err, "no warning about the dropped triangles: %s" % err)
    check(d["patches"] > 0, "no patches")
    warning = [l for l in err.splitlines() if "degenerate" in l][0]
    validate("bdegen.gltf")
    nan = float("nan")
    gltfmini.write("nan.gltf", [{"tris": FLOOR + [((0, nan, 0), (1, 0, 0), (0, 0, 1))], "albedo": (0.8, 0.8, 0.8)}],
                   light=(0.5, 1.0, 0.5, 1.0))
    _, err = run(1, A.radm, "bake", "nan.gltf", "-o", "bnan.gltf")
    check("nan.gltf" in err and "non-finite" in err and "POSITION" in err, "unclear NaN message: %s" % err)
    check(not os.path.exists(os.path.join(A.work, "bnan.gltf")) and not os.path.exists(os.path.join(A.work, "bnan.radm")),
          "a refused bake wrote files")
    report("degenerate", patches=d["patches"], warning=warning, refused=err.strip())


def add_camera(path, eye, quat):
    """Adds a perspective camera at eye with rotation quat (x, y, z, w) to a
    scenegen glTF (box-n and single-quad have none; the default view from +Z
    sees box-n's faces from behind: its open side is z = 0)."""
    p = os.path.join(A.work, path)
    with open(p) as f:
        doc = json.load(f)
    doc["cameras"] = [{"type": "perspective", "perspective": {"yfov": 1.0, "znear": 0.01, "aspectRatio": 1}}]
    doc["nodes"].append({"name": "camera", "camera": 0, "translation": list(eye), "rotation": list(quat)})
    doc["scenes"][doc.get("scene", 0)]["nodes"].append(len(doc["nodes"]) - 1)
    with open(p, "w") as f:
        json.dump(doc, f)


def case_tiny():
    """The smallest voxel models. One quad inside one 2 m voxel: its six
    faces, which see none of each other (a convex cube), so the matrix is
    empty (M = 0) and the image is the direct light; the first 3 or 5 faces
    of a unit cube at 2 m voxels: a handful of voxels. Two small quads facing each other a voxel apart: two voxels
    whose facing faces see each other, a matrix of 2 (not a multiple of the
    BC1 block of 4)."""
    for n, kind, opts in ((1, "single-quad", ["--light", "point"]),
                          (3, "box-n", ["--n", "3", "--light", "point"]),
                          (5, "box-n", ["--n", "5", "--light", "point"])):
        gen(kind, "t%d.gltf" % n, *opts)
        if n == 1:   # above the quad, looking down (-y)
            add_camera("t%d.gltf" % n, (0.5, 2.5, 0.5), (-math.sqrt(0.5), 0, 0, math.sqrt(0.5)))
        else:        # in front of the open side z = 0, looking along +z
            add_camera("t%d.gltf" % n, (0.5, 0.5, -1.2), (0, 1, 0, 0))
        d, _ = bake("t%d.gltf" % n, "bt%d.gltf" % n, "--voxel", "2", "--quiet")
        if n == 1:  # one voxel: six faces that see none of each other
            check(d["patches"] == 6 and d["matrix_size"] == 0,
                  "a quad in one voxel: %d patches, matrix %d" % (d["patches"], d["matrix_size"]))
            check(d["form_factors"]["rowsum_max"] == 0, "one voxel: its faces see each other %s" % d["form_factors"])
        else:       # the grid offset that brings its planes to faces may cut the cube over 2 voxels a side
            check(6 <= d["patches"] <= 24 and d["matrix_size"] <= d["patches"],
                  "%d faces of a cube: %d patches, matrix %d" % (n, d["patches"], d["matrix_size"]))
        validate("bt%d.gltf" % n)
        r = render("bt%d.gltf" % n, "t%d.exr" % n, 16)
        check(all(m > 0 for m in r["mean"]), "%d faces: black image %s" % (n, r["mean"]))
        report("tiny-%d" % n, patches=d["patches"], matrix_size=d["matrix_size"], error=d["error"],
               bytes=d["bytes"]["total"], image_mean=r["mean"])
    low = gltfmini.quad((0.1, 0.1, 0.1), (0.1, 0.1, 0.4), (0.4, 0.1, 0.4), (0.4, 0.1, 0.1))    # y = 0.1, faces +y
    high = gltfmini.quad((0.1, 1.1, 0.1), (0.4, 1.1, 0.1), (0.4, 1.1, 0.4), (0.1, 1.1, 0.4))   # y = 1.1, faces -y
    gltfmini.write("t2.gltf", [{"tris": low, "albedo": (0.8, 0.8, 0.8)},
                               {"tris": high, "albedo": (0.5, 0.5, 0.5)}],
                   light=(0.25, 0.6, 0.25, 1.0), camera=(0.25, 0.6, 2.0))
    d, _ = bake("t2.gltf", "bt2.gltf", "--voxel", "0.5", "--quiet")
    check(d["patches"] == 12 and d["matrix_size"] == 2, "two voxels: %d patches, matrix %d" % (d["patches"], d["matrix_size"]))
    check(d["error"]["radiosity_rel_rms"] < 0.05, "two voxels: radiosity_rel_rms %g" % d["error"]["radiosity_rel_rms"])
    validate("bt2.gltf")
    r = render("bt2.gltf", "t2.exr", 16)
    report("tiny-2-voxels", patches=d["patches"], matrix_size=d["matrix_size"], error=d["error"],
           bytes=d["bytes"]["total"], image_mean=r["mean"])


def case_nolight():
    """The Cornell box with no light: the bake succeeds, every radiosity 0,
    the image black, the error figures 0 (not NaN)."""
    gen("cornell", "dark.gltf", "--light", "none")
    d, _ = bake("dark.gltf", "bdark.gltf", "--patches", "300", "--quiet")
    for k in ("radiosity_rel_rms", "exact_rel_rms", "uncompressed_exact_rel_rms"):
        check(d["error"][k] == 0, "no light: %s = %g" % (k, d["error"][k]))
    check(d["compression"]["emitter_columns"] == 0 and "EMIT" not in d["bytes"], "no light but emitter columns")
    validate("bdark.gltf")
    r = render("bdark.gltf", "dark.exr", 32)
    check(r["mean"] == [0, 0, 0], "no light: image mean %s" % r["mean"])
    report("nolight", patches=d["patches"], error=d["error"], image_mean=r["mean"])


def case_sealed():
    """Two closed rooms 1 mm apart (a wall far thinner than a voxel, the
    classic leak), the left one lit: seen from a camera added inside the
    sealed right room, no light: direct exactly 0, the indirect light below
    1e-3 of the lit room's (what BC1 noise may leave), at 3 bounces and inf."""
    gen("two-rooms", "rooms0.gltf")
    with open(os.path.join(A.work, "rooms0.gltf")) as f:
        doc = json.load(f)
    cam = [n for n in doc["nodes"] if "camera" in n][0]
    check(cam["translation"][0] < 1, "two-rooms camera not in the left room: %s" % cam)
    doc["nodes"].append({"name": "camera_right", "camera": cam["camera"], "rotation": cam["rotation"],
                         "translation": [cam["translation"][0] + 1.001] + cam["translation"][1:]})
    doc["scenes"][doc.get("scene", 0)]["nodes"].append(len(doc["nodes"]) - 1)
    with open(os.path.join(A.work, "rooms.gltf"), "w") as f:
        json.dump(doc, f)
    out = {}
    for b in ("3", "inf"):
        d, _ = bake("rooms.gltf", "b%s.gltf" % b, "--patches", "300", "--bounces", b, "--quiet")
        validate("b%s.gltf" % b)
        lit = render("b%s.gltf" % b, "lit%s.exr" % b, 32, "--camera", "0")["mean"][0]
        dark = render("b%s.gltf" % b, "dark%s.exr" % b, 32, "--camera", "1")["mean"][0]
        direct = render("b%s.gltf" % b, "darkd%s.exr" % b, 32, "--camera", "1", "--direct-only")["mean"]
        check(lit > 0, "the lit room is black")
        check(direct == [0, 0, 0], "direct light in the sealed room: %s" % direct)
        check(dark <= 1e-3 * lit, "%s bounces: sealed room %g, lit room %g" % (b, dark, lit))
        out[b] = (lit, dark, d["error"]["exact_rel_rms"])
        report("sealed-%s" % b, patches=d["patches"], lit_mean=lit, sealed_mean=dark, leak=dark / lit,
               exact_rel_rms=d["error"]["exact_rel_rms"])


def case_black():
    """KNOWN BUG (not in ctest): every albedo 0, one light. Wanted: the bake
    succeeds, the indirect light is 0 (the image with and without the .radm
    the same). Now: exit 1 'section META (spec 5) (byte 416): the
    description breaks the spec: channel 0 vmax 0 is not > 0' (the all-zero
    transfer gives vmax 0, which the container refuses), naming no file."""
    gen("black", "black.gltf")
    d, _ = bake("black.gltf", "bblack.gltf", "--patches", "300", "--quiet")
    check(d["spectral_radius"] == 0, "black: spectral radius %g" % d["spectral_radius"])
    for k in ("radiosity_rel_rms", "exact_rel_rms"):
        check(d["error"][k] == 0, "black: %s = %g" % (k, d["error"][k]))
    validate("bblack.gltf")
    render("bblack.gltf", "black.exr", 32)
    render("bblack.gltf", "black-direct.exr", 32, "--direct-only")
    run(0, A.imgdiff, "black.exr", "black-direct.exr", "--rms", "0", "--max", "0")


def case_scenegen_emission():
    """KNOWN BUG (not in ctest): radm-scenegen --emission E with a total
    emission of at most 1 (Cornell's 17 x 1e-6) writes the normalised
    emissiveFactor (1, 0.706, 0.235) and drops the strength, so the light is
    1/(17e-6) = 59000 x too bright (emission / max instead of emission).
    Wanted: the image mean at --emission 1e-6 is 1e-6 x the one at 1."""
    gen("cornell", "s1.gltf")
    gen("cornell", "s2.gltf", "--emission", "1e-6")
    means = []
    for tag in ("s1", "s2"):
        bake(tag + ".gltf", "b" + tag + ".gltf", "--patches", "150", "--quiet")
        means.append(render("b" + tag + ".gltf", tag + ".exr", 16)["mean"])
    for c in range(3):
        check(close(means[1][c], means[0][c] * 1e-6, 1e-3), "--emission 1e-6: mean %s, at 1: %s" % (means[1], means[0]))


CASES = {
    "stiff-0.9": lambda: case_stiff("0.9"),
    "stiff-0.99": lambda: case_stiff("0.99"),
    "stiff-0.999": lambda: case_stiff("0.999"),
    "scale": case_scale,
    "light": case_light,
    "near": case_near,
    "degenerate": case_degenerate,
    "tiny": case_tiny,
    "nolight": case_nolight,
    "sealed": case_sealed,
    "black": case_black,
    "near-emissive": case_near_emissive,
    "scenegen-emission": case_scenegen_emission,
}


def main():
    global A
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--radm", required=True)
    ap.add_argument("--scenegen", required=True)
    ap.add_argument("--imgdiff", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("case", choices=sorted(CASES))
    A = ap.parse_args()
    A.work = os.path.abspath(A.work)
    A.radm, A.scenegen, A.imgdiff = (os.path.abspath(x) for x in (A.radm, A.scenegen, A.imgdiff))
    shutil.rmtree(A.work, ignore_errors=True)
    os.makedirs(A.work)
    os.chdir(A.work)  # gltfmini.write takes paths relative to the work folder
    try:
        CASES[A.case]()
    except Failure as e:
        print("FAIL %s: %s" % (A.case, e), file=sys.stderr)
        return 1
    print("PASS %s" % A.case)
    return 0


if __name__ == "__main__":
    sys.exit(main())
