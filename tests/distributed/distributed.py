"""distributed.py: `mpirun -n P radm bake --distributed` on one machine
(oversubscribed), against the single-process bake of the same scene.

  python3 distributed.py --radm RADM --mpirun MPIRUN --diff TRANSFER_DIFF
                         --scene SCENE.gltf --work DIR CASE

Cases:
  agree     P = 1, 2, 4 (and P = 2 with --bounces 3): each output validates,
            its decoded transfer is within 1% relative Frobenius of the
            single-process bake's (radm_transfer_diff), the emitter columns
            match, --json names the ranks, the grid and every rank's peak
            memory, and --plan states the per-rank estimate, falling with P.
  bytes     the same P and options twice, and with another --threads: the
            same .radm bytes.
  failures  a rank over --max-memory fails every rank (exit 3, the rank
            named); a rank killed mid-bake fails the run; neither leaves a
            file; the plain radm links no MPI, and one without radm-mpi
            beside it says how to get it.
Exit 0 when every assertion holds; 1 with the failed one on stderr."""
import argparse
import json
import os
import shutil
import subprocess
import sys

A = None
TOLERANCE = 0.01  # relative Frobenius, decoded transfer vs the single-process bake
PATCHES = "1500"


class Failure(Exception):
    pass


def check(cond, what):
    if not cond:
        raise Failure(what)


def env():
    e = dict(os.environ)
    # root in CI containers; shared memory between the ranks on one machine
    # without the CMA single-copy path (needs ptrace rights containers lack)
    e.update({"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
              "OMPI_MCA_btl_vader_single_copy_mechanism": "none", "OMPI_MCA_btl": "self,vader",
              "OMPI_MCA_rmaps_base_oversubscribe": "1"})
    # Under AddressSanitizer, Open MPI's own allocations (its MCA components
    # are dlclosed before LeakSanitizer runs, so they cannot be suppressed by
    # name) would fail every rank at exit: leaks are not checked here, the
    # rest of ASan and UBSan is.
    if "detect_leaks=1" in e.get("ASAN_OPTIONS", ""):
        e["ASAN_OPTIONS"] = e["ASAN_OPTIONS"].replace("detect_leaks=1", "detect_leaks=0")
    return e


def run(cmd, want=0, timeout=400):
    p = subprocess.run([str(c) for c in cmd], cwd=A.work, capture_output=True, text=True, env=env(),
                       timeout=timeout)
    if want is not None:
        check(p.returncode == want, "%s: exit %d, expected %d\nstdout: %s\nstderr: %s"
              % (" ".join(map(str, cmd)), p.returncode, want, p.stdout[-2000:], p.stderr[-3000:]))
    return p


def w(*names):
    return os.path.join(A.work, *names)


def mpirun(ranks):
    return [A.mpirun, "--oversubscribe", "-n", str(ranks)]


def bake_single(out, *opts):
    p = run([A.radm, "bake", A.scene, "-o", w(out, "s.gltf"), "--patches", PATCHES, "--json", "--quiet"] + list(opts))
    return json.loads(p.stdout)


def bake_dist(ranks, out, *opts, want=0):
    p = run(mpirun(ranks) + [A.radm, "bake", "--distributed", A.scene, "-o", w(out, "s.gltf"), "--patches", PATCHES,
                             "--json", "--quiet"] + list(opts), want=want)
    return json.loads(p.stdout) if want == 0 else p


def diff(a, b):
    p = run([A.diff, w(a, "s.radm"), w(b, "s.radm")])
    return json.loads(p.stdout)


def case_agree():
    for bounces, ranks in (("inf", (1, 2, 4)), ("3", (2,))):
        ref = "single-" + bounces
        js = bake_single(ref, "--bounces", bounces)
        for p in ranks:
            out = "p%d-%s" % (p, bounces)
            j = bake_dist(p, out, "--bounces", bounces)
            run([A.radm, "validate", w(out, "s.radm")])
            run([A.radm, "validate", w(out, "s.gltf")])
            d = j.get("distributed")
            check(d and d["ranks"] == p and d["grid"][0] * d["grid"][1] == p,
                  "P=%d: --json distributed: %s" % (p, d))
            check(len(d["peak_rss"]) == p and all(x > 0 for x in d["peak_rss"]),
                  "P=%d: peak_rss per rank: %s" % (p, d["peak_rss"]))
            check(j["patches"] == js["patches"] and j["matrix_size"] == js["matrix_size"],
                  "P=%d: %d patches (%d in the matrix), single %d (%d)"
                  % (p, j["patches"], j["matrix_size"], js["patches"], js["matrix_size"]))
            r = diff(ref, out)
            print("bounces %s, P=%d: decoded transfer rel. Frobenius %.3g vs single process, emitters %.3g; "
                  "radiosity RMS %.4g%% (single %.4g%%); peak RSS per rank %s MiB"
                  % (bounces, p, r["rel_fro"], r["emitters_rel_fro"], 100 * j["error"]["radiosity_rel_rms"],
                     100 * js["error"]["radiosity_rel_rms"], [x >> 20 for x in d["peak_rss"]]))
            check(r["rel_fro"] < TOLERANCE, "P=%d: decoded transfer %.4g from the single-process one" % (p, r["rel_fro"]))
            # the error figures, measured where the rows live, against the one process's
            for key in ("transfer_rel_fro", "radiosity_rel_rms"):
                a, b = j["error"][key], js["error"][key]
                check(abs(a - b) <= 0.02 * b + 1e-7, "P=%d: %s %.6g, single process %.6g" % (p, key, a, b))
            check(r["emitters_match"] == 1 and r["emitters_rel_fro"] < 1e-6,
                  "P=%d: emitter columns differ: %s" % (p, r))
            check(abs(j["spectral_radius"] - js["spectral_radius"]) < 1e-4,
                  "P=%d: spectral radius %.6f, single %.6f" % (p, j["spectral_radius"], js["spectral_radius"]))
            check(j["form_factors"]["rowsum_max"] <= 1.01, "P=%d: rows up to %.5f" % (p, j["form_factors"]["rowsum_max"]))
    # the plan states the per-rank memory, and it falls with P
    per = []
    for p in (1, 2, 4):
        pl = json.loads(run(mpirun(p) + [A.radm, "bake", "--distributed", A.scene, "--patches", "8000", "--plan",
                                         "--json", "--quiet"]).stdout)
        d = pl["distributed"]
        check(d["ranks"] == p and d["bytes_per_rank"] > 0 and d["bytes_rank0"] >= d["bytes_per_rank"],
              "--plan P=%d: %s" % (p, d))
        per.append(d["bytes_per_rank"])
    print("plan at 8000 patches: bytes per rank P=1,2,4: %s MiB" % [x >> 20 for x in per])
    check(per[0] > per[1] > per[2], "the per-rank estimate does not fall with P: %s" % per)


