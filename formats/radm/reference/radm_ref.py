#!/usr/bin/env python3
"""radm_ref.py: a reference reader for .radm version 1, written from
formats/radm/SPEC.md alone (Python 3 standard library only; it shares no
code with the C library). It is the test oracle that proves the spec is
complete: tests/container compares its decode with radm_decode_entry entry
by entry.

    radm_ref.py check FILE   exit 0 if FILE follows the spec, else print the
                             first broken rule (spec section, byte) and exit 1
    radm_ref.py dump FILE    print every entry of the stored matrix in storage
                             order: "row col channel patch_row patch_col value"
                             (T when META transfer is 0; G, the irradiance
                             form with T = diag(albedo) G, when it is 1)
    radm_ref.py receivers FILE
                             print the fine receivers (SPEC 11a): a line
                             "subdiv S rays R", then one line per entry:
                             "receiver slot cell_i cell_j cell_k direction
                             patch weight" (nothing after the first line
                             when the file has no RCVR section)
"""
import math
import struct
import sys
import zlib

MAGIC = b"\x89RADM\r\n\x1a"


class Reject(Exception):
    def __init__(self, spec, offset, message):
        super().__init__("spec %s, byte %s: %s" % (spec, offset, message))


def f32(x):
    """Round a Python float (double) to the nearest float32."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def need(cond, spec, offset, message):
    if not cond:
        raise Reject(spec, offset, message)


def finite(x):
    return not (math.isnan(x) or math.isinf(x))


# ---- BC1 (SPEC 9.1, 9.2) -------------------------------------------------

def expand5(v):
    return (v << 3) | (v >> 2)


def expand6(v):
    return (v << 2) | (v >> 4)


def trunc_div(a, b):
    """C integer division (toward zero)."""
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b > 0) else -q


def palette(c0, c1, rule):
    raw0 = ((c0 >> 11) & 31, (c0 >> 5) & 63, c0 & 31)
    raw1 = ((c1 >> 11) & 31, (c1 >> 5) & 63, c1 & 31)
    e0 = (expand5(raw0[0]), expand6(raw0[1]), expand5(raw0[2]))
    e1 = (expand5(raw1[0]), expand6(raw1[1]), expand5(raw1[2]))
    four = c0 > c1
    p2, p3 = [0, 0, 0], [0, 0, 0]
    for k in range(3):
        a, b = e0[k], e1[k]
        if rule == 1:  # D3D10
            if four:
                p2[k], p3[k] = (2 * a + b + 1) // 3, (a + 2 * b + 1) // 3
            else:
                p2[k] = (a + b + 1) // 2
        elif rule == 2:  # NVIDIA
            if k == 1:
                def g(x, y, w):
                    d = y - x
                    return (256 * x + trunc_div(d, 4) + 128 + d * w) // 256
                if four:
                    p2[k], p3[k] = g(a, b, 80), g(b, a, 80)
                else:
                    p2[k] = g(a, b, 128)
            else:
                v0, v1 = raw0[k], raw1[k]
                if four:
                    p2[k], p3[k] = ((2 * v0 + v1) * 22) // 8, ((v0 + 2 * v1) * 22) // 8
                else:
                    p2[k] = ((v0 + v1) * 33) // 8
        elif rule == 3:  # AMD
            if four:
                p2[k], p3[k] = (43 * a + 21 * b + 32) >> 6, (21 * a + 43 * b + 32) >> 6
            else:
                p2[k] = (a + b + 1) >> 1
        elif rule == 4:  # Mesa llvmpipe
            if four:
                p2[k], p3[k] = (171 * a + 85 * b) >> 8, (86 * a + 170 * b) >> 8
            else:
                p2[k] = (a + b + 1) >> 1
    if not four:
        p3 = [0, 0, 0]  # 3-colour mode: index 3 is black
    return [tuple(e0), tuple(e1), tuple(p2), tuple(p3)]


def texel(block, t, rule):
    c0, c1, idx = struct.unpack_from("<HHI", block, 0)
    return palette(c0, c1, rule)[(idx >> (2 * t)) & 3]


# ---- the file ------------------------------------------------------------

class Radm:
    def __init__(self, data):
        self.d = data
        self.read_header()
        self.read_meta()
        self.read_patches()
        self.read_perm()
        self.read_tiles()
        self.read_sparse()
        self.read_emit()
        self.read_prov_stat()
        self.read_receivers()

    def u32(self, off):
        return struct.unpack_from("<I", self.d, off)[0]

    def u64(self, off):
        return struct.unpack_from("<Q", self.d, off)[0]

    def read_header(self):
        d = self.d
        need(len(d) >= 64, "3", 0, "shorter than the 64-byte header")
        need(d[:8] == MAGIC, "3", 0, "bad magic")
        need(self.u32(8) == 1, "3", 8, "version is not 1")
        need(zlib.crc32(d[:60]) == self.u32(60), "3", 60, "header CRC")
        need(self.u32(12) == 0 and self.u32(20) == 0 and d[44:60] == bytes(16), "3", 12, "reserved")
        count, dir_off, file_size = self.u32(16), self.u64(24), self.u64(32)
        need(file_size == len(d), "3", 32, "file_size %d, file has %d bytes" % (file_size, len(d)))
        need(count <= 64, "3", 16, "section_count > 64")
        need(dir_off % 64 == 0 and dir_off >= 64 and dir_off + 32 * count <= len(d), "4.2", 24, "directory range")
        need(zlib.crc32(d[dir_off:dir_off + 32 * count]) == self.u32(40), "4.3", 40, "directory CRC")
        need(d[64:dir_off] == bytes(dir_off - 64), "2", 64, "padding")
        self.sections = {}
        end = dir_off + 32 * count
        required = {b"META": 1, b"PTCH": 1, b"PERM": 1, b"TDIR": 1, b"DENS": 1, b"SPRS": 1, b"EMIT": 1,
                    b"PROV": 0, b"STAT": 0, b"RCVR": 0}
        for i in range(count):
            e = dir_off + 32 * i
            typ = d[e:e + 4]
            flags, off, size, crc, res = struct.unpack_from("<IQQII", d, e + 4)
            need(res == 0 and flags & ~1 == 0, "4.1", e, "reserved")
            need(off % 64 == 0, "4.2", e + 8, "unaligned payload")
            need(off + size <= len(d), "4.2", e + 8, "payload past the end")
            need(off >= end, "4.2", e + 8, "overlap")
            need(d[end:off] == bytes(off - end), "2", end, "padding")
            end = off + size
            if typ in required:
                need(typ not in self.sections, "4.4", e, "duplicate")
                need(flags == required[typ], "4.4", e + 4, "flags of a known section")
            else:
                need(flags & 1 == 0, "4.4", e, "unknown required section %r" % typ)
            need(zlib.crc32(d[off:off + size]) == crc, "4.3", off, "payload CRC of %r" % typ)
            self.sections[typ] = d[off:off + size]
            self.sections.setdefault(b"@" + typ, off)
        padded = (end + 63) // 64 * 64
        need(padded == len(d), "3", 32, "file does not end at the last payload rounded up to 64")
        need(d[end:] == bytes(len(d) - end), "2", end, "padding")
        for t in (b"META", b"PTCH", b"PERM", b"TDIR", b"DENS"):
            need(t in self.sections, "4.4", None, "missing %r" % t)

    def read_meta(self):
        m = self.sections[b"META"]
        need(len(m) == 144, "5", None, "META size")
        (self.N, self.M, self.C, self.bounces, self.feed, self.split, codec, self.rule, self.ts,
         self.form) = struct.unpack_from("<10I", m, 0)
        self.voxel = struct.unpack_from("<f", m, 40)[0]
        self.origin = struct.unpack_from("<3f", m, 44)
        self.dims = struct.unpack_from("<3I", m, 56)
        bmin, bmax = struct.unpack_from("<3f", m, 68), struct.unpack_from("<3f", m, 80)
        need(1 <= self.N <= 2**31 - 1 and self.M <= self.N, "5", 0, "N, M")
        need(self.C in (1, 3), "5", 8, "channels")
        need(1 <= self.bounces <= 255 or self.bounces == 0xFFFFFFFF, "5", 12, "bounces")
        need(self.feed in (1, 2) and self.split in (1, 2) and codec == 1, "5", 16, "feed/split/codec")
        need(1 <= self.rule <= 4, "5", 28, "bc1_decoder")
        need(4 <= self.ts <= 16384 and self.ts % 4 == 0, "5", 32, "tile_size")
        need(self.form in (0, 1), "5", 36, "transfer form")
        need(self.u32_of(m, 92) == 0, "5", 92, "reserved")
        need(finite(self.voxel) and self.voxel > 0, "5", 40, "voxel_size")
        need(all(finite(x) for x in self.origin + bmin + bmax), "5", 44, "non-finite")
        need(all(1 <= x <= 2**20 for x in self.dims), "5", 56, "grid_dims")
        need(all(bmin[i] <= bmax[i] for i in range(3)), "5", 68, "bounds")
        self.ch = []
        for c in range(3):
            vmax, L, thr, res = struct.unpack_from("<fffI", m, 96 + 16 * c)
            if c >= self.C:
                need(m[96 + 16 * c:112 + 16 * c] == bytes(16), "5", 96 + 16 * c, "unused channel")
                continue
            need(finite(vmax) and finite(L) and finite(thr), "5", 96 + 16 * c, "non-finite")
            need(vmax > 0 and L > 0 and thr >= 0 and res == 0, "5", 96 + 16 * c, "channel params")
            self.ch.append((vmax, L))
        self.Mp = (self.M + 3) // 4 * 4
        self.tiles = (self.Mp + self.ts - 1) // self.ts if self.M else 0

    @staticmethod
    def u32_of(buf, off):
        return struct.unpack_from("<I", buf, off)[0]

    def read_patches(self):
        p = self.sections[b"PTCH"]
        need(len(p) == 56 * self.N, "6.1", None, "PTCH size")
        self.patches = []
        prev = None
        inm = 0
        h = self.voxel
        for i in range(self.N):
            r = 56 * i
            vi, vj, vk, axis, flags, part, res = struct.unpack_from("<3IBBBB", p, r)
            alb = struct.unpack_from("<3f", p, r + 16)
            em = struct.unpack_from("<3f", p, r + 28)
            pt = struct.unpack_from("<3f", p, r + 40)
            area = struct.unpack_from("<f", p, r + 52)[0]
            need(vi < self.dims[0] and vj < self.dims[1] and vk < self.dims[2], "6.1", i, "voxel")
            need(axis < 6 and flags & ~3 == 0 and res == 0, "6.1", i, "axis/flags/reserved")
            need(all(finite(a) and 0 <= a <= 1 for a in alb), "6.1", i, "albedo")
            need(all(finite(e) and e >= 0 for e in em), "6.1", i, "emission")
            need(bool(flags & 1) == any(e > 0 for e in em), "6.1", i, "emitter flag")
            # SPEC 6.1: the point inside the voxel box grown by half a voxel.
            need(all(finite(x) for x in pt), "6.1", i, "point not finite")
            for d, v in enumerate((vi, vj, vk)):
                lo = self.origin[d] + (v - 0.5) * h
                hi = self.origin[d] + (v + 1.5) * h
                tol = 1e-4 * h + 1e-6 * max(abs(lo), abs(hi))
                need(lo - tol <= pt[d] <= hi + tol, "6.1", i, "point[%d] %r outside [%r, %r]" % (d, pt[d], lo, hi))
            need(finite(area) and 0 < area <= h * h * (1 + 1e-4), "6.1", i, "area %r" % area)
            # SPEC 6.2: strictly increasing (voxel_linear, axis, part); parts 0..k-1.
            face = ((vk * self.dims[1] + vj) * self.dims[0] + vi) * 8 + axis
            need(prev is None or (face, part) > prev, "6.2", i, "patch order")
            want = prev[1] + 1 if prev is not None and prev[0] == face else 0
            need(part == want, "6.2", i, "part %d, the face's next part is %d" % (part, want))
            prev = (face, part)
            inm += (flags >> 1) & 1
            self.patches.append(flags)
        need(inm == self.M, "6.1", None, "in-matrix count")

    def read_perm(self):
        p = self.sections[b"PERM"]
        need(len(p) == 4 * self.M, "7", None, "PERM size")
        self.perm = list(struct.unpack_from("<%dI" % self.M, p, 0))
        need(len(set(self.perm)) == self.M, "7", None, "duplicate")
        need(all(x < self.N and self.patches[x] & 2 for x in self.perm), "7", None, "not in-matrix")

    def extent(self, tx, ty):
        return min(self.ts, self.Mp - tx * self.ts), min(self.ts, self.Mp - ty * self.ts)

    def read_tiles(self):
        td, dn = self.sections[b"TDIR"], self.sections[b"DENS"]
        need(len(td) == 16 * self.tiles * self.tiles, "8.3", None, "TDIR size")
        self.tile = {}
        end = 0
        for t in range(self.tiles * self.tiles):
            off, size, flags = struct.unpack_from("<QII", td, 16 * t)
            tx, ty = t % self.tiles, t // self.tiles
            need(flags & ~1 == 0, "8.3", t, "tile flags")
            if not flags & 1:
                need(off == 0 and size == 0, "8.3", t, "absent tile with data")
                continue
            w, h = self.extent(tx, ty)
            need(size == (w // 4) * (h // 4) * 8 and off % 64 == 0, "8.3", t, "tile size/alignment")
            need(off >= end and off + size <= len(dn), "8.4", t, "tile range")
            need(dn[end:off] == bytes(off - end), "8.4", t, "padding")
            end = off + size
            self.tile[(tx, ty)] = dn[off:off + size]
        need(end == len(dn), "8.4", None, "DENS end")
        # SPEC 8.1: texels past M decode to black.
        for (tx, ty), blocks in self.tile.items():
            w, h = self.extent(tx, ty)
            for y in range(h):
                for x in range(w):
                    row, col = ty * self.ts + y, tx * self.ts + x
                    if row >= self.M or col >= self.M:
                        b = (y // 4) * (w // 4) + x // 4
                        need(texel(blocks[8 * b:8 * b + 8], (y % 4) * 4 + x % 4, self.rule) == (0, 0, 0),
                             "8.1", None, "padding texel not black")

    def read_sparse(self):
        self.sparse = {}
        s = self.sections.get(b"SPRS")
        if s is None:
            return
        M, C = self.M, self.C
        need(len(s) >= 4 * (M + 1), "10", None, "SPRS size")
        rs = struct.unpack_from("<%dI" % (M + 1), s, 0)
        nnz = rs[M]
        need(len(s) == 4 * (M + 1) + 4 * nnz + 4 * nnz * C and nnz >= 1, "10", None, "SPRS size")
        need(rs[0] == 0 and all(rs[r] <= rs[r + 1] for r in range(M)), "10", None, "row_start")
        col = struct.unpack_from("<%dI" % nnz, s, 4 * (M + 1))
        val = struct.unpack_from("<%df" % (nnz * C), s, 4 * (M + 1) + 4 * nnz)
        for r in range(M):
            for k in range(rs[r], rs[r + 1]):
                need(col[k] < M and (k == rs[r] or col[k] > col[k - 1]), "10", k, "columns")
                for c in range(C):
                    v = val[k * C + c]
                    need(finite(v), "10", k, "value")
                    self.sparse[(r, col[k], c)] = v

    def read_emit(self):
        s = self.sections.get(b"EMIT")
        if s is None:
            return
        need(len(s) >= 8, "11", None, "EMIT size")
        k, res = struct.unpack_from("<II", s, 0)
        need(res == 0 and k >= 1 and len(s) == 8 + 4 * k + 4 * k * self.M, "11", None, "EMIT size")
        idx = struct.unpack_from("<%dI" % k, s, 8)
        need(all(i < self.M for i in idx) and all(idx[i] < idx[i + 1] for i in range(k - 1)), "11", None, "index")
        emitters = [r for r in range(self.M) if self.patches[self.perm[r]] & 1]
        need(list(idx) == emitters, "11", None, "emitter list")
        ff = struct.unpack_from("<%df" % (k * self.M), s, 8 + 4 * k)
        need(all(finite(v) and 0 <= v <= 1 for v in ff), "11", None, "form factor")

    def read_prov_stat(self):
        p = self.sections.get(b"PROV")
        if p is not None:
            need(len(p) >= 40, "12.1", None, "PROV size")
            a, b = struct.unpack_from("<II", p, 0)
            need(len(p) == 40 + a + b and a >= 1 and b"\0" not in p[40:], "12.1", None, "PROV")
        s = self.sections.get(b"STAT")
        if s is not None:
            need(len(s) % 32 == 0 and 0 < len(s) <= 32 * 256, "12.2", None, "STAT size")
            names = set()
            for i in range(len(s) // 32):
                raw = s[32 * i:32 * i + 24]
                name = raw.rstrip(b"\0")
                need(1 <= len(name) <= 23 and b"\0" not in name, "12.2", i, "name")
                need(all(ch in b"abcdefghijklmnopqrstuvwxyz0123456789_" for ch in name), "12.2", i, "name")
                need(name not in names, "12.2", i, "repeated name")
                names.add(name)
                need(finite(struct.unpack_from("<d", s, 32 * i + 24)[0]), "12.2", i, "value")

    def read_receivers(self):
        """SPEC 11a: R receivers on the fine grid S times the voxels', a
        stream of varints: per receiver its slot step (cell linear index * 6
        + direction), its entry count, then per entry a patch step and a
        weight code (weight = code / scale)."""
        self.receivers = []
        self.subdiv = self.rays = 0
        s = self.sections.get(b"RCVR")
        if s is None:
            return
        need(len(s) >= 32, "11a", None, "RCVR size %d, under its 32-byte header" % len(s))
        R, E, S, rays, scale = struct.unpack_from("<5I", s, 0)
        need(s[20:32] == bytes(12), "11a", 20, "reserved")
        need(2 <= S <= 8 and all(d * S <= 2**20 for d in self.dims), "11a", 8, "S %d" % S)
        need(rays >= 1, "11a", 12, "rays 0")
        need(1 <= scale <= 2**24, "11a", 16, "scale %d" % scale)
        need(R >= 1 and len(s) >= 32 + 2 * R + 2 * E, "11a", 0,
             "RCVR size %d, R %d and E %d need 32 + 2 R + 2 E at least" % (len(s), R, E))
        X, Y, Z = (d * S for d in self.dims)
        at = [32]

        def varint(what):
            start, value, shift = at[0], 0, 0
            while True:
                need(at[0] < len(s) and at[0] - start < 10, "11a", start, "%s: varint cut off or too long" % what)
                b = s[at[0]]
                at[0] += 1
                value |= (b & 0x7F) << shift
                shift += 7
                if b < 0x80:
                    need(at[0] - start == 1 or b != 0, "11a", start, "%s: varint not minimal" % what)
                    need(value < 2**64, "11a", start, "%s: varint past 64 bits" % what)
                    return start, value

        slot, total = 0, 0
        for r in range(R):
            o, step = varint("receiver %d slot step" % r)
            slot = (slot if r else 0) + step
            need((r == 0 or step > 0) and slot < 6 * X * Y * Z, "11a", o,
                 "receiver %d: slot %d past the fine grid or not increasing" % (r, slot))
            o, n = varint("receiver %d entry count" % r)
            need(total + n <= E, "11a", o, "receiver %d: entries past E" % r)
            patch, codes = 0, 0
            for k in range(n):
                o, step = varint("receiver %d patch step" % r)
                patch = (patch if k else 0) + step
                need((k == 0 or step > 0) and patch < self.N, "11a", o,
                     "receiver %d: patch %d out of range or order" % (r, patch))
                o, code = varint("receiver %d weight code" % r)
                need(1 <= code <= scale, "11a", o, "receiver %d: weight code %d not 1..scale" % (r, code))
                codes += code
                cell, direction = divmod(slot, 6)
                self.receivers.append((r, slot, cell % X, (cell // X) % Y, cell // (X * Y), direction,
                                       patch, f32(code / scale)))
            need(codes <= scale, "11a", o, "receiver %d: weights sum to %d / %d, over 1" % (r, codes, scale))
            total += n
        need(at[0] == len(s), "11a", at[0], "bytes after the last receiver")
        need(total == E, "11a", 4, "E %d, the receivers have %d entries" % (E, total))
        self.subdiv, self.rays = S, rays

    # ---- SPEC 9: one entry ----
    def dense(self, r, c, ch):
        tx, ty = c // self.ts, r // self.ts
        blocks = self.tile.get((tx, ty))
        if blocks is None:
            return 0.0
        w, _ = self.extent(tx, ty)
        x, y = c - tx * self.ts, r - ty * self.ts
        b = (y // 4) * (w // 4) + x // 4
        rgb = texel(blocks[8 * b:8 * b + 8], (y % 4) * 4 + x % 4, self.rule)
        q = rgb[1] if self.C == 1 else rgb[ch]
        if q == 0:
            return 0.0
        vmax, L = self.ch[ch]
        if q == 255:
            return vmax
        return f32(vmax * math.exp((q / 255.0 - 1.0) * L))

    def entry(self, r, c, ch):
        return f32(self.dense(r, c, ch) + self.sparse.get((r, c, ch), 0.0))


def main(argv):
    if len(argv) != 3 or argv[1] not in ("check", "dump", "receivers"):
        sys.stderr.write(__doc__)
        return 2
    with open(argv[2], "rb") as f:
        data = f.read()
    try:
        radm = Radm(data)
    except (Reject, struct.error) as e:
        sys.stderr.write("%s: rejected: %s\n" % (argv[2], e))
        return 1
    if argv[1] == "check":
        print("%s: valid (N %d, M %d, channels %d)" % (argv[2], radm.N, radm.M, radm.C))
        return 0
    if argv[1] == "receivers":
        out = ["subdiv %d rays %d" % (radm.subdiv, radm.rays)]
        out += ["%d %d %d %d %d %d %d %r" % e for e in radm.receivers]
        sys.stdout.write("\n".join(out) + "\n")
        return 0
    out = []
    for r in range(radm.M):
        for c in range(radm.M):
            for ch in range(radm.C):
                out.append("%d %d %d %d %d %r" % (r, c, ch, radm.perm[r], radm.perm[c], radm.entry(r, c, ch)))
    sys.stdout.write("\n".join(out) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
