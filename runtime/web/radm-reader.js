// radm-reader.js: the .radm container (formats/radm/SPEC.md, version 1) read in JavaScript,
// for browsers and Node (an ES module, no dependencies). It checks what the C library's
// radm_parse checks, in the same order of sections, and refuses a file with a RadmError that
// names the problem id of SPEC.md section 14, the spec section, the file section and the byte
// offset: "cornell.radm: section PTCH at byte 512: patch 3: ... (patch-order, spec 6.2)".
//
//   import { parseRadm, decodeEntry } from './radm-reader.js';
//   const asset = parseRadm(arrayBuffer, 'cornell.radm');   // throws RadmError
//   decodeEntry(asset, row, col, channel);                    // SPEC 9.4, storage order
//
// Every section is checked, the optional ones included (PROV, STAT and RCVR: their fields, not
// only their CRCs), so that the verdict is the C library's on every file (tests/web checks it on
// the golden files). Nothing is copied but the file itself when it does not start at an 8-byte
// aligned offset of its buffer; the typed arrays of the asset are views into the bytes.
// What the reader does not do: it does not read unknown optional sections (their CRC is
// checked, SPEC 4.4); it keeps PROV's strings and STAT's numbers only for display.

export const RADM_MAGIC = [0x89, 0x52, 0x41, 0x44, 0x4d, 0x0d, 0x0a, 0x1a];
export const BC1_RULES = { 1: 'd3d10', 2: 'nvidia', 3: 'amd', 4: 'mesa' };
export const FEED_EMISSION = 1;
export const FEED_DIRECT = 2;
export const PATCH_EMITTER = 1;
export const PATCH_IN_MATRIX = 2;

const META = 0x4154454d, PTCH = 0x48435450, PERM = 0x4d524550, TDIR = 0x52494454, DENS = 0x534e4544,
      SPRS = 0x53525053, EMIT = 0x54494d45, PROV = 0x564f5250, STAT = 0x54415453, RCVR = 0x52564352;
// Known types and their flags (SPEC 4.4), in the writer's order.
const KNOWN = new Map([[META, 1], [PTCH, 1], [PERM, 1], [TDIR, 1], [DENS, 1], [SPRS, 1], [EMIT, 1],
                       [PROV, 0], [STAT, 0], [RCVR, 0]]);

export class RadmError extends Error {
  constructor(file, where, offset, message, problem, spec) {
    const at = offset === undefined || offset === null ? '' : ` at byte ${offset}`;
    super(`${file}: ${where}${at}: ${message} (${problem}, spec ${spec})`);
    this.name = 'RadmError';
    this.file = file;
    this.where = where;
    this.offset = offset;
    this.problem = problem;
    this.spec = spec;
  }
}

export function fourcc(type) {
  return String.fromCharCode(type & 255, (type >>> 8) & 255, (type >>> 16) & 255, type >>> 24);
}