def case_bytes():
    bake_dist(2, "a")
    bake_dist(2, "b")
    bake_dist(2, "c", "--threads", "1")
    with open(w("a", "s.radm"), "rb") as f:
        a = f.read()
    for other in ("b", "c"):
        with open(w(other, "s.radm"), "rb") as f:
            check(f.read() == a, "P=2 twice (%s): different bytes" % other)


def nothing_in(folder):
    left = os.listdir(w(folder)) if os.path.isdir(w(folder)) else []
    check(not left, "a failed distributed bake left files in %s: %s" % (folder, left))


def case_failures():
    # the guard: every rank refuses, exit 3, the rank named
    p = bake_dist(2, "mem", "--max-memory", "1M", want=3)
    check("rank 0" in p.stderr and "--max-memory" in p.stderr, "guard message: %s" % p.stderr[-600:])
    check(p.stderr.count("radm bake:") == 1, "the error printed once, by rank 0: %s" % p.stderr[-600:])
    nothing_in("mem")
    # a rank killed mid-bake (8 s into a 15 s bake: well past MPI_Init, which
    # mpirun cannot always tell a death during from a slow start): the job
    # fails, nothing is written
    opts = ["bake", "--distributed", A.scene, "-o", w("kill", "s.gltf"), "--patches", "6000", "--quiet"]
    cmd = [A.mpirun, "-n", "1", A.radm] + opts + \
          [":", "-n", "1", "sh", "-c", '(sleep 8; kill -9 $$) & exec "$0" "$@"', A.radm] + opts
    p = run(cmd, want=None)
    print("killed rank: exit %d; mpirun said: %s" % (p.returncode, " ".join(p.stderr.split())[:300]))
    check(p.returncode != 0, "a killed rank gave exit 0")
    nothing_in("kill")
    # the plain radm, and the radm-full it runs, load no MPI (radm-mpi does)
    for exe in (A.radm, os.path.join(os.path.dirname(A.radm), "radm-full")):
        p = subprocess.run(["ldd", exe], capture_output=True, text=True)
        check(p.returncode == 0 and "libmpi" not in p.stdout and "scalapack" not in p.stdout,
              "%s links MPI or ScaLAPACK:\n%s" % (exe, p.stdout))
    # a radm (and the radm-full it runs) with no radm-mpi beside them
    os.makedirs(w("alone"))
    shutil.copy(A.radm, w("alone", "radm"))
    shutil.copy(os.path.join(os.path.dirname(A.radm), "radm-full"), w("alone", "radm-full"))
    p = run([w("alone", "radm"), "bake", "--distributed", A.scene, "-o", w("alone-out", "s.gltf")], want=1)
    check("radm-mpi" in p.stderr and "RADM_MPI" in p.stderr, "no radm-mpi: %s" % p.stderr)
    nothing_in("alone-out")


CASES = {"agree": case_agree, "bytes": case_bytes, "failures": case_failures}


def main():
    global A
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--radm", required=True)
    ap.add_argument("--mpirun", required=True)
    ap.add_argument("--diff", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("case", choices=sorted(CASES))
    A = ap.parse_args()
    A.work = os.path.abspath(A.work)
    A.radm, A.diff, A.scene = os.path.abspath(A.radm), os.path.abspath(A.diff), os.path.abspath(A.scene)
    shutil.rmtree(A.work, ignore_errors=True)
    os.makedirs(A.work)
    try:
        CASES[A.case]()
    except (Failure, subprocess.TimeoutExpired, ValueError) as e:
        print("FAIL %s: %s" % (A.case, e), file=sys.stderr)
        return 1
    print("PASS %s" % A.case)
    return 0


if __name__ == "__main__":
    sys.exit(main())
