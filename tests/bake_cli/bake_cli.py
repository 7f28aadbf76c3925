"""bake_cli.py: `radm bake` end to end, as a user runs it (the command
line's contract: docs/CLI.md): exit statuses,
the --json object, same bytes whatever --threads, the leave-out rules, and
the baked glTF against the Khronos validator and `radm validate`.

  python3 bake_cli.py --radm RADM --scenegen SCENEGEN --work DIR
                      [--node NODE --validator VALIDATE.MJS]
                      [--assimp-models DIR] CASE

Cases: usage, input, memory, json, threads, leaveout, tiles, validate, meshopt,
inf, generator, convergence, fins, perpatch, files. Exit 0 when every assertion holds; 1 with the failed one on
stderr otherwise."""
import argparse
import json
import math
import os
import time
import shutil
import struct
import subprocess
import sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "harness"))
import radmtest  # noqa: E402
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "stability"))
import gltfmini  # noqa: E402

A = None
CORNELL = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples", "cornell", "cornell.gltf")


class Failure(Exception):
    pass


SKIPPED = []


def require(present, what, hint):
    """An optional tool: True when present. Missing under CI=true is a
    failure naming the install hint; elsewhere the case goes on without that
    part and the program exits 77 at the end (ctest: "Skipped")."""
    if present:
        return True
    if os.environ.get("CI") == "true":
        raise Failure("%s not found (CI=true: a missing tool fails the test): %s" % (what, hint))
    print("SKIP: %s not found: %s" % (what, hint))
    SKIPPED.append(what)
    return False


def check(cond, what):
    if not cond:
        raise Failure(what)


def run(want, *cmd, cwd=None):
    p = subprocess.run([str(c) for c in cmd], cwd=cwd or A.work, capture_output=True, text=True)
    check(p.returncode == want,
          "%s: exit %d, expected %d\nstdout: %s\nstderr: %s"
          % (" ".join(map(str, cmd)), p.returncode, want, p.stdout[-2000:], p.stderr[-2000:]))
    return p.stdout, p.stderr


def w(*names):
    return os.path.join(A.work, *names)


def nothing_written(stem):
    left = [f for f in os.listdir(A.work) if f.startswith(stem + ".") or f.startswith(stem + "-")]
    check(not left, "a refused bake left files: %s" % left)


def finite_walk(obj):
    radmtest.finite_walk(obj, check)


def one_object(stdout):
    """Exactly one JSON object on stdout, nothing else."""
    text = stdout.strip()
    obj, end = json.JSONDecoder().raw_decode(text)
    check(end == len(text), "more than one JSON value on stdout: %r" % text[end:end + 80])
    check(isinstance(obj, dict), "stdout is not a JSON object")
    return obj


def bake(scene, out, *opts, cwd=None):
    stdout, stderr = run(0, A.radm, "bake", scene, "-o", out, "--json", "--quiet", *opts, cwd=cwd)
    d = one_object(stdout)
    finite_walk(d)
    return d


def info(radm):
    return one_object(run(0, A.radm, "info", "--json", radm)[0])


def sections(inf):
    return [s["name"] for s in inf["sections"]]


# --- the cases ---------------------------------------------------------------

def case_usage():
    """Bad options: exit 2, the usage line on stderr, nothing written."""
    bad = [["--bounces", "0"], ["--bounces", "-3"], ["--bounces", "many"], ["--bounces"],
           ["--threshold", "-1"], ["--threshold", "0"], ["--order", "bogus"], ["--split", "half"],
           ["--log-range", "wide"], ["--encoder", "nvtt"], ["--decoder", "intel"], ["--feed", "both"],
           ["--patches", "0"], ["--voxel", "-1"], ["--tile", "6"], ["--threads", "0"],
           ["--max-memory", "lots"], ["--max-bytes", "1K"], ["--max-bytes", "big"], ["--receivers", "1"], ["--receivers", "9"], ["--receiver-rays", "64"],
           ["--receivers", "2", "--distributed"], ["--bogus"]]
    for opts in bad:
        _, err = run(2, A.radm, "bake", CORNELL, "-o", "u.gltf", *opts)
        check("usage: radm bake" in err, "%s: no usage on stderr: %s" % (opts, err))
        check(opts[0] in err, "%s: the message does not name the option: %s" % (opts, err))
    run(2, A.radm, "bake", CORNELL)                    # no -o
    run(2, A.radm, "bake", "-o", "u.gltf")             # no input
    run(2, A.radm, "bake", CORNELL, "-o", "u.txt")     # not .gltf/.glb
    nothing_written("u")
    out, _ = run(0, A.radm, "bake", "--help")
    check(out.startswith("usage: radm bake"), "--help: %s" % out[:80])
    print("usage: %d bad option sets refused with exit 2" % len(bad))


def case_input():
    """Missing or malformed input: exit 1, the message names the file (and
    the place), nothing written."""
    _, err = run(1, A.radm, "bake", w("no-such.gltf"), "-o", "u.gltf")
    check("no-such.gltf" in err, "missing input: %s" % err)
    with open(w("trunc.gltf"), "w") as f:
        f.write('{"asset": {"version": "2.0"}, "meshes": [')
    _, err = run(1, A.radm, "bake", "trunc.gltf", "-o", "u.gltf")
    check("trunc.gltf" in err, "truncated JSON: %s" % err)
    with open(w("empty.gltf"), "w") as f:
        f.write('{"asset": {"version": "2.0"}}')
    _, err = run(1, A.radm, "bake", "empty.gltf", "-o", "u.gltf")
    check("empty.gltf" in err, "a glTF with no triangles: %s" % err)
    with open(w("notgltf.glb"), "wb") as f:
        f.write(b"\x00" * 64)
    _, err = run(1, A.radm, "bake", "notgltf.glb", "-o", "u.glb")
    check("notgltf.glb" in err, "a .glb of zeros: %s" % err)
    # An output folder that does not exist is created; one that cannot be
    # (a file is in the way) is refused at once, naming the output.
    run(0, A.radm, "bake", CORNELL, "-o", w("new-dir", "sub", "u.gltf"), "--patches", "150", "--quiet")
    check(os.path.isfile(w("new-dir", "sub", "u.gltf")) and os.path.isfile(w("new-dir", "sub", "u.radm")),
          "the output folder was not created")
    with open(w("a-file"), "w") as f:
        f.write("x")
    t0 = time.time()
    _, err = run(1, A.radm, "bake", CORNELL, "-o", w("a-file", "sub", "u.gltf"), "--patches", "150")
    check("a-file" in err and time.time() - t0 < 5, "unwritable output folder: %s" % err)
    n = 0
    if require(A.assimp_models and os.path.isdir(A.assimp_models), A.assimp_models or "assimp-testmodels",
               "apt-get install assimp-testmodels, or run bash scripts/setup.sh"):
        for rel in ("IndexOutOfRange/IndexOutOfRange.gltf", "IndexOutOfRange/AllIndicesOutOfRange.gltf",
                    "MissingBin/BoxTextured.gltf", "RecursiveNodes/RecursiveNodes.gltf",
                    "wrongTypes/badArray.gltf", "wrongTypes/badObject.gltf", "wrongTypes/badString.gltf",
                    "BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb"):
            path = os.path.join(A.assimp_models, rel)
            check(os.path.exists(path), "%s is missing from assimp-testmodels" % path)
            _, err = run(1, A.radm, "bake", path, "-o", "u.glb" if path.endswith(".glb") else "u.gltf")
            # The file, and the place: a JSON pointer or the missing buffer.
            place = "BoxTextured0.bin" if rel.startswith("MissingBin") else ": /"
            check(os.path.basename(path) in err and place in err,
                  "%s: the message names no file and place: %s" % (rel, err))
            n += 1
        # A texture file that is missing: a warning that says "not found" with
        # its path, and the bake goes on with the material's factor.
        src = os.path.join(A.assimp_models, "BoxTextured-glTF")
        with open(os.path.join(src, "BoxTextured.gltf")) as f:
            text = f.read().replace("CesiumLogoFlat.png", "missing_logo.png")
        with open(w("notex.gltf"), "w") as f:
            f.write(text)
        shutil.copy(os.path.join(src, "BoxTextured0.bin"), w("BoxTextured0.bin"))
        _, err = run(0, A.radm, "bake", "notex.gltf", "--plan")
        check("missing_logo.png not found" in err, "a missing texture file: %s" % err)
    nothing_written("u")
    # Outputs that are the input's own files (issue 27): the input itself,
    # and a buffer the input reads that the bake's .radm would replace. Each
    # refused before any work, naming both; the files are untouched.
    shutil.copy(CORNELL, w("in.gltf"))
    shutil.copy(os.path.join(os.path.dirname(CORNELL), "cornell.bin"), w("out.radm"))
    with open(w("in.gltf")) as f:
        doc = json.load(f)
    doc["buffers"][0]["uri"] = "out.radm"
    with open(w("in.gltf"), "w") as f:
        json.dump(doc, f)
    before = [open(w(x), "rb").read() for x in ("in.gltf", "out.radm")]
    _, err = run(1, A.radm, "bake", "in.gltf", "-o", "in.gltf", "--patches", "150")
    check("in.gltf" in err and "input" in err, "-o the input: %s" % err)
    _, err = run(1, A.radm, "bake", "in.gltf", "-o", "out.gltf", "--patches", "150")
    check("out.radm" in err and "in.gltf" in err, "the .radm over the input's buffer: %s" % err)
    _, err = run(1, A.radm, "bake", "in.gltf", "-o", w("sub", "..", "out.gltf"), "--patches", "150")
    check(not os.path.exists(w("out.gltf")), "a refused bake wrote out.gltf")
    check([open(w(x), "rb").read() for x in ("in.gltf", "out.radm")] == before, "a refused bake changed its input")
    print("input: 5 own malformed inputs and %d assimp ones refused with exit 1; outputs over the input refused" % n)


