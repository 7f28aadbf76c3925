"""radmtest.py: what the Python test drivers share (standard library only).

    sys.path.insert(0, HARNESS_DIR); import radmtest
    radmtest.finite_walk(obj, check)

check is the driver's own assertion (it counts and prints failures)."""
import math


def finite_walk(obj, check, path=""):
    """Every number in a --json object finite, no null except where a null
    means 'none' by the interface (compression.threshold with no sparse part)."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            finite_walk(v, check, path + "." + k)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            finite_walk(v, check, "%s[%d]" % (path, i))
    elif obj is None:
        check(path == ".compression.threshold", "null (NaN or Inf) at %s" % path)
    elif isinstance(obj, float):
        check(math.isfinite(obj), "non-finite number at %s" % path)