// CRC-32/ISO-HDLC (SPEC 4.3).
const CRC_TABLE = (() => {
  const t = new Uint32Array(256);
  for (let i = 0; i < 256; i++) {
    let c = i;
    for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    t[i] = c >>> 0;
  }
  return t;
})();
export function crc32(bytes, start = 0, end = bytes.length) {
  let c = 0xffffffff;
  for (let i = start; i < end; i++) c = CRC_TABLE[(c ^ bytes[i]) & 255] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

// ---- BC1 (SPEC 9.1, 9.2) ---------------------------------------------------------------

function tdiv(a, b) { return a >= 0 ? Math.floor(a / b) : -Math.floor(-a / b); }
function nvGreen(x, y, w) { const d = y - x; return Math.floor((256 * x + tdiv(d, 4) + 128 + w * d) / 256); }

// The 16 texels of one block as rgb codes (out: Uint8Array(48)) under rule (1..4).
export function bc1DecodeBlock(b, o, rule, out) {
  const c0 = b[o] | (b[o + 1] << 8), c1 = b[o + 2] | (b[o + 3] << 8);
  const idx = (b[o + 4] | (b[o + 5] << 8) | (b[o + 6] << 16) | (b[o + 7] << 24)) >>> 0;
  const v0 = [c0 >> 11, (c0 >> 5) & 63, c0 & 31], v1 = [c1 >> 11, (c1 >> 5) & 63, c1 & 31];
  const e = (v, k) => (k === 1 ? (v << 2) | (v >> 4) : (v << 3) | (v >> 2));
  const pal = [[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]];
  const four = c0 > c1;
  for (let k = 0; k < 3; k++) {
    const a = e(v0[k], k), bb = e(v1[k], k);
    pal[0][k] = a;
    pal[1][k] = bb;
    let p2, p3 = 0;
    if (rule === 1) {
      if (four) { p2 = Math.floor((2 * a + bb + 1) / 3); p3 = Math.floor((a + 2 * bb + 1) / 3); }
      else p2 = (a + bb + 1) >> 1;
    } else if (rule === 2) {
      if (k === 1) {
        if (four) { p2 = nvGreen(a, bb, 80); p3 = nvGreen(bb, a, 80); } else p2 = nvGreen(a, bb, 128);
      } else if (four) {
        p2 = ((2 * v0[k] + v1[k]) * 22) >> 3; p3 = ((v0[k] + 2 * v1[k]) * 22) >> 3;
      } else p2 = ((v0[k] + v1[k]) * 33) >> 3;
    } else if (rule === 3) {
      if (four) { p2 = (43 * a + 21 * bb + 32) >> 6; p3 = (21 * a + 43 * bb + 32) >> 6; }
      else p2 = (a + bb + 1) >> 1;
    } else {
      if (four) { p2 = (171 * a + 85 * bb) >> 8; p3 = (86 * a + 170 * bb) >> 8; }
      else p2 = (a + bb + 1) >> 1;
    }
    pal[2][k] = p2;
    pal[3][k] = four ? p3 : 0;
  }
  for (let t = 0; t < 16; t++) {
    const s = (idx >>> (2 * t)) & 3;
    out[3 * t] = pal[s][0]; out[3 * t + 1] = pal[s][1]; out[3 * t + 2] = pal[s][2];
  }
  return out;
}

// SPEC 9.3: the 256 values of one channel's codes, in binary64 rounded once to binary32.
export function logcodeTable(vmax, L) {
  const t = new Float32Array(256);
  for (let q = 1; q < 256; q++) t[q] = q === 255 ? vmax : vmax * Math.exp((q / 255 - 1) * L);
  return t;
}

// ---- the parse -------------------------------------------------------------------------

function isF(x) { return Number.isFinite(x); }

/**
 * Parses and checks a .radm image. data: ArrayBuffer or a typed array / DataView over one.
 * name: what error messages call the file. Returns the asset (see the fields below); throws
 * RadmError for a damaged file.
 */
export function parseRadm(data, name = 'file') {
  let bytes;
  if (data instanceof ArrayBuffer) bytes = new Uint8Array(data);
  else if (ArrayBuffer.isView(data)) bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
  else throw new TypeError('parseRadm: data must be an ArrayBuffer or a view of one');
  if (bytes.byteOffset % 8 !== 0) bytes = bytes.slice(); // typed views below need alignment
  const S = bytes.length;
  const dv = new DataView(bytes.buffer, bytes.byteOffset, S);
  const fail = (where, offset, message, problem, spec) => {
    throw new RadmError(name, where, offset, message, problem, spec);
  };
  const u32 = (o) => dv.getUint32(o, true);
  const f32 = (o) => dv.getFloat32(o, true);
  const u64 = (o) => { // exact below 2^53, else a number past every size (refused as such)
    const lo = dv.getUint32(o, true), hi = dv.getUint32(o + 4, true);
    return hi >= 0x200000 ? Number.MAX_VALUE : hi * 4294967296 + lo;
  };

  // SPEC 3: the header, in the order the spec gives.
  if (S < 64) fail('header', 0, `file has ${S} bytes, the header alone needs 64`, 'file-too-small', '3');
  for (let i = 0; i < 8; i++)
    if (bytes[i] !== RADM_MAGIC[i]) fail('header', 0, 'magic bytes do not match a .radm file', 'bad-magic', '3');
  const version = u32(8);
  if (version !== 1) fail('header', 8, `version ${version}, this reader knows version 1`, 'version', '3');
  if (crc32(bytes, 0, 60) !== u32(60)) fail('header', 60, 'header CRC mismatch', 'header-crc', '3');
  if (u32(12) !== 0) fail('header', 12, 'header flags are not zero', 'header-reserved', '3');
  if (u32(20) !== 0) fail('header', 20, 'reserved field is not zero', 'header-reserved', '3');
  for (let i = 44; i < 60; i++)
    if (bytes[i] !== 0) fail('header', i, 'reserved bytes are not zero', 'header-reserved', '3');
  const fileSize = u64(32);
  if (fileSize > S) fail('header', 32, `file_size ${fileSize} but only ${S} bytes present (truncated)`, 'file-size', '3');
  if (fileSize < S) fail('header', 32, `${S - fileSize} bytes after file_size ${fileSize}`, 'trailing-data', '2');
  const count = u32(16);
  if (count > 64) fail('header', 16, `${count} sections, at most 64 allowed`, 'section-count', '3');
  const dirOff = u64(24);
  if (dirOff % 64 !== 0 || dirOff < 64)
    fail('header', 24, `directory_offset ${dirOff} is not a multiple of 64 at or after 64`, 'directory-range', '4.2');
  if (dirOff > S || 32 * count > S - dirOff)
    fail('header', 24, `directory of ${count} entries at ${dirOff} runs past the end`, 'directory-range', '4.2');
  if (crc32(bytes, dirOff, dirOff + 32 * count) !== u32(40))
    fail('header', 40, 'directory CRC mismatch', 'directory-crc', '4.3');

  // SPEC 4: the directory.
  const sections = [];
  const byType = new Map();
  let prevEnd = dirOff + 32 * count;
  for (let i = 0; i < count; i++) {
    const e = dirOff + 32 * i;
    const type = u32(e), flags = u32(e + 4), off = u64(e + 8), size = u64(e + 16), crc = u32(e + 24);
    const w = `directory entry ${i} (${fourcc(type)})`;
    if ((flags & ~1) !== 0) fail(w, e + 4, 'reserved flag bits are set', 'section-reserved', '4.1');
    if (u32(e + 28) !== 0) fail(w, e + 28, 'reserved field is not zero', 'section-reserved', '4.1');
    if (off % 64 !== 0) fail(w, e + 8, `payload offset ${off} is not a multiple of 64`, 'section-align', '4.2');
    if (off > S || size > S - off) fail(w, e + 16, `payload of ${size} bytes at ${off} runs past the end`, 'section-range', '4.2');
    if (off < prevEnd) fail(w, e + 8, `payload at ${off} overlaps or precedes the region before it (ends at ${prevEnd})`, 'section-overlap', '4.2');
    const known = KNOWN.get(type);
    if (known !== undefined) {
      if (byType.has(type)) fail(w, e, `a second ${fourcc(type)} section`, 'section-duplicate', '4.4');
      if ((flags & 1) !== known) fail(w, e + 4, `${fourcc(type)} must have flags ${known}`, 'section-flags', '4.4');
    } else if (flags & 1) {
      fail(w, e, `unknown section ${JSON.stringify(fourcc(type))} is marked required`, 'unknown-required-section', '4.4');
    }
    const s = { type, name: fourcc(type), flags, offset: off, size, crc, entry: e };
    sections.push(s);
    if (known !== undefined) byType.set(type, s);
    prevEnd = off + size;
  }
  for (const t of [META, PTCH, PERM, TDIR, DENS])
    if (!byType.has(t)) fail('directory', dirOff, `section ${fourcc(t)} is missing`, 'section-missing', '4.4');
  for (const s of sections)
    if (crc32(bytes, s.offset, s.offset + s.size) !== s.crc)
      fail(`section ${s.name}`, s.entry + 24, 'payload CRC mismatch', 'section-crc', '4.3');
  // SPEC 2 rule 4 and 5: zero padding, the file ends at round_up(last_end, 64).
  {
    const regions = [[0, 64], [dirOff, dirOff + 32 * count], ...sections.map((s) => [s.offset, s.offset + s.size])];
    regions.sort((a, b) => a[0] - b[0]);
    let at = 0;
    for (const [a, b] of regions) {
      for (let i = at; i < a; i++) if (bytes[i] !== 0) fail('file', i, 'a padding byte is not zero', 'padding', '2');
      at = Math.max(at, b);
    }
    const want = Math.ceil(at / 64) * 64;
    for (let i = at; i < S; i++) if (bytes[i] !== 0) fail('file', i, 'a padding byte is not zero', 'padding', '2');
    if (fileSize !== want) fail('header', 32, `file_size ${fileSize}, the layout ends at ${want}`, 'file-size', '3');
  }

  // SPEC 5: META.
  const sm = byType.get(META);
  if (sm.size !== 144) fail('section META', sm.offset, `META has ${sm.size} bytes, not 144`, 'meta-size', '5');
  const mo = sm.offset;
  const metaBad = (o, msg) => fail('section META', mo + o, msg, 'meta-field', '5');
  const metaNF = (o, what) => fail('section META', mo + o, `${what} is not finite`, 'meta-not-finite', '5');
  const meta = {
    patchCount: u32(mo), matrixSize: u32(mo + 4), channelCount: u32(mo + 8), bounces: u32(mo + 12),
    feed: u32(mo + 16), split: u32(mo + 20), denseCodec: u32(mo + 24), bc1Decoder: u32(mo + 28),
    tileSize: u32(mo + 32), transfer: u32(mo + 36), voxelSize: f32(mo + 40),
    gridOrigin: [f32(mo + 44), f32(mo + 48), f32(mo + 52)], gridDims: [u32(mo + 56), u32(mo + 60), u32(mo + 64)],
    boundsMin: [f32(mo + 68), f32(mo + 72), f32(mo + 76)], boundsMax: [f32(mo + 80), f32(mo + 84), f32(mo + 88)],
    channels: [],
  };
  const N = meta.patchCount, M = meta.matrixSize, C = meta.channelCount;
  if (N < 1 || N > 0x7fffffff) metaBad(0, `patch_count ${N} is not in 1..2^31-1`);
  if (M > N) metaBad(4, `matrix_size ${M} exceeds patch_count ${N}`);
  if (C !== 1 && C !== 3) metaBad(8, `channel_count ${C} is not 1 or 3`);
  if (!((meta.bounces >= 1 && meta.bounces <= 255) || meta.bounces === 0xffffffff)) metaBad(12, `bounces ${meta.bounces} is not 1..255 or infinite`);
  if (meta.feed !== 1 && meta.feed !== 2) metaBad(16, `feed ${meta.feed} is not 1 (emission) or 2 (direct)`);
  if (meta.split !== 1 && meta.split !== 2) metaBad(20, `split ${meta.split} is not 1 or 2`);
  if (meta.denseCodec !== 1) metaBad(24, `dense_codec ${meta.denseCodec} is not 1 (BC1)`);
  if (!(meta.bc1Decoder >= 1 && meta.bc1Decoder <= 4)) metaBad(28, `bc1_decoder ${meta.bc1Decoder} is not 1..4`);
  if (meta.tileSize % 4 !== 0 || meta.tileSize < 4 || meta.tileSize > 16384) metaBad(32, `tile_size ${meta.tileSize} is not a multiple of 4 in 4..16384`);
  if (meta.transfer !== 0 && meta.transfer !== 1) metaBad(36, `transfer ${meta.transfer} is not 0 (T) or 1 (G)`);
  if (!isF(meta.voxelSize)) metaNF(40, 'voxel_size');
  if (!(meta.voxelSize > 0)) metaBad(40, `voxel_size ${meta.voxelSize} is not > 0`);
  for (let k = 0; k < 3; k++) {
    if (!isF(meta.gridOrigin[k])) metaNF(44 + 4 * k, 'grid_origin');
    if (meta.gridDims[k] < 1 || meta.gridDims[k] > 1 << 20) metaBad(56 + 4 * k, `grid_dims[${k}] ${meta.gridDims[k]} is not 1..2^20`);
  }
  for (let k = 0; k < 3; k++) {
    if (!isF(meta.boundsMin[k])) metaNF(68 + 4 * k, 'bounds_min');
    if (!isF(meta.boundsMax[k])) metaNF(80 + 4 * k, 'bounds_max');
    if (!(meta.boundsMin[k] <= meta.boundsMax[k])) metaBad(80 + 4 * k, `bounds_min[${k}] > bounds_max[${k}]`);
  }
  if (u32(mo + 92) !== 0) metaBad(92, 'reserved field is not zero');
  for (let c = 0; c < 3; c++) {
    const co = 96 + 16 * c;
    if (c >= C) {
      for (let i = 0; i < 16; i++) if (bytes[mo + co + i] !== 0) metaBad(co + i, `channel ${c} parameters must be zero for ${C} channel(s)`);
      continue;
    }
    const p = { vmax: f32(mo + co), logRange: f32(mo + co + 4), threshold: f32(mo + co + 8) };
    if (!isF(p.vmax)) metaNF(co, 'vmax'); else if (!(p.vmax > 0)) metaBad(co, `channel ${c} vmax ${p.vmax} is not > 0`);
    if (!isF(p.logRange)) metaNF(co + 4, 'log_range'); else if (!(p.logRange > 0)) metaBad(co + 4, `channel ${c} log_range ${p.logRange} is not > 0`);
    if (!isF(p.threshold)) metaNF(co + 8, 'threshold'); else if (!(p.threshold >= 0)) metaBad(co + 8, `channel ${c} threshold ${p.threshold} is negative`);
    if (u32(mo + co + 12) !== 0) metaBad(co + 12, 'reserved field is not zero');
    meta.channels.push(p);
  }
  const Mp = (M + 3) & ~3;
  const tiles = M === 0 ? 0 : Math.ceil(Mp / meta.tileSize);

  // SPEC 6: PTCH.
  const sp = byType.get(PTCH);
  const W = 'section PTCH';
  if (sp.size !== 56 * N) fail(W, sp.offset, `PTCH has ${sp.size} bytes, not 56 x ${N}`, 'patch-list-size', '6.1');
  const voxel = new Uint32Array(3 * N), axisArr = new Uint8Array(N), flagsArr = new Uint8Array(N), part = new Uint8Array(N);
  const albedo = new Float32Array(3 * N), emission = new Float32Array(3 * N), point = new Float32Array(3 * N), area = new Float32Array(N);
  const h = meta.voxelSize, face = h * h;
  let inMatrix = 0;
  let prev = null;
  for (let i = 0; i < N; i++) {
    const o = sp.offset + 56 * i;
    const pf = (at, msg) => fail(W, o + at, `patch ${i}: ${msg}`, 'patch-field', '6.1');
    const pnf = (at, what) => fail(W, o + at, `patch ${i}: ${what} is not finite`, 'patch-not-finite', '6.1');
    for (let d = 0; d < 3; d++) {
      voxel[3 * i + d] = u32(o + 4 * d);
      if (voxel[3 * i + d] >= meta.gridDims[d]) pf(4 * d, `voxel[${d}] ${voxel[3 * i + d]} is outside the grid (${meta.gridDims[d]})`);
    }
    const ax = bytes[o + 12], fl = bytes[o + 13], pt = bytes[o + 14];
    if (ax > 5) pf(12, `axis ${ax} is not 0..5`);
    if (fl & ~3) pf(13, `reserved flag bits 0x${(fl & ~3).toString(16)} are set`);
    if (bytes[o + 15] !== 0) pf(15, 'reserved byte is not zero');
    axisArr[i] = ax; flagsArr[i] = fl; part[i] = pt;
    let emits = false;
    for (let k = 0; k < 3; k++) {
      const a = f32(o + 16 + 4 * k), e = f32(o + 28 + 4 * k), p = f32(o + 40 + 4 * k);
      if (!isF(a)) pnf(16 + 4 * k, 'albedo');
      if (!(a >= 0 && a <= 1)) pf(16 + 4 * k, `albedo ${a} is not in [0, 1]`);
      if (!isF(e)) pnf(28 + 4 * k, 'emission');
      if (!(e >= 0)) pf(28 + 4 * k, `emission ${e} is negative`);
      if (!isF(p)) pnf(40 + 4 * k, 'point');
      if (e > 0) emits = true;
      albedo[3 * i + k] = a; emission[3 * i + k] = e; point[3 * i + k] = p;
    }
    if (emits !== ((fl & PATCH_EMITTER) !== 0)) pf(13, `the emitter flag ${fl & 1} does not match the emission`);
    if (fl & PATCH_IN_MATRIX) inMatrix++;
    // SPEC 6.2: sorted by (voxel_linear, axis, part); (k, j, i) in that order compares as voxel_linear does.
    const key = [voxel[3 * i + 2], voxel[3 * i + 1], voxel[3 * i], ax, pt];
    if (prev) {
      let cmp = 0;
      for (let q = 0; q < 4 && cmp === 0; q++) cmp = Math.sign(key[q] - prev[q]);
      if (cmp < 0 || (cmp === 0 && pt <= prev[4]))
        fail(W, o, `patch ${i}: not after patch ${i - 1} in (voxel, axis, part) order`, 'patch-order', '6.2');
      if (cmp === 0 && pt !== prev[4] + 1) fail(W, o + 14, `patch ${i}: part ${pt} does not follow part ${prev[4]}`, 'patch-part', '6.2');
      if (cmp > 0 && pt !== 0) fail(W, o + 14, `patch ${i}: the first part of its face is ${pt}, not 0`, 'patch-part', '6.2');
    } else if (pt !== 0) fail(W, o + 14, `patch ${i}: the first part of its face is ${pt}, not 0`, 'patch-part', '6.2');
    prev = key;
    for (let d = 0; d < 3; d++) {
      const a = meta.gridOrigin[d] + (voxel[3 * i + d] - 0.5) * h, b = meta.gridOrigin[d] + (voxel[3 * i + d] + 1.5) * h;
      const tol = 1e-4 * h + 1e-6 * Math.max(Math.abs(a), Math.abs(b));
      const p = point[3 * i + d];
      if (!(p >= a - tol && p <= b + tol))
        fail(W, o + 40 + 4 * d, `patch ${i}: point[${d}] ${p} lies outside its voxel box grown by half a voxel`, 'patch-point', '6.1');
    }
    const ar = f32(o + 52);
    if (!isF(ar)) pnf(52, 'area');
    if (!(ar > 0 && ar <= face * (1 + 1e-4))) fail(W, o + 52, `patch ${i}: area ${ar} is not in (0, voxel_size^2]`, 'patch-area', '6.1');
    area[i] = ar;
  }
  if (inMatrix !== M) fail(W, sp.offset, `${inMatrix} patches have the in-matrix flag, matrix_size is ${M}`, 'patch-matrix-count', '6.1');

  // SPEC 7: PERM.
  const sq = byType.get(PERM);
  if (sq.size !== 4 * M) fail('section PERM', sq.offset, `PERM has ${sq.size} bytes, not 4 x ${M}`, 'permutation-size', '7');
  const perm = new Uint32Array(bytes.buffer, bytes.byteOffset + sq.offset, M);
  const inverse = new Int32Array(N).fill(-1);
  for (let s = 0; s < M; s++) {
    const p = perm[s];
    if (p >= N || !(flagsArr[p] & PATCH_IN_MATRIX) || inverse[p] >= 0)
      fail('section PERM', sq.offset + 4 * s, `perm[${s}] = ${p} is not a patch in the matrix, or repeats`, 'permutation-not-bijection', '7');
    inverse[p] = s;
  }

  // SPEC 8.3, 8.4: TDIR and DENS.
  const st = byType.get(TDIR), sd = byType.get(DENS);
  if (st.size !== 16 * tiles * tiles) fail('section TDIR', st.offset, `TDIR has ${st.size} bytes, not 16 x ${tiles}^2`, 'tile-directory-size', '8.3');
  const extent = (t) => Math.min(meta.tileSize, Mp - t * meta.tileSize);
  const tileList = [];
  let denseEnd = 0;
  for (let ty = 0; ty < tiles; ty++)
    for (let tx = 0; tx < tiles; tx++) {
      const o = st.offset + 16 * (ty * tiles + tx);
      const toff = u64(o), tsize = u32(o + 8), tfl = u32(o + 12);
      const w = extent(tx), hh = extent(ty);
      const bad = (at, msg) => fail('section TDIR', o + at, `tile (${tx}, ${ty}): ${msg}`, 'tile-entry', '8.3');
      if (tfl & ~1) bad(12, 'reserved flag bits are set');
      if (!(tfl & 1)) {
        if (toff !== 0 || tsize !== 0) bad(0, 'absent, but its offset or size is not 0');
        tileList.push(null);
        continue;
      }
      if (tsize !== (w / 4) * (hh / 4) * 8) bad(8, `size ${tsize}, a ${w} x ${hh} tile has ${(w / 4) * (hh / 4) * 8}`);
      if (toff % 64 !== 0) bad(0, `offset ${toff} is not a multiple of 64`);
      if (toff < denseEnd || toff > sd.size || tsize > sd.size - toff)
        fail('section DENS', sd.offset + Math.min(toff, sd.size), `tile (${tx}, ${ty}) at ${toff} overlaps, is out of order or runs past DENS`, 'dense-layout', '8.4');
      for (let i = denseEnd; i < toff; i++)
        if (bytes[sd.offset + i] !== 0) fail('section DENS', sd.offset + i, 'a padding byte between tiles is not zero', 'padding', '2');
      tileList.push({ tx, ty, w, h: hh, offset: toff, size: tsize, blocks: new Uint8Array(bytes.buffer, bytes.byteOffset + sd.offset + toff, tsize) });
      denseEnd = toff + tsize;
    }
  if (sd.size !== denseEnd) fail('section DENS', sd.offset, `DENS has ${sd.size} bytes, the last tile ends at ${denseEnd}`, 'dense-layout', '8.4');
  // SPEC 8.1: texels past M decode to black under the file's rule.
  {
    const rgb = new Uint8Array(48);
    for (const t of tileList) {
      if (!t) continue;
      const x0 = t.tx * meta.tileSize, y0 = t.ty * meta.tileSize;
      if (x0 + t.w <= M && y0 + t.h <= M) continue;
      const bw = t.w / 4;
      for (let by = 0; by < t.h / 4; by++)
        for (let bx = 0; bx < bw; bx++) {
          if (x0 + 4 * bx + 4 <= M && y0 + 4 * by + 4 <= M) continue;
          bc1DecodeBlock(t.blocks, 8 * (by * bw + bx), meta.bc1Decoder, rgb);
          for (let q = 0; q < 16; q++) {
            const x = x0 + 4 * bx + (q & 3), y = y0 + 4 * by + (q >> 2);
            if ((x >= M || y >= M) && (rgb[3 * q] | rgb[3 * q + 1] | rgb[3 * q + 2]))
              fail('section DENS', sd.offset + t.offset + 8 * (by * bw + bx), `texel (${x}, ${y}) past the matrix is not black`, 'dense-padding-texels', '8.1');
          }
        }
    }
  }

  // SPEC 10: SPRS.
  let sparse = null;
  const ss = byType.get(SPRS);
  if (ss) {
    const w = 'section SPRS';
    if (ss.size < 4 * (M + 1)) fail(w, ss.offset, `SPRS has ${ss.size} bytes, less than row_start's ${4 * (M + 1)}`, 'sparse-size', '10');
    const rowStart = new Uint32Array(bytes.buffer, bytes.byteOffset + ss.offset, M + 1);
    const nnz = rowStart[M];
    if (ss.size !== 4 * (M + 1) + 4 * nnz + 4 * nnz * C)
      fail(w, ss.offset, `SPRS has ${ss.size} bytes, not ${4 * (M + 1) + 4 * nnz + 4 * nnz * C} for ${nnz} entries`, 'sparse-size', '10');
    if (rowStart[0] !== 0) fail(w, ss.offset, 'row_start[0] is not 0', 'sparse-rows', '10');
    if (nnz < 1) fail(w, ss.offset + 4 * M, 'no entries (a SPRS section with none must be left out)', 'sparse-rows', '10');
    for (let r = 0; r < M; r++)
      if (rowStart[r + 1] < rowStart[r]) fail(w, ss.offset + 4 * (r + 1), `row_start decreases at row ${r + 1}`, 'sparse-rows', '10');
    const col = new Uint32Array(bytes.buffer, bytes.byteOffset + ss.offset + 4 * (M + 1), nnz);
    const co = ss.offset + 4 * (M + 1);
    for (let r = 0; r < M; r++)
      for (let k = rowStart[r]; k < rowStart[r + 1]; k++) {
        if (col[k] >= M) fail(w, co + 4 * k, `row ${r}: column ${col[k]} is not < ${M}`, 'sparse-columns', '10');
        if (k > rowStart[r] && col[k] <= col[k - 1]) fail(w, co + 4 * k, `row ${r}: columns not strictly increasing`, 'sparse-columns', '10');
      }
    const vo = co + 4 * nnz;
    const value = new Float32Array(bytes.buffer, bytes.byteOffset + vo, nnz * C);
    for (let k = 0; k < nnz * C; k++)
      if (!isF(value[k])) fail(w, vo + 4 * k, `value ${k} is not finite`, 'sparse-value', '10');
    sparse = { nnz, rowStart, col, value };
  }

  // SPEC 11: EMIT.
  let emitter = null;
  const se = byType.get(EMIT);
  if (se) {
    const w = 'section EMIT';
    if (se.size < 8) fail(w, se.offset, `EMIT has ${se.size} bytes`, 'emitter-size', '11');
    const K = u32(se.offset);
    if (K < 1) fail(w, se.offset, 'K is 0 (an EMIT with no emitter must be left out)', 'emitter-size', '11');
    if (u32(se.offset + 4) !== 0) fail(w, se.offset + 4, 'reserved field is not zero', 'emitter-size', '11');
    if (se.size !== 8 + 4 * K + 4 * K * M) fail(w, se.offset, `EMIT has ${se.size} bytes, not ${8 + 4 * K + 4 * K * M}`, 'emitter-size', '11');
    const index = new Uint32Array(bytes.buffer, bytes.byteOffset + se.offset + 8, K);
    let want = 0;
    for (let s = 0; s < M; s++) if (flagsArr[perm[s]] & PATCH_EMITTER) want++;
    for (let e = 0; e < K; e++) {
      const s = index[e];
      if (s >= M || (e > 0 && s <= index[e - 1]) || !(flagsArr[perm[s]] & PATCH_EMITTER))
        fail(w, se.offset + 8 + 4 * e, `index ${e} = ${s} is not an emitter's storage index in increasing order`, 'emitter-index', '11');
    }
    if (K !== want) fail(w, se.offset, `${K} emitters listed, ${want} in-matrix patches emit`, 'emitter-index', '11');
    const fo = se.offset + 8 + 4 * K;
    const ff = new Float32Array(bytes.buffer, bytes.byteOffset + fo, K * M);
    for (let k = 0; k < K * M; k++)
      if (!(isF(ff[k]) && ff[k] >= 0 && ff[k] <= 1)) fail(w, fo + 4 * k, `form factor ${k} = ${ff[k]} is not in [0, 1]`, 'emitter-value', '11');
    emitter = { count: K, index, ff };
  }

  // SPEC 12.1, 12.2: PROV and STAT.
  let provenance = null;
  const sv = byType.get(PROV);
  if (sv) {
    const w = 'section PROV';
    if (sv.size < 40) fail(w, sv.offset, `PROV has ${sv.size} bytes`, 'provenance', '12.1');
    const a = u32(sv.offset), b = u32(sv.offset + 4);
    if (a < 1 || sv.size !== 40 + a + b) fail(w, sv.offset, `PROV has ${sv.size} bytes, not 40 + ${a} + ${b}`, 'provenance', '12.1');
    const text = (o, n, what) => {
      const part = bytes.subarray(o, o + n);
      if (part.includes(0)) fail(w, o, `${what} holds a NUL byte`, 'provenance', '12.1');
      try { return new TextDecoder('utf-8', { fatal: true }).decode(part); }
      catch { return fail(w, o, `${what} is not UTF-8`, 'provenance', '12.1'); }
    };
    provenance = { toolVersion: text(sv.offset + 40, a, 'tool_version'), options: text(sv.offset + 40 + a, b, 'options') };
  }
  const stats = {};
  const sst = byType.get(STAT);
  if (sst) {
    const w = 'section STAT';
    if (sst.size === 0 || sst.size % 32 !== 0 || sst.size > 8192)
      fail(w, sst.offset, `STAT has ${sst.size} bytes, not a positive multiple of 32 up to 8192`, 'statistics', '12.2');
    for (let i = 0; i < sst.size / 32; i++) {
      const o = sst.offset + 32 * i;
      let n = 0;
      while (n < 24 && bytes[o + n] !== 0) n++;
      let nm = '';
      for (let k = 0; k < n; k++) {
        const ch = bytes[o + k];
        if (!((ch >= 97 && ch <= 122) || (ch >= 48 && ch <= 57) || ch === 95)) fail(w, o + k, `statistic ${i}: name byte ${ch} is not [a-z0-9_]`, 'statistics', '12.2');
        nm += String.fromCharCode(ch);
      }
      if (n < 1 || n > 23) fail(w, o, `statistic ${i}: name of ${n} characters`, 'statistics', '12.2');
      for (let k = n; k < 24; k++) if (bytes[o + k] !== 0) fail(w, o + k, `statistic ${i}: bytes after the name's NUL`, 'statistics', '12.2');
      if (nm in stats) fail(w, o, `statistic ${i}: name ${nm} repeats`, 'statistics', '12.2');
      const v = dv.getFloat64(o + 24, true);
      if (!isF(v)) fail(w, o + 24, `statistic ${i}: value is not finite`, 'statistics', '12.2');
      stats[nm] = v;
    }
  }

  // SPEC 11a: RCVR.
  let receivers = null;
  const sr = byType.get(RCVR);
  if (sr) {
    const w = 'section RCVR';
    const ro = sr.offset;
    if (sr.size < 32) fail(w, ro, `RCVR has ${sr.size} bytes, its header 32`, 'receiver-size', '11a');
    const R = u32(ro), E = u32(ro + 4), Sd = u32(ro + 8), rays = u32(ro + 12), scale = u32(ro + 16);
    if (R < 1) fail(w, ro, 'R is 0', 'receiver-size', '11a');
    if (Sd < 2 || Sd > 8) fail(w, ro + 8, `S ${Sd} is not 2..8`, 'receiver-size', '11a');
    for (let k = 0; k < 3; k++) if (meta.gridDims[k] * Sd > 1 << 20) fail(w, ro + 8, `grid_dims[${k}] x S exceeds 2^20`, 'receiver-size', '11a');
    if (rays < 1) fail(w, ro + 12, 'rays is 0', 'receiver-size', '11a');
    if (scale < 1 || scale > 1 << 24) fail(w, ro + 16, `scale ${scale} is not 1..2^24`, 'receiver-size', '11a');
    for (let k = 0; k < 3; k++) if (u32(ro + 20 + 4 * k) !== 0) fail(w, ro + 20 + 4 * k, 'reserved field is not zero', 'receiver-size', '11a');
    if (sr.size < 32 + 2 * R + 2 * E) fail(w, ro, `RCVR has ${sr.size} bytes, R ${R} and E ${E} need ${32 + 2 * R + 2 * E} at least`, 'receiver-size', '11a');
    // the stream: unsigned LEB128 varints, minimal, at most 10 bytes (64 bits)
    const end = ro + sr.size;
    let at = ro + 32;
    const varint = (what, problem, big) => {
      const start = at;
      let v = big ? 0n : 0, mul = big ? 1n : 1;
      for (let n = 0; ; n++) {
        if (at >= end || n >= 10) fail(w, start, `${what} is cut off or longer than 10 bytes`, problem, '11a');
        const b = bytes[at++];
        if (n === 9 && b > 1) fail(w, start, `${what} runs past 64 bits`, problem, '11a');
        v += big ? BigInt(b & 0x7f) * mul : (b & 0x7f) * mul; // a Number past 2^53 is past every bound it meets
        mul *= big ? 128n : 128;
        if (b < 0x80) {
          if (n > 0 && b === 0) fail(w, start, `${what} is not a minimal varint`, problem, '11a');
          return [start, v];
        }
      }
    };
    const fine = meta.gridDims.map((d) => BigInt(d * Sd));
    const slots = 6n * fine[0] * fine[1] * fine[2];
    const slot = new BigUint64Array(R), first = new Uint32Array(R + 1);
    const rpatch = new Uint32Array(E), weight = new Float32Array(E);
    let e = 0;
    for (let r = 0; r < R; r++) {
      const [so, step] = varint(`receiver ${r}: its slot step`, 'receiver-slot', true);
      const from = r ? slot[r - 1] : 0n;
      if ((r > 0 && step === 0n) || step >= slots - from) fail(w, so, `receiver ${r}: slot step ${step} is 0 or past the fine grid's ${slots} slots`, 'receiver-slot', '11a');
      slot[r] = from + step;
      const [co, n] = varint(`receiver ${r}: its entry count`, 'receiver-entry', false);
      if (n > E - e) fail(w, co, `receiver ${r}: ${n} entries, past the ${E} of the head`, 'receiver-entry', '11a');
      first[r] = e;
      let codes = 0;
      for (let k = 0; k < n; k++, e++) {
        const [po, ps] = varint(`receiver ${r}: a patch step`, 'receiver-entry', false);
        const p = (k ? rpatch[e - 1] : 0) + ps;
        if ((k > 0 && ps === 0) || p >= N) fail(w, po, `receiver ${r}: patch ${p} is not < N and increasing`, 'receiver-entry', '11a');
        rpatch[e] = p;
        const [wo, code] = varint(`receiver ${r}: a weight code`, 'receiver-entry', false);
        if (code < 1 || code > scale) fail(w, wo, `receiver ${r}: weight code ${code} is not 1..${scale}`, 'receiver-entry', '11a');
        codes += code;
        weight[e] = code / scale; // stored as f32: f32(code / scale)
      }
      if (codes > scale) fail(w, co, `receiver ${r}: weights sum to ${codes} / ${scale}, over 1`, 'receiver-entry', '11a');
    }
    first[R] = e;
    if (at !== end) fail(w, at, `the last receiver ends ${end - at} bytes before the payload`, 'receiver-size', '11a');
    if (e !== E) fail(w, ro + 4, `the receivers have ${e} entries, the head says ${E}`, 'receiver-entry', '11a');
    receivers = { count: R, entries: E, subdiv: Sd, rays, scale, slot, first, patch: rpatch, weight };
  }

  const luts = [];
  for (let c = 0; c < C; c++) luts.push(logcodeTable(meta.channels[c].vmax, meta.channels[c].logRange));
  return {
    name, bytes, version, sections, meta, paddedSize: Mp, tiles, tileList,
    patches: { count: N, voxel, axis: axisArr, flags: flagsArr, part, albedo, emission, point, area },
    perm, inverse, sparse, emitter, receivers, provenance, stats, luts,
  };
}

// ---- decoding entries (SPEC 9.4) --------------------------------------------------------

const f32r = Math.fround;

/** The codes (r, g, b) of texel (row, col) of the dense image under rule (default: the file's). */
export function denseCodes(asset, row, col, rule = asset.meta.bc1Decoder, out = new Uint8Array(48)) {
  const ts = asset.meta.tileSize, tx = Math.floor(col / ts), ty = Math.floor(row / ts);
  const t = asset.tileList[ty * asset.tiles + tx];
  if (!t) return null;
  const x = col - tx * ts, y = row - ty * ts;
  bc1DecodeBlock(t.blocks, 8 * ((y >> 2) * (t.w / 4) + (x >> 2)), rule, out);
  const q = 4 * (y & 3) + (x & 3);
  return [out[3 * q], out[3 * q + 1], out[3 * q + 2]];
}

export function decodeDense(asset, row, col, ch, rule) {
  const q = denseCodes(asset, row, col, rule);
  if (!q) return 0;
  return asset.luts[ch][asset.meta.channelCount === 1 ? q[1] : q[ch]];
}

export function decodeSparse(asset, row, col, ch) {
  const s = asset.sparse;
  if (!s) return 0;
  let lo = s.rowStart[row], hi = s.rowStart[row + 1];
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (s.col[mid] < col) lo = mid + 1; else hi = mid;
  }
  return lo < s.rowStart[row + 1] && s.col[lo] === col ? s.value[lo * asset.meta.channelCount + ch] : 0;
}