def case_memory():
    """--max-memory below the need: exit 3 with the numbers, nothing
    written; a generous limit bakes."""
    _, err = run(3, A.radm, "bake", CORNELL, "-o", "m.gltf", "--max-memory", "1K", "--patches", "300")
    check("max-memory" in err and any(c.isdigit() for c in err), "no numbers in the refusal: %s" % err)
    nothing_written("m")
    d = bake(CORNELL, "m.gltf", "--max-memory", "1G", "--patches", "150")
    check(os.path.exists(w("m.gltf")) and os.path.exists(w("m.radm")), "1G limit did not bake")
    print("memory: refused: %s; 1G: %d patches" % (err.strip(), d["patches"]))
    # --max-bytes: the plan takes fewer patches than the default's 8k (a
    # 10 MB file) and the file fits, valid; a voxel no budget can hold is
    # refused after the bake, naming the patches that would fit
    b = bake(CORNELL, "b.gltf", "--max-bytes", "2M")
    size = os.path.getsize(w("b.radm"))
    check(size <= 2 * 1048576, "--max-bytes 2M: %d bytes" % size)
    check(b["plan"]["chosen_by"] == "bytes" and b["patches"] < 4096, "--max-bytes 2M: %d patches, chosen by %s"
          % (b["patches"], b["plan"]["chosen_by"]))
    check(b["plan"]["file_bytes"] <= 2 * 1048576, "plan's file_bytes %d over the budget" % b["plan"]["file_bytes"])
    run(0, A.radm, "validate", w("b.radm"))
    _, err = run(3, A.radm, "bake", CORNELL, "-o", "v.gltf", "--max-bytes", "64K", "--voxel", "0.04", "--quiet")
    check("--max-bytes" in err and "patches would fit" in err and len(err.strip().splitlines()) == 1,
          "the --max-bytes refusal: %s" % err)
    nothing_written("v")
    print("max-bytes: 2M: %d patches, %d bytes; refused: %s" % (b["patches"], size, err.strip()))


INTERFACE_KEYS = ["patches", "channels", "bounces", "bytes", "seconds", "error", "spectral_radius", "truncation"]
MORE_KEYS = ["matrix_size", "feed", "voxel_size", "form_factors", "compression"]
ERROR_KEYS = ["transfer_rel_fro", "radiosity_rel_rms", "radiosity_max_rel", "exact_rel_rms", "exact_max_rel",
              "uncompressed_exact_rel_rms"]


def case_json():
    """--json: one object with the INTERFACE keys; the byte counts are the
    file's; the sections are the container's."""
    d = bake(CORNELL, "j.gltf", "--patches", "300")
    for k in INTERFACE_KEYS + MORE_KEYS:
        check(k in d, "--json lacks %s" % k)
    for k in ERROR_KEYS:
        check(k in d["error"], "--json error lacks %s" % k)
    for k in ("rowsum_min", "rowsum_mean", "rowsum_max", "rays"):
        check(k in d["form_factors"], "--json form_factors lacks %s" % k)
    check(d["bounces"] == "inf" and d["feed"] == "direct", "defaults: bounces %r feed %r" % (d["bounces"], d["feed"]))
    check(d["channels"] == 3, "Cornell box: %d channels" % d["channels"])
    check(abs(d["patches"] - 300) < 60, "--patches 300 gave %d" % d["patches"])
    b = d["bytes"]
    size = os.path.getsize(w("j.radm"))
    check(b["total"] == size, "bytes.total %d, the file has %d" % (b["total"], size))
    inf = info(w("j.radm"))
    for s in inf["sections"]:
        check(b.get(s["name"]) == s["bytes"], "section %s: --json %r, radm info %d" % (s["name"], b.get(s["name"]), s["bytes"]))
    for name in ("META", "PTCH", "PERM", "TDIR", "DENS", "PROV", "STAT"):
        check(name in b, "bytes lacks %s" % name)
    check(b["float32_F"] == 4 * d["patches"] ** 2, "float32_F %r, %d patches" % (b["float32_F"], d["patches"]))
    check(b["total"] < b["float32_F"], "the .radm (%d) is not smaller than float32 F (%d)" % (b["total"], b["float32_F"]))
    s = d["seconds"]
    check(s["total"] > 0 and all(v >= 0 for v in s.values()), "seconds: %s" % s)
    check(inf["patches"] == d["patches"] and inf["channels"] == d["channels"] and inf["bounces"] in ("inf", "infinite"),
          "radm info disagrees: %s" % {k: inf.get(k) for k in ("patches", "channels", "bounces")})
    e = d["error"]
    check(e["transfer_rel_fro"] < 0.3 and e["radiosity_rel_rms"] < 0.02, "Cornell box errors: %s" % e)
    check(0.3 < d["spectral_radius"] < 0.8 and d["truncation"] == 0, "Cornell rho %g truncation %g"
          % (d["spectral_radius"], d["truncation"]))
    ff = d["form_factors"]
    check(0 <= ff["rowsum_min"] <= ff["rowsum_mean"] <= ff["rowsum_max"] < 1.1, "rowsums %s" % ff)
    # Without --json, nothing on stdout but the result (no JSON).
    out, _ = run(0, A.radm, "bake", CORNELL, "-o", "j2.gltf", "--patches", "150", "--quiet")
    check("{" not in out, "stdout without --json has JSON: %s" % out[:80])
    # Far fewer patches asked for than the scene allows: a voxel within the
    # box, patches that see each other, and the plan says so.
    out, err = run(0, A.radm, "bake", CORNELL, "--plan", "--json", "--patches", "4")
    p = one_object(out)
    check(0 < p["voxel_size"] <= 0.56 and p["matrix_patches"] > 0, "--patches 4: plan %s" % p)
    _, err = run(0, A.radm, "bake", CORNELL, "--plan", "--patches", "4")
    check("4 patches asked for, %d planned" % p["patches"] in err, "--patches 4: the plan does not say so: %s" % err)
    print("json: %d patches, %d bytes (float32 F %d), errors %s" % (d["patches"], b["total"], b["float32_F"], e))


