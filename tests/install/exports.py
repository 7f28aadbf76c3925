"""exports.py: a shared library exports exactly what its installed headers
declare with RADM_API (radm/export.h), nothing more (internals such as the
runtime's allocator helpers were exported before) and nothing less.

  python3 exports.py LIBRARY.so HEADER...

Exit 0 when the two sets agree; 1 with the differences otherwise."""
import re
import subprocess
import sys

# what the toolchain adds to every shared object
TOOLCHAIN = {"_init", "_fini", "_edata", "_end", "__bss_start"}


def main():
    lib, headers = sys.argv[1], sys.argv[2:]
    out = subprocess.run(["nm", "-D", "--defined-only", lib], capture_output=True, text=True, check=True).stdout
    exported = set()
    for line in out.splitlines():
        parts = line.split()
        name = parts[-1].split("@")[0] if len(parts) >= 3 else ""
        # the toolchain's own, and what sanitizers add (__odr_asan.radm_magic)
        if name and name not in TOOLCHAIN and not name.startswith(("__odr_asan", "__asan", "__ubsan", "__sancov")):
            exported.add(name)
    declared = set()
    decl = re.compile(r"RADM_API\b[^;{]*?\b(radm_[a-z0-9_]+)\s*[(\[]", re.S)
    for h in headers:
        text = open(h).read()
        text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
        declared |= set(decl.findall(text))
    extra, missing = sorted(exported - declared), sorted(declared - exported)
    if extra:
        print("%s exports what no installed header declares with RADM_API: %s" % (lib, ", ".join(extra)))
    if missing:
        print("%s lacks what its headers declare: %s" % (lib, ", ".join(missing)))
    if extra or missing:
        return 1
    print("%s: exactly the %d RADM_API functions of %s" % (lib, len(declared), ", ".join(h.split("/")[-1] for h in headers)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