/** value(r, c, ch) = dense + sparse in binary32 (storage order; T[perm[r]][perm[c]]). */
export function decodeEntry(asset, row, col, ch) {
  return f32r(decodeDense(asset, row, col, ch) + decodeSparse(asset, row, col, ch));
}

/** Every entry, Float32Array(M * M * C), index (r * M + c) * C + ch: the whole dense image decoded once. */
export function decodeAll(asset) {
  const { matrixSize: M, channelCount: C, tileSize: ts } = asset.meta;
  const out = new Float32Array(M * M * C);
  const rgb = new Uint8Array(48);
  for (const t of asset.tileList) {
    if (!t) continue;
    const bw = t.w / 4;
    for (let by = 0; by < t.h / 4; by++)
      for (let bx = 0; bx < bw; bx++) {
        bc1DecodeBlock(t.blocks, 8 * (by * bw + bx), asset.meta.bc1Decoder, rgb);
        for (let q = 0; q < 16; q++) {
          const c = t.tx * ts + 4 * bx + (q & 3), r = t.ty * ts + 4 * by + (q >> 2);
          if (r >= M || c >= M) continue;
          for (let ch = 0; ch < C; ch++) out[(r * M + c) * C + ch] = asset.luts[ch][C === 1 ? rgb[3 * q + 1] : rgb[3 * q + ch]];
        }
      }
  }
  const s = asset.sparse;
  if (s)
    for (let r = 0; r < M; r++)
      for (let k = s.rowStart[r]; k < s.rowStart[r + 1]; k++)
        for (let ch = 0; ch < C; ch++) {
          const i = (r * M + s.col[k]) * C + ch;
          out[i] = f32r(out[i] + s.value[k * C + ch]);
        }
  return out;
}
