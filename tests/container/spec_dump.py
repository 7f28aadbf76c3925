"""spec_dump.py: the hex dump in formats/radm/SPEC.md section 16 is the worked
example file byte for byte (so the document a reader is written from cannot
drift from the file it is checked against). Usage: spec_dump.py SPEC.md FILE."""
import re
import sys

spec, path = sys.argv[1], sys.argv[2]
text = open(spec, encoding="utf-8").read()
at = text.find("## 16. Appendix: the worked example's bytes")
if at < 0:
    sys.exit(f"{spec}: no section 16 (the worked example's bytes)")
rows = re.findall(r"^    ([0-9a-f]{4})  ((?:[0-9a-f]{2} ?)+)$", text[at:], re.M)
dump = bytearray()
for off, hexs in rows:
    if int(off, 16) != len(dump):
        sys.exit(f"{spec}: section 16 row at {off} follows {len(dump)} bytes")
    dump += bytes(int(h, 16) for h in hexs.split())
data = open(path, "rb").read()
if bytes(dump) != data:
    first = next((i for i in range(min(len(dump), len(data))) if dump[i] != data[i]), min(len(dump), len(data)))
    sys.exit(f"{spec}: section 16 ({len(dump)} bytes) differs from {path} ({len(data)} bytes) from byte {first}")
print(f"section 16 is {path}: {len(data)} bytes")
