#!/usr/bin/env python3
"""bench-table.py: the two tables of docs/BENCHMARKS.md "Real scenes" from a
scripts/bench-scenes.sh --convergence output folder (Python 3 standard library).

    python3 scripts/bench-table.py bench-scenes-out NAME[=LABEL] ...

Prints the main table (the defaults: about 8192 patches) and the convergence
table (4096, 8192, 16384 patches against the same reference), one row a
scene in the order given."""
import json
import os
import re
import sys


def load(path):
    with open(path) as f:
        return json.load(f)


def peak_mib(path):
    try:
        m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", open(path).read())
    except OSError:
        return "-"
    return "%.0f" % (int(m.group(1)) / 1024.0) if m else "-"


def pct(v):
    return "-" if v is None else "%.2f%%" % (100 * v)


def artefacts(c):
    if c.get("artefact_share") is None:
        return "- (0 eligible)"
    return "%.2f%% (%d of %d)" % (100 * c["artefact_share"], c["artefact_blocks"], c["artefact_eligible"])


def main(argv):
    if len(argv) < 3:
        sys.stderr.write(__doc__)
        return 2
    out = argv[1]
    scenes = [a.split("=", 1) if "=" in a else (a, a) for a in argv[2:]]
    print("| scene | patches | voxel | bake s | peak MiB | ratio | with | without | indirect | artefacts "
          "| per patch exact / file / display | worst / lit |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name, label in scenes:
        d = os.path.join(out, name)
        b, c = load(os.path.join(d, "bake.json")), load(os.path.join(d, "compare.json"))
        pp = c.get("per_patch") or {}
        ppr = " / ".join("%.3f" % pp[k]["ratio"] if pp.get(k) and pp[k]["ratio"] is not None else "-"
                         for k in ("exact", "file", "display"))
        e = b["error"]
        print("| %s | %d | %.4g | %.1f | %s | %.3f | %s | %s | %.1f%% | %s | %s | %.3f / %.3f |" % (
            label, b["patches"], b["voxel_size"], b["seconds"]["total"], peak_mib(os.path.join(d, "bake.time")),
            c["mean_indirect_ratio"], pct(c["block_rel_rms_with"]), pct(c["block_rel_rms_without"]),
            100 * c["indirect_block_rel_rms"], artefacts(c), ppr, e["radiosity_max_rel"],
            e["radiosity_max_rel_lit"]))
    print()
    print("| scene | 4k: patches, ratio, indirect, artefacts | 8k | 16k | bake s 4k / 8k / 16k |")
    print("| --- | --- | --- | --- | ---: |")
    for name, label in scenes:
        d = os.path.join(out, name)
        cells, secs = [], []
        for bake, cmp in (("bake4096.json", "compare4096.json"), ("bake.json", "compare.json"),
                          ("bake16384.json", "compare16384.json")):
            b, c = load(os.path.join(d, bake)), load(os.path.join(d, cmp))
            art = "-" if c.get("artefact_share") is None else "%.1f%%" % (100 * c["artefact_share"])
            cells.append("%d: %.3f, %.1f%%, %s" % (b["patches"], c["mean_indirect_ratio"],
                                                   100 * c["indirect_block_rel_rms"], art))
            secs.append("%.0f" % b["seconds"]["total"])
        print("| %s | %s | %s |" % (label, " | ".join(cells), " / ".join(secs)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