def case_threads():
    """Same input and options: the same bytes, .radm and .gltf, for 1 and 2
    threads."""
    for t in ("1", "2"):
        os.makedirs(w("t" + t))
        bake(CORNELL, "out.gltf", "--patches", "300", "--threads", t, cwd=w("t" + t))
        bake(CORNELL, "rcv.gltf", "--patches", "300", "--receivers", "2", "--threads", t, cwd=w("t" + t))
    for f in ("out.radm", "out.gltf", "rcv.radm", "rcv.gltf"):
        with open(w("t1", f), "rb") as a, open(w("t2", f), "rb") as b:
            check(a.read() == b.read(), "%s differs between --threads 1 and 2" % f)
    check(any(s["name"] == "RCVR" for s in info(w("t1", "rcv.radm"))["sections"]), "--receivers wrote no RCVR")
    print("threads: out.radm (%d bytes), rcv.radm with receivers (%d bytes) and their glTFs identical for 1 and "
          "2 threads" % (os.path.getsize(w("t1", "out.radm")), os.path.getsize(w("t1", "rcv.radm"))))


def case_leaveout():
    """Leave-out rules: a grey scene stores 1 channel; --threshold none and
    a threshold above the largest entry store no SPRS; a scene with no
    emissive surface stores no EMIT."""
    run(0, A.scenegen, "cornell", "--grey", "-o", "grey.gltf")
    d = bake("grey.gltf", "bgrey.gltf", "--patches", "300")
    inf = info(w("bgrey.radm"))
    check(d["channels"] == 1 and inf["channels"] == 1 and len(inf["channel_params"]) == 1,
          "grey Cornell: %d channels (info %d)" % (d["channels"], inf["channels"]))
    d3 = bake(CORNELL, "bcolour.gltf", "--patches", "300")
    check(d3["channels"] == 3, "colour Cornell: %d channels" % d3["channels"])
    # BC1 holds three channels in one texel, so the grey DENS is no smaller
    # (docs/STABILITY.md); what goes is the 2 channels' parameters.
    check(d["matrix_size"] == d3["matrix_size"] and d["bytes"]["DENS"] <= d3["bytes"]["DENS"],
          "grey DENS %d vs colour %d (matrix %d, %d)" % (d["bytes"]["DENS"], d3["bytes"]["DENS"],
                                                         d["matrix_size"], d3["matrix_size"]))
    check(len(d["compression"]["vmax"]) == 1 and len(d3["compression"]["vmax"]) == 3, "vmax per channel")
    dn = bake(CORNELL, "bnone.gltf", "--patches", "300", "--threshold", "none")
    check("SPRS" not in dn["bytes"] and "SPRS" not in sections(info(w("bnone.radm"))),
          "--threshold none wrote SPRS")
    check(dn["compression"]["sparse_entries"] == 0, "--threshold none: %d sparse entries" % dn["compression"]["sparse_entries"])
    # Above the largest entry (vmax of every channel): no entry is sparse.
    top = max(d3["compression"]["vmax"]) * 1.5
    dt = bake(CORNELL, "btop.gltf", "--patches", "300", "--threshold", "%.6g" % top)
    check("SPRS" not in dt["bytes"] and "SPRS" not in sections(info(w("btop.radm"))),
          "--threshold %g (above vmax) wrote SPRS" % top)
    # Below the largest entry: the entries above it are stored sparse.
    low = max(d3["compression"]["vmax"]) * 0.3
    dl = bake(CORNELL, "blow.gltf", "--patches", "300", "--threshold", "%.6g" % low)
    check("SPRS" in dl["bytes"] and dl["compression"]["sparse_entries"] > 0,
          "--threshold %g (below vmax) wrote no SPRS" % low)
    run(0, A.scenegen, "closed-box", "--light", "point", "-o", "pt.gltf")
    dp = bake("pt.gltf", "bpt.gltf", "--patches", "300")
    check("EMIT" not in dp["bytes"] and "EMIT" not in sections(info(w("bpt.radm"))),
          "no emissive surface but EMIT written")
    check("EMIT" in d3["bytes"], "the Cornell box (emissive light) has no EMIT")
    for f in ("bgrey.gltf", "bnone.gltf", "btop.gltf", "blow.gltf", "bpt.gltf"):
        run(0, A.radm, "validate", f)
    print("leaveout: grey %d channel, DENS %d vs colour %d; no SPRS at none and at %g; no EMIT with a point light"
          % (d["channels"], d["bytes"]["DENS"], d3["bytes"]["DENS"], top))


def case_tiles():
    """Empty tiles are absent: two rooms 0.5 m apart share no light, so with
    the similarity order and 32-texel tiles the blocks between them are zero
    and not stored."""
    run(0, A.scenegen, "two-rooms", "--wall", "0.5", "-o", "rooms0.gltf")
    # A camera in the dark room too, so both rooms have patches (a room no
    # light or camera is in has none).
    with open(w("rooms0.gltf")) as f:
        doc = json.load(f)
    cam = [n for n in doc["nodes"] if "camera" in n][0]
    doc["nodes"].append({"name": "camera_right", "camera": cam["camera"], "rotation": cam["rotation"],
                         "translation": [cam["translation"][0] + 1.5] + cam["translation"][1:]})
    doc["scenes"][doc.get("scene", 0)]["nodes"].append(len(doc["nodes"]) - 1)
    with open(w("rooms.gltf"), "w") as f:
        json.dump(doc, f)
    shutil.copy(w("rooms0.bin"), w("rooms.bin")) if os.path.exists(w("rooms0.bin")) else None
    d = bake("rooms.gltf", "brooms.gltf", "--patches", "600", "--tile", "32", "--order", "similarity")
    c = d["compression"]
    inf = info(w("brooms.radm"))
    check(c["tiles_present"] < c["tiles"], "two rooms: %d of %d tiles present" % (c["tiles_present"], c["tiles"]))
    check(inf["tiles"]["present"] == c["tiles_present"], "radm info tiles %s" % inf["tiles"])
    # One BC1 block (4x4) is 8 bytes per channel: DENS holds the present tiles only.
    check(d["bytes"]["DENS"] < 0.5 * d["matrix_size"] ** 2 * d["channels"],
          "DENS %d not below the full matrix's %d" % (d["bytes"]["DENS"], d["matrix_size"] ** 2 // 2))
    check(d["error"]["radiosity_rel_rms"] < 0.02, "two rooms: radiosity_rel_rms %g" % d["error"]["radiosity_rel_rms"])
    run(0, A.radm, "validate", "brooms.gltf")
    print("tiles: %d of %d tiles present, DENS %d bytes" % (c["tiles_present"], c["tiles"], d["bytes"]["DENS"]))


def case_validate():
    """The baked glTF: the Khronos validator (0 errors, 0 warnings) and
    `radm validate` accept it; with its .radm moved away, `radm validate`
    rejects it, naming the .radm."""
    run(0, A.scenegen, "cornell", "--embed", "-o", "cb.gltf")
    bake("cb.gltf", "baked.gltf", "--patches", "300")
    run(0, A.scenegen, "cornell", "-o", "cbglb.glb")
    bake("cbglb.glb", "bakedb.glb", "--patches", "150")   # not baked.glb: it would share baked.radm
    have = require(A.node and shutil.which(A.node), A.node or "node",
                   "apt-get install nodejs npm, or run bash scripts/setup.sh")
    have = have and require(A.validator and os.path.isfile(A.validator) and
                            os.path.isdir(os.path.join(os.path.dirname(A.validator), "node_modules", "gltf-validator")),
                            "tools/node/node_modules/gltf-validator", "run bash scripts/setup.sh (npm ci in tools/node)")
    if have:
        for f in ("baked.gltf", "bakedb.glb"):
            out, _ = run(0, A.node, A.validator, f)
            check("0 errors, 0 warnings" in out, "Khronos validator on %s: %s" % (f, out))
    out, _ = run(0, A.radm, "validate", "baked.gltf", "bakedb.glb")
    vj = one_object(run(0, A.radm, "validate", "--json", "baked.gltf")[0])
    check(vj["valid"] is True and vj["problems"] == [], "validate --json: %s" % vj)
    # The baked glTF keeps the scene: same triangles, materials, lights.
    i0 = one_object(run(0, A.radm, "info", "--json", "cb.gltf")[0])
    i1 = one_object(run(0, A.radm, "info", "--json", "baked.gltf")[0])
    for k in ("triangles", "materials", "lights", "cameras", "bounds"):
        check(i0[k] == i1[k], "baked glTF changed %s: %r -> %r" % (k, i0[k], i1[k]))
    check(i1["radm"] is not None, "radm info does not see the .radm of the baked glTF")
    os.rename(w("baked.radm"), w("away.radm"))
    _, err = run(1, A.radm, "validate", "baked.gltf")
    check("baked.radm" in err, "validate without the .radm: %s" % err)
    moved = err.strip().splitlines()[0]
    vj = one_object(run(1, A.radm, "validate", "--json", "baked.gltf")[0])
    check(vj["valid"] is False and len(vj["problems"]) >= 1, "validate --json without the .radm: %s" % vj)
    # The .radm alone validates; a damaged copy does not.
    run(0, A.radm, "validate", "away.radm")
    with open(w("away.radm"), "rb") as f:
        data = bytearray(f.read())
    data[len(data) // 2] ^= 0xFF
    with open(w("damaged.radm"), "wb") as f:
        f.write(data)
    _, err = run(1, A.radm, "validate", "damaged.radm")
    check("damaged.radm" in err, "damaged .radm: %s" % err)
    print("validate: Khronos %s; radm validate ok; refused without the .radm: %s"
          % ("ran" if have else "not available", moved))


def case_meshopt():
    """The Cornell box through a pipeline before the bake: compressed with
    EXT_meshopt_compression over its float data (tools/node/meshopt-lossless.mjs)
    it bakes to the same .radm, every section but the provenance (which
    hashes the input file) byte for byte; quantized and compressed by
    `gltf-transform meshopt` it bakes (`radm validate` accepts the pair) to
    about as many patches and the same light within the bake's own error."""
    node_dir = os.path.dirname(A.validator or "")
    gt = os.path.join(node_dir, "node_modules", ".bin", "gltf-transform")
    lossless = os.path.join(node_dir, "meshopt-lossless.mjs")
    if not (require(A.node and shutil.which(A.node), A.node or "node",
                    "apt-get install nodejs npm, or run bash scripts/setup.sh") and
            require(os.path.isfile(gt), gt, "run bash scripts/setup.sh (npm ci in tools/node)")):
        return
    run(0, A.node, lossless, CORNELL, "lossless.glb")
    run(0, A.node, gt, "meshopt", CORNELL, "meshopt.glb")
    plain = bake(CORNELL, "plain.gltf", "--patches", "600")
    same = bake("lossless.glb", "lossless-baked.glb", "--patches", "600")
    quant = bake("meshopt.glb", "meshopt-baked.glb", "--patches", "600")
    run(0, A.radm, "validate", "lossless-baked.glb", "meshopt-baked.glb")
    i0, i1, i2 = info(w("plain.radm")), info(w("lossless-baked.radm")), info(w("meshopt-baked.radm"))
    check(i1["patches"] == i0["patches"] and same["patches"] == plain["patches"],
          "lossless: %d patches, plain %d" % (i1["patches"], i0["patches"]))
    for a, b in zip(i0["sections"], i1["sections"]):
        check(a["name"] == b["name"] and a["bytes"] == b["bytes"], "lossless: sections %s / %s" % (a, b))
        if a["name"] != "PROV":
            check(a["crc32"] == b["crc32"], "lossless: section %s differs from the plain bake's" % a["name"])
    for k in ("voxel_size", "grid_origin", "grid_dims", "channel_params", "stats"):
        check(i0[k] == i1[k], "lossless: %s %r, plain %r" % (k, i1[k], i0[k]))
    # 14-bit positions move the walls by under 1e-4 m of 0.56: the voxel
    # grid and the patches stay within a few percent, the light within the
    # bake's own error against the exact solution.
    check(abs(i2["patches"] - i0["patches"]) <= 0.05 * i0["patches"],
          "meshopt: %d patches, plain %d" % (i2["patches"], i0["patches"]))
    e0, e2 = i0["stats"]["radiosity_rel_rms"], i2["stats"]["radiosity_rel_rms"]
    check(e2 <= 2 * e0 + 1e-3, "meshopt: radiosity_rel_rms %g, plain %g" % (e2, e0))
    print("meshopt: lossless %d patches, sections equal; quantized %d patches (plain %d), rel rms %g (plain %g)"
          % (i1["patches"], i2["patches"], i0["patches"], e2, e0))


def case_inf():
    """--bounces inf on the Cornell box: truncation 0, no warning, the
    decoded transfer against the exact float64 solve within its error."""
    stdout, err = run(0, A.radm, "bake", CORNELL, "-o", "inf.gltf", "--patches", "300", "--bounces", "inf", "--json")
    d = one_object(stdout)
    finite_walk(d)
    check(d["bounces"] == "inf" and d["truncation"] == 0, "inf: bounces %r truncation %r" % (d["bounces"], d["truncation"]))
    check("leave out" not in err, "inf warns: %s" % err)
    e = d["error"]
    check(e["uncompressed_exact_rel_rms"] < 1e-5, "inf: uncompressed vs exact %g" % e["uncompressed_exact_rel_rms"])
    check(e["exact_rel_rms"] < 0.02, "inf: exact_rel_rms %g" % e["exact_rel_rms"])
    inf = info(w("inf.radm"))
    check(inf["bounces"] in ("inf", 0, "infinite") or inf["bounces"] != 3, "radm info bounces %r" % inf["bounces"])
    stdout, err3 = run(0, A.radm, "bake", CORNELL, "-o", "b3.gltf", "--patches", "300", "--bounces", "3", "--json")
    d3 = one_object(stdout)
    check(d3["truncation"] > 0 and "leave out" in err3, "3 bounces: truncation %g, stderr %s" % (d3["truncation"], err3))
    check(d3["error"]["exact_rel_rms"] > e["exact_rel_rms"], "3 bounces not worse than inf against exact")
    run(0, A.radm, "validate", "inf.gltf")
    print("inf: truncation 0, exact_rel_rms %g, uncompressed %g (3 bounces: truncation %g, exact_rel_rms %g); info bounces %r"
          % (e["exact_rel_rms"], e["uncompressed_exact_rel_rms"], d3["truncation"], d3["error"]["exact_rel_rms"],
             inf["bounces"]))


def case_generator():
    """NaN-free output on every scene the generator makes."""
    scenes = [("cornell", []), ("cornell", ["--light", "point"]), ("closed-box", []), ("black", []),
              ("closed-box", ["--light", "point"]), ("two-rooms", []), ("single-quad", ["--light", "emissive"]),
              ("box-n", ["--n", "4", "--light", "point"])]
    for i, (kind, opts) in enumerate(scenes):
        run(0, A.scenegen, kind, "-o", "g%d.gltf" % i, *opts)
        d = bake("g%d.gltf" % i, "bg%d.gltf" % i, "--patches", "150")
        run(0, A.radm, "validate", "bg%d.gltf" % i)
        print("generator: %s %s: %d patches, radiosity_rel_rms %g" % (kind, " ".join(opts), d["patches"],
                                                                      d["error"]["radiosity_rel_rms"]))


def case_convergence():
    """The radiosity converges as the voxels shrink: the Cornell box (the
    measured scene, a generated one) at about 4096, 8192 and 16384 patches,
    each rendered against one path-traced reference (radm compare, 128 x 128,
    256 spp, 8 x 8 blocks of 16384 samples: about 2% noise in a block's
    indirect light, under the 2.5-3% errors left): the block error of the indirect light falls at each step
    (but by as much as the mean moved away from the reference in that step)
    and from 4k to 16k, the mean indirect light stays within 5% of the path
    tracer's and moves toward it, never away by more than the 1% (1.25%
    allowed) that the voxel grid's alignment with the boxes' edges moves it
    by (docs/BENCHMARKS.md, "Real scenes")."""
    figs = []
    ref = None
    for n in (4096, 8192, 16384):
        d = bake(CORNELL, "conv%d.gltf" % n, "--patches", str(n))
        opts = ["--width", "128", "--height", "128", "--block", "8", "--json", "--quiet"]
        opts += ["--reference", ref] if ref else ["--spp", "256"]
        c = one_object(run(0, A.radm, "compare", "conv%d.gltf" % n, "-o", "cmp%d" % n, *opts)[0])
        ref = ref or w("cmp%d" % n, "reference.exr")
        figs.append((d["patches"], c["mean_indirect_ratio"], c["block_rel_rms_with"], c["indirect_block_rel_rms"]))
    for n, r, e, i in figs:
        check(0.95 <= r <= 1.05, "%d patches: mean indirect ratio %.3f outside 0.95-1.05" % (n, r))
    for (n0, r0, e0, i0), (n1, r1, e1, i1) in zip(figs, figs[1:]):
        # The block errors hold the mean's own error: where the grid's
        # alignment moves the mean away from the reference (4k -> 8k: 1.003
        # -> 1.011 since the display's far radiance, whose errors are about
        # 2.7% at every size), they may rise by as much as it moved away
        slack = max(0.0, abs(r1 - 1) - abs(r0 - 1))
        check(i1 < i0 + slack and e1 < e0 + slack,
              "%d -> %d patches: indirect block error %.4f -> %.4f, image %.4f -> %.4f (ratio %.3f -> %.3f)"
              % (n0, n1, i0, i1, e0, e1, r0, r1))
        # the grid's alignment with the boxes' edges moves the ratio by about
        # 1% from one size to the next (4k -> 8k: +0.8% with the plain-mean
        # feed, +1.0% with the exitance-weighted one, whose 4k is nearer 1)
        check(abs(r1 - 1) <= abs(r0 - 1) + 0.0125, "%d -> %d patches: mean indirect ratio %.3f -> %.3f"
              % (n0, n1, r0, r1))
    # 4k -> 16k: with the exitance-weighted feed 1.010 -> 1.012 (both nearer
    # 1 than the plain mean's 1.018 -> 1.018); the same alignment allowance
    check(abs(figs[-1][1] - 1) <= abs(figs[0][1] - 1) + 0.0125,
          "4k -> 16k patches: mean indirect ratio %.3f -> %.3f" % (figs[0][1], figs[-1][1]))
    check(figs[-1][3] < figs[0][3] and figs[-1][2] < figs[0][2],
          "4k -> 16k patches: indirect block error %.4f -> %.4f, image %.4f -> %.4f"
          % (figs[0][3], figs[-1][3], figs[0][2], figs[-1][2]))
    print("convergence: " + "; ".join("%d patches: ratio %.3f, block RMS %.2f%% (indirect %.2f%%)"
                                      % (n, r, 100 * e, 100 * i) for n, r, e, i in figs))


def write_fins(path, n=12, gap=0.08, t=0.01, depth=0.3):
    """A radiator: n fins t thick, gap apart and depth high on a base plate
    (grey 0.8), lit from the front by a point light off to one side, no floor;
    the camera looks at it from the front."""
    q = gltfmini.quad
    width = n * gap
    base = q((0, 0, 0), (width, 0, 0), (width, 1, 0), (0, 1, 0))  # faces +z
    fins = []
    for i in range(n):
        x0 = (i + 0.5) * gap - t / 2
        x1 = x0 + t
        fins += q((x0, 0, 0), (x0, 0, depth), (x0, 1, depth), (x0, 1, 0))  # faces -x
        fins += q((x1, 0, 0), (x1, 1, 0), (x1, 1, depth), (x1, 0, depth))  # faces +x
        fins += q((x0, 0, depth), (x1, 0, depth), (x1, 1, depth), (x0, 1, depth))  # the edge, +z
    gltfmini.write(path, [{"tris": base, "albedo": (0.8, 0.8, 0.8)}, {"tris": fins, "albedo": (0.8, 0.8, 0.8)}],
                   light=(0.25 * width, 0.5, 1.0, 2.0), camera=(0.5 * width, 0.5, 1.6))


def case_fins():
    """Detail finer than a voxel: a radiator whose fins are 0.08 m apart,
    baked at about 200 patches (0.16 m voxels: the fins fill their voxels, no
    patch stands for a fin's side or the plate between them). The display's
    gathers there follow the light on between the fins until it reaches a
    surface a patch stands for (or the sky), so the mean indirect light stays
    near the path tracer's: 0.98 of it (the final gather 1.06); taking the
    faces' light at the first hit (before) gave 0.31 (the final gather 0.18).
    Both displays, against one reference; and the display at the patches'
    own points against the exact patch model (--per-patch)."""
    write_fins(w("fins.gltf"))
    d = bake(w("fins.gltf"), "finsb.gltf", "--patches", "200")
    check(d["voxel_size"] > 0.1, "the voxel (%.3f m) is not coarser than the fins' 0.08 m gap" % d["voxel_size"])
    opts = ["--width", "64", "--height", "64", "--block", "8", "--json", "--quiet"]
    c = one_object(run(0, A.radm, "compare", "finsb.gltf", "-o", "fc", "--spp", "256", "--per-patch", *opts)[0])
    g = one_object(run(0, A.radm, "compare", "finsb.gltf", "-o", "fg", "--indirect", "gather",
                       "--reference", w("fc", "reference.exr"), *opts)[0])
    for name, f in (("patches", c), ("gather", g)):
        check(0.9 <= f["mean_indirect_ratio"] <= 1.15 and f["indirect_block_rel_rms"] < 0.3,
              "fins, --indirect %s: mean indirect ratio %.3f (want 0.9-1.15), indirect block error %.3f (want < 0.3)"
              % (name, f["mean_indirect_ratio"], f["indirect_block_rel_rms"]))
    # The display at the patches' own points keeps the patches' light: the
    # near field's far rays take what of each patch's irradiance its hits do
    # not bring (0.90 of the exact model here; 0.24 when they took the
    # patch's whole irradiance scaled for the sky, which under this open sky
    # left the fins' tops to the few rays that meet something far). The
    # fins' tops and the plate between them share their faces and cannot see
    # the faces' mean surface point, so most of those points gather instead
    # (0.74 of the exact model since that test): hence 0.6, not 0.9
    pp = c["per_patch"]
    check(pp["display"]["ratio"] >= 0.6 * pp["exact"]["ratio"],
          "fins: the display at the patches %.3f of the path tracer's, the exact patch model %.3f (want >= 0.6 x)"
          % (pp["display"]["ratio"], pp["exact"]["ratio"]))
    print("fins: %d patches of %.3f m; mean indirect ratio %.3f (gather %.3f), indirect block error %.1f%% (%.1f%%); "
          "at the patches: display %.3f, exact %.3f"
          % (d["patches"], d["voxel_size"], c["mean_indirect_ratio"], g["mean_indirect_ratio"],
             100 * c["indirect_block_rel_rms"], 100 * g["indirect_block_rel_rms"], pp["display"]["ratio"],
             pp["exact"]["ratio"]))


def case_perpatch():
    """radm compare --per-patch on the Cornell box at about 300 patches: the
    per-patch figures (docs/CLI.md) exist and are finite; the exact float64
    model and the decoded file agree with the path-traced patches within the
    model's error at this size, and with each other within the compression's;
    the fed direct light is near the reference's plain mean; DIR/patches.csv has a row a patch;
    the figures do not depend on the thread count; the options that need
    --per-patch refuse to go without it; a feed-emission bake is refused."""
    d = bake(CORNELL, "pp.gltf", "--patches", "300")
    opts = ["--width", "32", "--height", "32", "--spp", "16", "--per-patch", "--patch-noise", "0.03",
            "--json", "--quiet"]
    figs = []
    for threads in ("1", "2"):
        c = one_object(run(0, A.radm, "compare", "pp.gltf", "-o", "ppcmp" + threads, "--threads", threads, *opts)[0])
        pp = c.get("per_patch")
        check(isinstance(pp, dict), "no per_patch object: %r" % sorted(c))
        for k in ("exact", "file", "display", "direct", "exact_reference_feed", "exact_gather"):
            check(isinstance(pp.get(k), dict) and all(isinstance(pp[k].get(f), (int, float))
                                                      for f in ("ratio", "rel_rms", "median_ratio")),
                  "per_patch.%s: %r" % (k, pp.get(k)))
        figs.append(pp)
    pp = figs[0]
    check(pp["patches"] == d["patches"] and 0 < pp["measured"] <= pp["patches"],
          "patches %r, measured %r (bake: %d)" % (pp["patches"], pp["measured"], d["patches"]))
    check(0 < pp["noise"] <= 0.05, "reference noise %r" % pp["noise"])
    # 1.13 at this size (a 0.06 m voxel; 1.014 at 8k patches, docs/BENCHMARKS.md)
    check(0.8 < pp["exact"]["ratio"] < 1.25, "exact / reference %r" % pp["exact"]["ratio"])
    check(abs(pp["file"]["ratio"] - pp["exact"]["ratio"]) < 0.03,
          "file %r against exact %r" % (pp["file"]["ratio"], pp["exact"]["ratio"]))
    # the feed weighs where the surface is seen from, the reference's direct
    # light is its plain mean: close, not equal (0.96 here)
    check(0.85 < pp["direct"]["ratio"] < 1.15 and pp["direct"]["rel_rms"] > 0, "direct %r" % pp["direct"])
    check(0.8 < pp["exact_reference_feed"]["ratio"] < 1.25 and pp["exact_reference_feed"] != pp["exact"],
          "exact_reference_feed %r against exact %r" % (pp["exact_reference_feed"], pp["exact"]))
    # one gather of the reference's own radiosity through F: in a closed box
    # F's rows see what the path tracer's gathers see, so near the reference
    # (1.054 here, at a 0.06 m voxel), and not the multi-bounce model's number
    check(0.85 < pp["exact_gather"]["ratio"] < 1.15 and pp["exact_gather"] != pp["exact"],
          "exact_gather %r against exact %r" % (pp["exact_gather"], pp["exact"]))
    # the form factors' first hits by landing rule, weighed against the
    # light they find (docs/CLI.md): every ray that meets the box lands by a
    # rule, the shares make the whole, and the patches' own light is near
    # what their hits find (the fed direct light weighs where rays land)
    lg = pp.get("landing")
    check(isinstance(lg, dict) and sorted(lg) == ["carried", "entry", "member"] and
          all(isinstance(lg[q].get("rays"), int) and all(isinstance(lg[q].get(f), (int, float))
                                                           for f in ("share", "plain", "fed")) for q in lg),
          "per_patch.landing: %r" % lg)
    check(lg["member"]["rays"] > 0 and abs(sum(lg[q]["share"] for q in lg) - 1.0) < 1e-6 and
          lg["member"]["share"] > 0.5 and 0.8 < lg["member"]["plain"] < 1.25 and 0.8 < lg["member"]["fed"] < 1.25 and
          lg["carried"]["plain"] == 0 and lg["carried"]["fed"] == 0, "per_patch.landing: %r" % lg)
    for k in ("exact", "file", "display", "direct", "exact_reference_feed", "exact_gather", "landing"):
        check(figs[0][k] == figs[1][k], "per_patch.%s with 1 and 2 threads: %r, %r" % (k, figs[0][k], figs[1][k]))
    with open(w("ppcmp1", "patches.csv")) as f:
        rows = f.read().splitlines()
    check(len(rows) == 1 + d["patches"] and rows[0].startswith("patch,"), "patches.csv: %d lines" % len(rows))
    for bad in (["--patch-noise", "0.05"], ["--no-exact"], ["--patch-bounces", "1"]):
        _, err = run(2, A.radm, "compare", "pp.gltf", "-o", "ppbad", *bad)
        check("--per-patch" in err, "%s without --per-patch: %s" % (bad, err))
    _, err = run(2, A.radm, "compare", "pp.gltf", "-o", "ppbad", "--per-patch", "--patch-noise", "nan")
    bake(CORNELL, "ppe.gltf", "--patches", "300", "--feed", "emission")
    _, err = run(1, A.radm, "compare", "ppe.gltf", "-o", "ppe", "--width", "16", "--height", "16", "--spp", "4",
                 "--per-patch")
    check("ppe.gltf" in err and "--feed direct" in err, "feed emission: %s" % err)
    print("perpatch: %d patches, %d measured, noise %.4f, exact %.3f, file %.3f, display %.3f, one gather %.3f; "
          "landing member %.3f of its light (fed %.3f), entry %.3f (share %.3f), carried share %.3f"
          % (pp["patches"], pp["measured"], pp["noise"], pp["exact"]["ratio"], pp["file"]["ratio"],
             pp["display"]["ratio"], pp["exact_gather"]["ratio"], lg["member"]["plain"], lg["member"]["fed"],
             lg["entry"]["plain"], lg["entry"]["share"], lg["carried"]["share"]))


def case_files():
    """Issue 27's file rules as a user meets them: a bake into another
    folder copies the files the scene reads beside its output (same URIs);
    a copy's place taken by another file is refused before the work; URIs
    that leave the asset's folder (../, absolute, a scheme, %2E%2E, a
    symbolic link; buffers, images and the .radm) are refused by every
    reader, and --asset-root allows a stated folder; a re-bake killed at
    each of its renames (strace's fault injection) leaves a pair that
    validates, old or new. The limits' options refuse with exit 3."""
    src_dir = os.path.dirname(CORNELL)
    os.makedirs(w("in"))
    for f in ("cornell.gltf", "cornell.bin"):
        shutil.copy(os.path.join(src_dir, f), w("in", f))
    d = bake(w("in", "cornell.gltf"), w("out", "b.gltf"), "--patches", "150")
    check(d["radm"] == w("out", "b.radm"), "the .radm is not OUT-stem.radm: %s" % d["radm"])
    check(open(w("out", "cornell.bin"), "rb").read() == open(w("in", "cornell.bin"), "rb").read(),
          "the buffer was not copied beside the output")
    with open(w("out", "b.gltf")) as f:
        check(json.load(f)["buffers"][0]["uri"] == "cornell.bin", "the copied buffer's URI changed")
    run(0, A.radm, "validate", w("out", "b.gltf"))
    run(0, A.radm, "render", w("out", "b.gltf"), "-o", w("out", "r.png"), "--width", "16", "--height", "16",
        "--quiet")
    # a re-bake with the same bytes keeps the copy; another scene's buffer
    # of the same name is refused before any work, nothing written
    bake(w("in", "cornell.gltf"), w("out", "b.gltf"), "--patches", "150")
    os.makedirs(w("in2"))
    shutil.copy(w("in", "cornell.gltf"), w("in2", "cornell.gltf"))
    # the same buffer but for the lowest mantissa byte of its first float
    data = bytearray(open(w("in", "cornell.bin"), "rb").read())
    data[0] ^= 1
    open(w("in2", "cornell.bin"), "wb").write(bytes(data))
    t0 = time.time()
    _, err = run(1, A.radm, "bake", w("in2", "cornell.gltf"), "-o", w("out", "c.gltf"), "--patches", "150")
    check("cornell.bin" in err and "exists" in err and time.time() - t0 < 5, "a copy's place taken: %s" % err)
    check(not [f for f in os.listdir(w("out")) if f.startswith("c.")], "a refused bake left files")

    # a texture missing beside the input (a warning at load) is no reason to
    # refuse the bake into another folder: it stays missing beside the output
    if A.assimp_models:
        box = os.path.join(A.assimp_models, "BoxTextured-glTF")
        os.makedirs(w("notex"))
        for f in ("BoxTextured.gltf", "BoxTextured0.bin"):
            shutil.copy(os.path.join(box, f), w("notex", f))
        bake(w("notex", "BoxTextured.gltf"), w("notex-out", "b.gltf"), "--patches", "150")
        check(os.path.isfile(w("notex-out", "BoxTextured0.bin")), "the buffer was not copied")

    # URIs out of the folder, each refused with its JSON pointer
    with open(w("in", "cornell.gltf")) as f:
        base = json.load(f)
    os.makedirs(w("sub", "deeper"))
    os.symlink(w("in"), w("sub", "link"))
    cases = {"../in/cornell.bin": "leads out of", "%2E%2E/in/cornell.bin": "leads out of",
             w("in", "cornell.bin"): "absolute", "file://" + w("in", "cornell.bin"): "scheme",
             "link/cornell.bin": "symbolic link", "deeper/../../in/cornell.bin": "leads out of"}
    for uri, why in cases.items():
        doc = json.loads(json.dumps(base))
        doc["buffers"][0]["uri"] = uri
        with open(w("sub", "x.gltf"), "w") as f:
            json.dump(doc, f)
        for cmd in (["info"], ["validate"], ["bake", "--plan"]):
            _, err = run(1, A.radm, *cmd, w("sub", "x.gltf"))
            check("/buffers/0/uri" in err and why in err and "x.gltf" in err,
                  "%s %s: %s" % (" ".join(cmd), uri, err))
    doc = json.loads(json.dumps(base))
    doc["buffers"][0]["uri"] = "../in/cornell.bin"
    with open(w("sub", "x.gltf"), "w") as f:
        json.dump(doc, f)
    run(0, A.radm, "info", "--asset-root", A.work, w("sub", "x.gltf"))
    _, err = run(1, A.radm, "info", "--asset-root", w("sub", "deeper"), w("sub", "x.gltf"))
    check("leads out of" in err, "--asset-root below the glTF's folder: %s" % err)
    _, err = run(1, A.radm, "info", "--asset-root", w("no-such"), w("sub", "x.gltf"))
    check("not a folder" in err, "--asset-root of no folder: %s" % err)
    # the .radm's URI: validate and render refuse it
    with open(w("out", "b.gltf")) as f:
        doc = json.load(f)
    shutil.copy(w("out", "b.radm"), w("b.radm"))
    doc["extensions"]["RADM_radiosity_transfer"]["uri"] = "../b.radm"
    with open(w("out", "esc.gltf"), "w") as f:
        json.dump(doc, f)
    for cmd in (["validate"], ["render", "-o", w("esc.png")]):
        _, err = run(1, A.radm, cmd[0], w("out", "esc.gltf"), *cmd[1:])
        check("/extensions/RADM_radiosity_transfer/uri" in err and "leads out of" in err,
              "%s of a .radm out of the folder: %s" % (cmd[0], err))
    check(not os.path.exists(w("esc.png")), "render wrote an image of a refused pair")

    # the limits' options: each refuses with exit 3 naming its option
    for opt, val, cmd in (("--max-nodes", "1", "info"), ("--max-json-depth", "3", "info"),
                          ("--max-primitives", "1", "render"), ("--max-texels", "1000", "bake"),
                          ("--max-image-texels", "1000", "bake")):
        scene = CORNELL
        if opt.endswith("texels"):
            if not A.assimp_models:
                continue
            scene = os.path.join(A.assimp_models, "BoxTextured-glTF", "BoxTextured.gltf")
        extra = {"info": [], "render": ["-o", w("lim.png")], "bake": ["--plan"]}[cmd]
        _, err = run(3, A.radm, cmd, opt, val, scene, *extra)
        check(opt in err and os.path.basename(scene) in err, "%s %s: %s" % (cmd, opt, err))
    run(2, A.radm, "info", "--max-nodes", "0", CORNELL)
    run(0, A.radm, "info", "--max-nodes", "5", CORNELL)

    # a re-bake over the pair, killed at each rename: the pair validates
    if not require(shutil.which("strace"), "strace", "apt-get install strace, or run bash scripts/setup.sh"):
        return
    old = open(w("out", "b.radm"), "rb").read()
    # LeakSanitizer cannot run under ptrace (the sanitizer build's runs)
    traced = dict(os.environ)
    traced["ASAN_OPTIONS"] = (traced.get("ASAN_OPTIONS", "") + ":detect_leaks=0").lstrip(":")
    for n in range(1, 6):
        k = w("kill%d" % n)
        shutil.copytree(w("out"), k)
        p = subprocess.run(["strace", "-f", "-qq", "-o", os.devnull, "-e", "trace=rename",
                            "-e", "inject=rename:error=EIO:signal=KILL:when=%d" % n, A.radm, "bake",
                            w("in", "cornell.gltf"), "-o", os.path.join(k, "b.gltf"), "--patches", "200",
                            "--quiet"], capture_output=True, text=True, env=traced)
        check(p.returncode in (0, -9, 137), "killed re-bake %d: exit %d %s" % (n, p.returncode, p.stderr[-500:]))
        run(0, A.radm, "validate", os.path.join(k, "b.gltf"))
        # the next bake finishes the job and leaves no side copy
        bake(w("in", "cornell.gltf"), os.path.join(k, "b.gltf"), "--patches", "200")
        left = [f for f in os.listdir(k) if f.startswith("b.") and f.endswith(".radm") and f != "b.radm"]
        check(not left, "after killed re-bake %d and a good one: %s left" % (n, left))
    # a glTF write that fails (its rename, no kill): the old pair stays
    k = w("fail")
    shutil.copytree(w("out"), k)
    p = subprocess.run(["strace", "-f", "-qq", "-o", os.devnull, "-e", "trace=rename",
                        "-e", "inject=rename:error=EIO:when=2", A.radm, "bake", w("in", "cornell.gltf"), "-o",
                        os.path.join(k, "b.gltf"), "--patches", "200", "--quiet"], capture_output=True, text=True,
                       env=traced)
    check(p.returncode == 1 and "b.gltf" in p.stderr, "a failed glTF write: exit %d %s" % (p.returncode, p.stderr))
    run(0, A.radm, "validate", os.path.join(k, "b.gltf"))
    check(open(os.path.join(k, "b.radm"), "rb").read() == old, "a failed re-bake changed the old .radm")
    check(sorted(os.listdir(k)) == sorted(os.listdir(w("out"))), "a failed re-bake left files: %s" % os.listdir(k))
    print("files: copies beside the output, 6 escaping URIs x 3 commands refused, --asset-root, "
          "a re-bake killed at each of 5 renames leaves a valid pair")


def glb_chunks(path):
    """The JSON and the BIN chunk of a .glb (checking its framing)."""
    data = open(path, "rb").read()
    check(data[:4] == b"glTF" and struct.unpack_from("<I", data, 8)[0] == len(data), "%s: not a GLB" % path)
    jlen, jtype = struct.unpack_from("<II", data, 12)
    check(jtype == 0x4E4F534A, "%s: the first chunk is not JSON" % path)
    doc = json.loads(data[20:20 + jlen])
    at, binary = 20 + jlen, None
    if at + 8 <= len(data):
        blen, btype = struct.unpack_from("<II", data, at)
        check(btype == 0x004E4942, "%s: the second chunk is not BIN" % path)
        binary = data[at + 8:at + 8 + blen]
    return doc, binary


def case_convert():
    """The output's form is its name's (as glTF-Transform's copy): .gltf in,
    .glb out packs every buffer and image (files and data: URIs) into the
    BIN chunk; .glb in, .gltf out writes the BIN chunk as OUT-stem.bin. Each
    validates, the baked light is the same (the same patches, the same
    render), and a .bin place taken by another file is refused."""
    scenes = [CORNELL]
    if require(A.assimp_models and os.path.isdir(A.assimp_models), A.assimp_models or "assimp-testmodels",
               "apt-get install assimp-testmodels, or run bash scripts/setup.sh"):
        # an external PNG, and the same box with data: URIs
        scenes += [os.path.join(A.assimp_models, "BoxTextured-glTF", "BoxTextured.gltf"),
                   os.path.join(A.assimp_models, "BoxTextured-glTF-Embedded", "BoxTextured.gltf")]
    for k, scene in enumerate(scenes):
        d0 = bake(scene, w("c%d" % k, "same.gltf"), "--patches", "150")
        d1 = bake(scene, w("c%d" % k, "packed.glb"), "--patches", "150")
        run(0, A.radm, "validate", w("c%d" % k, "packed.glb"))
        doc, binary = glb_chunks(w("c%d" % k, "packed.glb"))
        check(binary is not None and len(doc["buffers"]) == 1 and "uri" not in doc["buffers"][0],
              "%s: the .glb has other buffers than its BIN chunk: %s" % (scene, doc["buffers"]))
        check(doc["buffers"][0]["byteLength"] <= len(binary), "%s: buffer 0 is longer than the BIN chunk" % scene)
        check(all("uri" not in im and "mimeType" in im for im in doc.get("images", [])),
              "%s: an image was not packed: %s" % (scene, doc.get("images")))
        d2 = bake(w("c%d" % k, "packed.glb"), w("c%d" % k, "back", "unpacked.gltf"), "--patches", "150")
        run(0, A.radm, "validate", w("c%d" % k, "back", "unpacked.gltf"))
        back = json.load(open(w("c%d" % k, "back", "unpacked.gltf")))
        check(back["buffers"][0].get("uri") == "unpacked.bin", "the BIN chunk is not OUT-stem.bin: %s" % back["buffers"])
        check(open(w("c%d" % k, "back", "unpacked.bin"), "rb").read() == binary[:back["buffers"][0]["byteLength"]],
              "unpacked.bin is not the BIN chunk's bytes")
        for d in (d1, d2):
            check(d["patches"] == d0["patches"] and d["voxel_size"] == d0["voxel_size"],
                  "%s: another voxelisation after converting: %s %s" % (scene, d["patches"], d0["patches"]))
        imgs = []
        for f in (w("c%d" % k, "same.gltf"), w("c%d" % k, "packed.glb"), w("c%d" % k, "back", "unpacked.gltf")):
            run(0, A.radm, "render", f, "-o", f + ".png", "--width", "32", "--height", "32", "--quiet")
            imgs.append(open(f + ".png", "rb").read())
        check(imgs[0] == imgs[1] == imgs[2], "%s: the converted bakes render otherwise" % scene)
    # a .bin place taken by a file that is not the output's: refused before the work, nothing written
    os.makedirs(w("taken"))
    with open(w("taken", "u.bin"), "w") as f:
        f.write("someone else's")
    _, err = run(1, A.radm, "bake", w("c0", "packed.glb"), "-o", w("taken", "u.gltf"), "--patches", "150")
    check("u.bin" in err and "exists" in err, "a taken .bin: %s" % err)
    check(sorted(os.listdir(w("taken"))) == ["u.bin"], "a refused conversion wrote %s" % os.listdir(w("taken")))
    print("convert: %d scenes .gltf -> .glb -> .gltf, validated, the same patches and renders; a taken .bin refused"
          % len(scenes))


CASES = {"usage": case_usage, "input": case_input, "memory": case_memory, "json": case_json,
         "threads": case_threads, "leaveout": case_leaveout, "tiles": case_tiles,
         "validate": case_validate, "meshopt": case_meshopt, "inf": case_inf, "generator": case_generator,
         "convergence": case_convergence, "fins": case_fins, "perpatch": case_perpatch, "files": case_files,
         "convert": case_convert}


def main():
    global A
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--radm", required=True)
    ap.add_argument("--scenegen", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--node")
    ap.add_argument("--validator")
    ap.add_argument("--assimp-models")
    ap.add_argument("case", choices=sorted(CASES))
    A = ap.parse_args()
    A.work = os.path.abspath(A.work)
    A.radm, A.scenegen = os.path.abspath(A.radm), os.path.abspath(A.scenegen)
    if A.validator:
        A.validator = os.path.abspath(A.validator)
    shutil.rmtree(A.work, ignore_errors=True)
    os.makedirs(A.work)
    try:
        CASES[A.case]()
    except Failure as e:
        print("FAIL %s: %s" % (A.case, e), file=sys.stderr)
        return 1
    if SKIPPED:
        print("SKIP %s: passed without %s" % (A.case, ", ".join(SKIPPED)))
        return 77
    print("PASS %s" % A.case)
    return 0


if __name__ == "__main__":
    sys.exit(main())
