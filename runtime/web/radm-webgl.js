// radm-webgl.js: the per-frame transfer on the GPU in WebGL 2, the browser's counterpart of
// the C GL runtime (runtime/src/runtime_gl.c, radm/runtime_gl.h), with the same passes and the
// same care about the driver's BC1 rule:
//
//   (1) gather the direct light into storage order (the permutation), (2) the matrix: per
//   storage row, P fragments (P = tile_size / 16, 1..16) each summing 1/P of the columns of
//   every present tile of its tile row (texelFetch on the BC1 texture, code = round(v * 255),
//   the log decode through a 256-entry table), (3) per patch: the P partial sums, the sparse
//   row, the feed (B = E + D + T D, or D + T D) and the scatter back to patch order, with the
//   indirect irradiance beside it, (4) the irradiance volume: per z slice, six RGBA16F 3-D
//   textures (a texel per voxel face direction, or per receiver cell with RCVR) that
//   RADM_INDIRECT_GLSL (the installed radm_indirect.glsl, the same text) samples.
//
// BC1 tiles go up through WEBGL_compressed_texture_s3tc straight from the file's bytes. At
// create a 64-block probe texture is decoded by the browser's texture unit and compared with the
// four rules of SPEC 9.2; when the browser's rule is not the file's (or none of the four), the
// tiles go up as raw blocks (RG32UI, one texel per 8-byte block) and the matrix pass decodes them
// by the file's rule in the shader, so the frame is the file's values on every GPU.
// WebGL 2 has no buffer textures: the per-patch and sparse arrays are 2-D textures DW texels
// wide, element i at (i % DW, i / DW).
//
//   const rt = new RadmWebGL(gl, asset);       // gl: a WebGL2RenderingContext; throws on failure
//   rt.setDirect(direct);                       // Float32Array(N * 3), patch order (SPEC 13's D)
//   rt.solve();                                 // the four passes
//   rt.readRadiosity();                         // Float32Array(N * 3): B (tests and tools)
//   rt.volumeTextures, rt.volumeOrigin, rt.volumeExtent   // what RADM_INDIRECT_GLSL samples
//
// GL state: solve() and the constructor change bindings (framebuffer, program, vertex array,
// textures on units 0..15, viewport, blend, draw buffers); a three.js renderer sharing the
// context must be told (renderer.resetState(), as GLTFRadmPlugin does).

import { bc1DecodeBlock, FEED_DIRECT, PATCH_IN_MATRIX } from './radm-reader.js';

const SLOTS = 14; // tiles per draw of the matrix pass (units 2..15), as the C runtime
const OUT_WIDTH_MAX = 1024;
const PROBE_BLOCKS = 64, PROBE_W = 32;
const VOLUME_MAX_CELLS = 2 ** 26; // RADM_VOLUME_MAX_VOXELS
export const DXT1 = 0x83f0; // COMPRESSED_RGB_S3TC_DXT1_EXT

// radm_indirect.glsl (runtime/include/radm/radm_indirect.glsl) without its comments: the text
// the C GL runtime and `radm render --backend gl` compile. tests/web checks it is the same code.
export const RADM_INDIRECT_GLSL = `uniform sampler3D radm_volume_px; // faces facing +x
uniform sampler3D radm_volume_nx; // -x
uniform sampler3D radm_volume_py; // +y
uniform sampler3D radm_volume_ny; // -y
uniform sampler3D radm_volume_pz; // +z
uniform sampler3D radm_volume_nz; // -z
uniform vec3 radm_volume_origin;  // the voxel grid's corner, metres
uniform vec3 radm_volume_extent;  // the grid's size, metres (dims * voxel size)

vec3 radm_indirect(vec3 world_position, vec3 world_normal)
{
    vec3 uvw = (world_position - radm_volume_origin) / radm_volume_extent;
    float len2 = dot(world_normal, world_normal);
    if (len2 <= 0.0) return vec3(0.0);
    vec3 n = world_normal / sqrt(len2);
    vec3 w = n * n;
    vec4 sx = n.x < 0.0 ? texture(radm_volume_nx, uvw) : texture(radm_volume_px, uvw);
    vec4 sy = n.y < 0.0 ? texture(radm_volume_ny, uvw) : texture(radm_volume_py, uvw);
    vec4 sz = n.z < 0.0 ? texture(radm_volume_nz, uvw) : texture(radm_volume_pz, uvw);
    vec3 acc = vec3(0.0);
    float ws = 0.0;
    const float cmin = 1.0 / 64.0;
    if (w.x > 0.0 && sx.a >= cmin) { acc += w.x * sx.rgb / sx.a; ws += w.x; }
    if (w.y > 0.0 && sy.a >= cmin) { acc += w.y * sy.rgb / sy.a; ws += w.y; }
    if (w.z > 0.0 && sz.a >= cmin) { acc += w.z * sz.rgb / sz.a; ws += w.z; }
    return ws > 0.0 ? acc / ws : vec3(0.0);
}
`;
export const VOLUME_UNIFORMS = ['radm_volume_px', 'radm_volume_nx', 'radm_volume_py', 'radm_volume_ny',
                                'radm_volume_pz', 'radm_volume_nz'];

const HEAD = `#version 300 es
precision highp float;
precision highp int;
precision highp sampler2D;
precision highp isampler2D;
precision highp usampler2D;
`;

const VS = `#version 300 es
void main() {
    vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
    gl_Position = vec4(p, 0.0, 1.0);
}
`;

const AT = `ivec2 at(int i) { return ivec2(i % DW, i / DW); }
`;

const FS_GATHER = `uniform sampler2D u_direct;
uniform isampler2D u_perm;
uniform int u_m;
uniform int u_ts;
layout(location = 0) out vec4 o;
void main() {
    ivec2 f = ivec2(gl_FragCoord.xy);
    int s = f.y * u_ts + f.x;
    vec3 d = vec3(0.0);
    if (s < u_m) d = texelFetch(u_direct, at(texelFetch(u_perm, at(s), 0).r), 0).rgb;
    o = vec4(d, 0.0);
}
`;

const FS_DENSE = `uniform sampler2D u_x;
uniform sampler2D u_lut;
uniform int u_count;
uniform int u_w[14];
uniform int u_tx[14];
uniform int u_parts;
uniform int u_y0;
layout(location = 0) out vec4 o;
vec3 decode_q(ivec3 q) {
#ifdef RADM_GREY
    return vec3(texelFetch(u_lut, ivec2(q.g, 0), 0).r);
#else
    return vec3(texelFetch(u_lut, ivec2(q.r, 0), 0).r, texelFetch(u_lut, ivec2(q.g, 0), 0).g,
                texelFetch(u_lut, ivec2(q.b, 0), 0).b);
#endif
}
#ifdef RADM_SHADER_BC1
int tdiv(int a, int b) { return a >= 0 ? a / b : -((-a) / b); }
int nv_green(int e0, int e1, int wt) { int d = e1 - e0; return (256 * e0 + tdiv(d, 4) + 128 + d * wt) / 256; }
ivec3 raw565(uint c) { return ivec3(int((c >> 11) & 31u), int((c >> 5) & 63u), int(c & 31u)); }
ivec3 expand(ivec3 v) { return ivec3((v.r << 3) | (v.r >> 2), (v.g << 2) | (v.g >> 4), (v.b << 3) | (v.b >> 2)); }
ivec3 bc1_texel(uvec2 blk, int t) {
    uint c0 = blk.x & 0xFFFFu, c1 = blk.x >> 16, s = (blk.y >> uint(2 * t)) & 3u;
    ivec3 v0 = raw565(c0), v1 = raw565(c1), e0 = expand(v0), e1 = expand(v1);
    if (s == 0u) return e0;
    if (s == 1u) return e1;
    bool four = c0 > c1;
    if (!four && s == 3u) return ivec3(0);
    bool two = s == 2u;
    ivec3 r;
    for (int k = 0; k < 3; k++) {
        int a = e0[k], b = e1[k];
#if RADM_RULE == 1
        r[k] = four ? (two ? (2 * a + b + 1) / 3 : (a + 2 * b + 1) / 3) : (a + b + 1) / 2;
#elif RADM_RULE == 2
        if (k == 1) r[k] = four ? (two ? nv_green(a, b, 80) : nv_green(b, a, 80)) : nv_green(a, b, 128);
        else r[k] = four ? (two ? ((2 * v0[k] + v1[k]) * 22) / 8 : ((v0[k] + 2 * v1[k]) * 22) / 8)
                         : ((v0[k] + v1[k]) * 33) / 8;
#elif RADM_RULE == 3
        r[k] = four ? (two ? (43 * a + 21 * b + 32) >> 6 : (21 * a + 43 * b + 32) >> 6) : (a + b + 1) >> 1;
#else
        r[k] = four ? (two ? (171 * a + 85 * b) >> 8 : (86 * a + 170 * b) >> 8) : (a + b + 1) >> 1;
#endif
    }
    return r;
}
vec3 tile_sum(usampler2D t, int w, int tx, int row) {
    vec3 acc = vec3(0.0);
    int part = int(gl_FragCoord.y) - u_y0;
    int c1 = (part + 1) * w / u_parts;
    for (int c = part * w / u_parts; c < c1; c++) {
        uvec2 blk = texelFetch(t, ivec2(c >> 2, row >> 2), 0).rg;
        acc += decode_q(bc1_texel(blk, (row & 3) * 4 + (c & 3))) * texelFetch(u_x, ivec2(c, tx), 0).rgb;
    }
    return acc;
}
#define TILE_SAMPLER usampler2D
#else
vec3 tile_sum(sampler2D t, int w, int tx, int row) {
    vec3 acc = vec3(0.0);
    int part = int(gl_FragCoord.y) - u_y0;
    int c1 = (part + 1) * w / u_parts;
    for (int c = part * w / u_parts; c < c1; c++)
        acc += decode_q(ivec3(texelFetch(t, ivec2(c, row), 0).rgb * 255.0 + 0.5)) *
               texelFetch(u_x, ivec2(c, tx), 0).rgb;
    return acc;
}
#define TILE_SAMPLER sampler2D
#endif
`;

const FS_FINAL = `uniform sampler2D u_direct;
uniform isampler2D u_inverse;
uniform sampler2D u_emission;
uniform sampler2D u_albedo;
uniform isampler2D u_row_start;
uniform isampler2D u_col;
uniform sampler2D u_val;
uniform sampler2D u_acc;
uniform sampler2D u_x;
uniform int u_n;
uniform int u_w;
uniform int u_ts;
uniform int u_feed_direct;
uniform int u_irradiance;
uniform int u_has_sparse;
uniform int u_channels;
uniform int u_parts;
layout(location = 0) out vec4 o;
layout(location = 1) out vec4 o_irr;
void main() {
    ivec2 f = ivec2(gl_FragCoord.xy);
    int p = f.y * u_w + f.x;
    o_irr = vec4(0.0);
    if (p >= u_n) { o = vec4(0.0); return; }
    vec3 b = texelFetch(u_direct, at(p), 0).rgb;
    if (u_feed_direct != 0) b += texelFetch(u_emission, at(p), 0).rgb;
    int s = texelFetch(u_inverse, at(p), 0).r;
    if (s >= 0) {
        vec3 acc = vec3(0.0);
        for (int q = 0; q < u_parts; q++)
            acc += texelFetch(u_acc, ivec2(s % u_ts, (s / u_ts) * u_parts + q), 0).rgb;
        if (u_has_sparse != 0) {
            int k1 = texelFetch(u_row_start, at(s + 1), 0).r;
            for (int k = texelFetch(u_row_start, at(s), 0).r; k < k1; k++) {
                int col = texelFetch(u_col, at(k), 0).r;
                vec3 v = u_channels == 3 ? vec3(texelFetch(u_val, at(3 * k), 0).r,
                    texelFetch(u_val, at(3 * k + 1), 0).r, texelFetch(u_val, at(3 * k + 2), 0).r)
                    : vec3(texelFetch(u_val, at(k), 0).r);
                acc += v * texelFetch(u_x, ivec2(col % u_ts, col / u_ts), 0).rgb;
            }
        }
        vec3 al = texelFetch(u_albedo, at(p), 0).rgb;
        b += u_irradiance != 0 ? al * acc : acc;
        vec3 q = acc / max(al, vec3(1e-4));
        o_irr = vec4(u_irradiance != 0 ? acc : q * vec3(greaterThan(al, vec3(1e-4))), 1.0);
    }
    o = vec4(b, 1.0);
}
`;

// Three of the six face directions per draw (WebGL 2 promises 4 draw buffers, not 6).
const FS_VOLUME = `uniform isampler2D u_faces;
uniform isampler2D u_list;
uniform sampler2D u_weight;
uniform sampler2D u_irr;
uniform sampler2D u_direct;
uniform sampler2D u_albedo;
uniform int u_gather;
uniform int u_w;
uniform int u_z;
uniform int u_axis0;
uniform ivec3 u_dims;
layout(location = 0) out vec4 o0;
layout(location = 1) out vec4 o1;
layout(location = 2) out vec4 o2;
vec4 face(int lin, int axis) {
    ivec2 r = texelFetch(u_faces, at(lin * 6 + axis), 0).rg;
    vec3 s = vec3(0.0);
    for (int i = 0; i < r.y; i++) {
        int p = texelFetch(u_list, at(r.x + i), 0).r;
        vec3 v = texelFetch(u_irr, ivec2(p % u_w, p / u_w), 0).rgb;
        if (u_gather != 0) v = texelFetch(u_direct, at(p), 0).rgb + texelFetch(u_albedo, at(p), 0).rgb * v;
        s += texelFetch(u_weight, at(r.x + i), 0).r * v;
    }
    return r.y > 0 ? vec4(s, 1.0) : vec4(0.0);
}
void main() {
    ivec2 f = ivec2(gl_FragCoord.xy);
    int lin = f.x + u_dims.x * (f.y + u_dims.y * u_z);
    o0 = face(lin, u_axis0); o1 = face(lin, u_axis0 + 1); o2 = face(lin, u_axis0 + 2);
}
`;

const FS_PROBE = `uniform sampler2D u_t;
layout(location = 0) out vec4 o;
void main() {
    o = vec4(floor(texelFetch(u_t, ivec2(gl_FragCoord.xy), 0).rgb * 255.0 + 0.5), 1.0);
}
`;

// The probe's 64 blocks: radm_gl's (runtime_gl.c probe_blocks), the same generator and fixes.
export function probeBlocks() {
  const blocks = new Uint8Array(PROBE_BLOCKS * 8);
  let s = 0x2545f491;
  for (let b = 0; b < PROBE_BLOCKS; b++) {
    for (let k = 0; k < 8; k++) {
      s = (Math.imul(s, 1664525) + 1013904223) >>> 0;
      blocks[8 * b + k] = s >>> 24;
    }
    let c0 = blocks[8 * b] | (blocks[8 * b + 1] << 8), c1 = blocks[8 * b + 2] | (blocks[8 * b + 3] << 8);
    if (b % 2 === 0 && c0 < c1) [c0, c1] = [c1, c0];
    if (b % 2 === 1 && c0 > c1) [c0, c1] = [c1, c0];
    if (b === 0) { c0 = 0xffff; c1 = 0; }
    if (b === 1) { c0 = 0; c1 = 0xffff; }
    if (b === 2) c1 = c0;
    blocks[8 * b] = c0 & 255; blocks[8 * b + 1] = c0 >> 8; blocks[8 * b + 2] = c1 & 255; blocks[8 * b + 3] = c1 >> 8;
  }
  return blocks;
}

// ---- the volume's face lists (runtime/src/volume_faces.c, the same lists) -------------------

function facesRing(s, dims, own) {
  const step = [[-1, 0], [1, 0], [0, -1], [0, 1]];
  const axis = s % 6, d = axis >> 1, u = (d + 1) % 3, w = (d + 2) % 3;
  const lin = (s - axis) / 6;
  const v = [lin % dims[0], Math.floor(lin / dims[0]) % dims[1], Math.floor(lin / dims[0] / dims[1])];
  const out = [];
  let sides = 0;
  for (let q = 0; q < 4; q++) {
    const c = v.slice();
    c[u] += step[q][0];
    c[w] += step[q][1];
    if (c[u] < 0 || c[w] < 0 || c[u] >= dims[u] || c[w] >= dims[w]) continue;
    const t = (c[0] + dims[0] * (c[1] + dims[1] * c[2])) * 6 + axis;
    if (own[t]) { out.push(t); sides |= 1 << q; }
  }
  if ((sides & 3) === 3 || (sides & 12) === 12) return [];
  return out;
}

/** The volume's cells and per face-direction slot the patches and weights it sums. */
export function buildFaces(asset) {
  const m = asset.meta, P = asset.patches, R = asset.receivers;
  if (R) {
    // the receivers' lists and their ring, written out (radm_faces_with_ring_): an empty slot
    // next to receivers of its direction takes their mean
    const dims = m.gridDims.map((d) => d * R.subdiv), all = dims[0] * dims[1] * dims[2] * 6;
    const own = new Uint32Array(all);
    for (let r = 0; r < R.count; r++) own[Number(R.slot[r])] = r + 1;
    const slot = [], first = [], patch = [], weight = [];
    for (let s = 0; s < all; s++) {
      let src = own[s] ? [s] : facesRing(s, dims, own);
      if (src.length === 0) continue;
      slot.push(s);
      first.push(patch.length);
      for (const t of src) {
        const r = own[t] - 1;
        for (let k = R.first[r]; k < R.first[r + 1]; k++) {
          patch.push(R.patch[k]);
          weight.push(own[s] ? R.weight[k] : Math.fround(R.weight[k] / src.length));
        }
      }
    }
    first.push(patch.length);
    return { dims, cell: m.voxelSize / R.subdiv, gather: true, slot: Float64Array.from(slot),
             first: Uint32Array.from(first), patch: Uint32Array.from(patch), weight: Float32Array.from(weight) };
  }
  const dims = m.gridDims;
  const slotsAll = dims[0] * dims[1] * dims[2] * 6;
  const own = new Uint32Array(slotsAll), ownCount = new Uint32Array(slotsAll), area = new Float32Array(slotsAll);
  for (let p = 0; p < P.count; p++) {
    if (!(P.flags[p] & PATCH_IN_MATRIX)) continue;
    const s = (P.voxel[3 * p] + dims[0] * (P.voxel[3 * p + 1] + dims[1] * P.voxel[3 * p + 2])) * 6 + P.axis[p];
    if (!own[s]) own[s] = p + 1;
    ownCount[s]++;
    area[s] = Math.fround(area[s] + P.area[p]);
  }
  const slot = [], first = [], patch = [], weight = [];
  for (let s = 0; s < slotsAll; s++) {
    let src = [s];
    if (!own[s] && (src = facesRing(s, dims, own)).length === 0) continue;
    slot.push(s);
    first.push(patch.length);
    for (const t of src)
      for (let j = 0; j < ownCount[t]; j++) {
        const p = own[t] - 1 + j;
        patch.push(p);
        weight.push(Math.fround(Math.fround(P.area[p] / area[t]) / src.length));
      }
  }
  first.push(patch.length);
  return { dims: dims.slice(), cell: m.voxelSize, gather: false, slot: Float64Array.from(slot),
           first: Uint32Array.from(first), patch: Uint32Array.from(patch), weight: Float32Array.from(weight) };
}

// ---- the runtime -----------------------------------------------------------------------------

export class RadmWebGL {
  /**
   * gl: WebGL2RenderingContext. asset: parseRadm's. options.volume (default true): build the
   * irradiance volume. Throws an Error naming what the browser lacks.
   */
  constructor(gl, asset, options = {}) {
    if (!gl || typeof gl.texImage3D !== 'function') throw new Error('radm: WebGL 2 is needed (no WebGL2RenderingContext)');
    this.gl = gl;
    this.asset = asset;
    const m = asset.meta;
    this.n = m.patchCount; this.m = m.matrixSize; this.mp = asset.paddedSize; this.ts = m.tileSize;
    this.tiles = asset.tiles; this.channels = m.channelCount;
    this.feedDirect = m.feed === FEED_DIRECT ? 1 : 0;
    this.irradianceForm = m.transfer === 1 ? 1 : 0;
    this.fileRule = m.bc1Decoder;
    this.parts = Math.min(16, Math.max(1, Math.floor(this.ts / 16)));
    this.outW = Math.min(this.n, OUT_WIDTH_MAX);
    this.outH = Math.ceil(this.n / this.outW);
    this.s3tc = gl.getExtension('WEBGL_compressed_texture_s3tc');
    if (!this.s3tc) throw new Error('radm: this browser has no WEBGL_compressed_texture_s3tc (BC1 textures)');
    if (!gl.getExtension('EXT_color_buffer_float')) throw new Error('radm: this browser has no EXT_color_buffer_float (float render targets)');
    const maxTex = gl.getParameter(gl.MAX_TEXTURE_SIZE);
    if (this.ts > maxTex) throw new Error(`radm: tile_size ${this.ts} exceeds this browser's MAX_TEXTURE_SIZE ${maxTex}`);
    if (gl.getParameter(gl.MAX_TEXTURE_IMAGE_UNITS) < 16) throw new Error('radm: fewer than 16 texture units');
    this.dw = Math.min(4096, maxTex);
    this.textures = [];
    this.framebuffers = [];
    this.programs = [];
    this.vao = gl.createVertexArray();
    gl.bindVertexArray(this.vao);
    gl.pixelStorei(gl.UNPACK_ALIGNMENT, 4);
    gl.bindBuffer(gl.PIXEL_UNPACK_BUFFER, null);
    gl.bindBuffer(gl.PIXEL_PACK_BUFFER, null);
    this.probeRule();
    this.uploadTiles();
    this.uploadTables();
    this.makeTargets();
    this.buildPrograms();
    this.volumeOk = false;
    if (options.volume !== false) this.uploadVolume();
    this.directSet = false;
    this.checkError('create');
  }

  // ---- helpers
  checkError(where) {
    const e = this.gl.getError();
    if (e !== this.gl.NO_ERROR) throw new Error(`radm: WebGL error 0x${e.toString(16)} in ${where}`);
  }
  texture2D(internal, format, type, w, h, data, filter) {
    const gl = this.gl, t = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, t);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, filter || gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, filter || gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAX_LEVEL, 0);
    gl.texImage2D(gl.TEXTURE_2D, 0, internal, w, h, 0, format, type, data || null);
    this.textures.push(t);
    return t;
  }
  floatTarget(w, h) { const gl = this.gl; return this.texture2D(gl.RGBA32F, gl.RGBA, gl.FLOAT, w, h, null); }
  // An array of count elements of `comps` components as a DW-wide 2-D texture.
  dataTexture(kind, comps, src, count) {
    const gl = this.gl, w = this.dw, h = Math.max(1, Math.ceil(count / w));
    const Arr = kind === 'f' ? Float32Array : Int32Array;
    const data = new Arr(w * h * comps);
    if (src) data.set(src instanceof Arr ? src : new Arr(src.buffer, src.byteOffset, src.length));
    const fmt = kind === 'f'
      ? [[gl.R32F, gl.RED], [gl.RG32F, gl.RG], null, [gl.RGBA32F, gl.RGBA]][comps - 1]
      : [[gl.R32I, gl.RED_INTEGER], [gl.RG32I, gl.RG_INTEGER], null, [gl.RGBA32I, gl.RGBA_INTEGER]][comps - 1];
    return this.texture2D(fmt[0], fmt[1], kind === 'f' ? gl.FLOAT : gl.INT, w, h, data);
  }
  framebuffer(tex) {
    const gl = this.gl, f = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, f);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, tex, 0);
    this.framebuffers.push(f);
    return f;
  }
  program(fs, what, defines = '') {
    const gl = this.gl;
    const compile = (type, src) => {
      const s = gl.createShader(type);
      gl.shaderSource(s, src);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS))
        throw new Error(`radm: the ${what} shader does not compile: ${gl.getShaderInfoLog(s)}`);
      return s;
    };
    const p = gl.createProgram();
    const vs = compile(gl.VERTEX_SHADER, VS), f = compile(gl.FRAGMENT_SHADER, HEAD + `#define DW ${this.dw}\n` + defines + AT + fs);
    gl.attachShader(p, vs);
    gl.attachShader(p, f);
    gl.linkProgram(p);
    gl.deleteShader(vs);
    gl.deleteShader(f);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(`radm: the ${what} program does not link: ${gl.getProgramInfoLog(p)}`);
    this.programs.push(p);
    p.loc = {};
    return p;
  }
  uniform(p, name) {
    if (!(name in p.loc)) p.loc[name] = this.gl.getUniformLocation(p, name);
    return p.loc[name];
  }
  bind(unit, target, tex) {
    const gl = this.gl;
    gl.activeTexture(gl.TEXTURE0 + unit);
    gl.bindTexture(target, tex);
  }
  draw() { this.gl.drawArrays(this.gl.TRIANGLES, 0, 3); }

  // ---- create
  probeRule() {
    const gl = this.gl;
    const blocks = probeBlocks();
    const tex = gl.createTexture();
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, tex);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAX_LEVEL, 0);
    gl.compressedTexImage2D(gl.TEXTURE_2D, 0, DXT1, PROBE_W, PROBE_W, 0, blocks);
    const target = this.floatTarget(PROBE_W, PROBE_W), fbo = this.framebuffer(target);
    const prog = this.program(FS_PROBE, 'BC1 probe');
    gl.viewport(0, 0, PROBE_W, PROBE_W);
    gl.useProgram(prog);
    gl.uniform1i(this.uniform(prog, 'u_t'), 0);
    this.bind(0, gl.TEXTURE_2D, tex);
    this.draw();
    const texels = new Float32Array(PROBE_W * PROBE_W * 4);
    gl.readPixels(0, 0, PROBE_W, PROBE_W, gl.RGBA, gl.FLOAT, texels);
    this.checkError('BC1 probe');
    this.probeMismatch = [0, 0, 0, 0, 0];
    const rgb = new Uint8Array(48);
    for (let rule = 1; rule <= 4; rule++) {
      let bad = 0;
      for (let b = 0; b < PROBE_BLOCKS; b++) {
        bc1DecodeBlock(blocks, 8 * b, rule, rgb);
        const bx = b % (PROBE_W / 4), by = Math.floor(b / (PROBE_W / 4));
        for (let t = 0; t < 16; t++) {
          const i = ((by * 4 + (t >> 2)) * PROBE_W + bx * 4 + (t & 3)) * 4;
          for (let c = 0; c < 3; c++) if (texels[i + c] !== rgb[3 * t + c]) bad++;
        }
      }
      this.probeMismatch[rule] = bad;
    }
    this.probeValues = PROBE_BLOCKS * 48;
    this.driverRule = 0;
    if (this.probeMismatch[this.fileRule] === 0) this.driverRule = this.fileRule;
    for (let r = 1; r <= 4 && !this.driverRule; r++) if (this.probeMismatch[r] === 0) this.driverRule = r;
    this.decodesInShader = this.driverRule !== this.fileRule;
    gl.deleteTexture(tex);
  }

  uploadTiles() {
    const gl = this.gl, a = this.asset;
    this.rowTiles = [];
    this.denseBytes = 0;
    for (let ty = 0; ty < this.tiles; ty++) {
      const row = [];
      for (let tx = 0; tx < this.tiles; tx++) {
        const t = a.tileList[ty * this.tiles + tx];
        if (!t) continue;
        const tex = gl.createTexture();
        gl.activeTexture(gl.TEXTURE0);
        gl.bindTexture(gl.TEXTURE_2D, tex);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAX_LEVEL, 0);
        if (this.decodesInShader) {
          const words = new Uint32Array(t.blocks.buffer, t.blocks.byteOffset, t.size / 4);
          gl.texImage2D(gl.TEXTURE_2D, 0, gl.RG32UI, t.w / 4, t.h / 4, 0, gl.RG_INTEGER, gl.UNSIGNED_INT, words);
        } else {
          gl.compressedTexImage2D(gl.TEXTURE_2D, 0, DXT1, t.w, t.h, 0, t.blocks);
        }
        this.checkError(`tile (${tx}, ${ty}) upload`);
        this.textures.push(tex);
        this.denseBytes += t.size;
        row.push({ texture: tex, tx, width: t.w });
      }
      this.rowTiles.push(row);
    }
    this.needsBlend = this.rowTiles.some((r) => r.length > SLOTS);
    if (this.needsBlend && !gl.getExtension('EXT_float_blend'))
      throw new Error(`radm: a tile row has more than ${SLOTS} tiles and this browser has no EXT_float_blend to sum them`);
  }

  uploadTables() {
    const gl = this.gl, a = this.asset, n = this.n;
    const lut = new Float32Array(256 * 4);
    for (let q = 0; q < 256; q++)
      for (let c = 0; c < 3; c++) lut[4 * q + c] = a.luts[this.channels === 3 ? c : 0][q];
    this.texLut = this.texture2D(gl.RGBA32F, gl.RGBA, gl.FLOAT, 256, 1, lut);
    const emission = new Float32Array(4 * n), albedo = new Float32Array(4 * n);
    for (let p = 0; p < n; p++)
      for (let c = 0; c < 3; c++) {
        emission[4 * p + c] = a.patches.emission[3 * p + c];
        albedo[4 * p + c] = a.patches.albedo[3 * p + c];
      }
    this.texPerm = this.dataTexture('i', 1, a.perm, this.m);
    this.texInverse = this.dataTexture('i', 1, a.inverse, n);
    this.texEmission = this.dataTexture('f', 4, emission, n);
    this.texAlbedo = this.dataTexture('f', 4, albedo, n);
    this.directData = new Float32Array(this.dw * Math.max(1, Math.ceil(n / this.dw)) * 4);
    this.texDirect = this.dataTexture('f', 4, null, n);
    const s = a.sparse;
    this.hasSparse = s ? 1 : 0;
    this.texRowStart = this.dataTexture('i', 1, s ? s.rowStart : null, s ? this.m + 1 : 1);
    this.texCol = this.dataTexture('i', 1, s ? s.col : null, s ? s.nnz : 1);
    this.texVal = this.dataTexture('f', 1, s ? s.value : null, s ? s.nnz * this.channels : 1);
  }

  makeTargets() {
    const gl = this.gl, rows = this.tiles || 1;
    this.texX = this.floatTarget(this.ts, rows);
    this.texAcc = this.floatTarget(this.ts, this.tiles ? this.tiles * this.parts : 1);
    this.texOut = this.floatTarget(this.outW, this.outH);
    this.texIrr = this.floatTarget(this.outW, this.outH);
    this.fboX = this.framebuffer(this.texX);
    this.fboAcc = this.framebuffer(this.texAcc);
    this.fboOut = this.framebuffer(this.texOut);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT1, gl.TEXTURE_2D, this.texIrr, 0);
    if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) !== gl.FRAMEBUFFER_COMPLETE)
      throw new Error('radm: an RGBA32F texture is not a complete render target in this browser');
  }

  buildPrograms() {
    const gl = this.gl;
    this.progGather = this.program(FS_GATHER, 'gather');
    this.progFinal = this.program(FS_FINAL, 'final');
    let decls = '', calls = 'void main() {\n    int row = int(gl_FragCoord.x);\n    vec3 acc = vec3(0.0);\n';
    for (let s = 0; s < SLOTS; s++) {
      decls += `uniform TILE_SAMPLER u_tile${s};\n`;
      calls += `    if (u_count > ${s}) acc += tile_sum(u_tile${s}, u_w[${s}], u_tx[${s}], row);\n`;
    }
    calls += '    o = vec4(acc, 0.0);\n}\n';
    const defs = (this.channels === 1 ? '#define RADM_GREY 1\n' : '') +
                 (this.decodesInShader ? `#define RADM_SHADER_BC1 1\n#define RADM_RULE ${this.fileRule}\n` : '');
    this.progDense = this.program(FS_DENSE + decls + calls, 'matrix', defs);
    const set = (p, name, v) => gl.uniform1i(this.uniform(p, name), v);
    let p = this.progGather;
    gl.useProgram(p);
    set(p, 'u_direct', 0); set(p, 'u_perm', 1); set(p, 'u_m', this.m); set(p, 'u_ts', this.ts);
    p = this.progDense;
    gl.useProgram(p);
    set(p, 'u_x', 0); set(p, 'u_lut', 1); set(p, 'u_parts', this.parts);
    for (let s = 0; s < SLOTS; s++) set(p, `u_tile${s}`, 2 + s);
    p = this.progFinal;
    gl.useProgram(p);
    const units = ['u_direct', 'u_inverse', 'u_emission', 'u_row_start', 'u_col', 'u_val', 'u_acc', 'u_x', 'u_albedo'];
    units.forEach((u, i) => set(p, u, i));
    set(p, 'u_irradiance', this.irradianceForm); set(p, 'u_n', this.n); set(p, 'u_w', this.outW);
    set(p, 'u_ts', this.ts); set(p, 'u_feed_direct', this.feedDirect); set(p, 'u_has_sparse', this.hasSparse);
    set(p, 'u_channels', this.channels); set(p, 'u_parts', this.parts);
    gl.useProgram(null);
  }

  uploadVolume() {
    const gl = this.gl, m = this.asset.meta;
    const f = buildFaces(this.asset);
    const dims = f.dims, cells = dims[0] * dims[1] * dims[2];
    const max3d = gl.getParameter(gl.MAX_3D_TEXTURE_SIZE);
    if (cells > VOLUME_MAX_CELLS || dims.some((d) => d > max3d)) return; // no volume, as the C runtime
    const range = new Int32Array(cells * 6 * 2);
    for (let i = 0; i < f.slot.length; i++) {
      range[2 * f.slot[i]] = f.first[i];
      range[2 * f.slot[i] + 1] = f.first[i + 1] - f.first[i];
    }
    this.texFaces = this.dataTexture('i', 2, range, cells * 6);
    this.texList = this.dataTexture('i', 1, f.patch, Math.max(1, f.patch.length));
    this.texWeight = this.dataTexture('f', 1, f.weight, Math.max(1, f.weight.length));
    this.volumeTextures = [];
    for (let i = 0; i < 6; i++) {
      const t = gl.createTexture();
      gl.bindTexture(gl.TEXTURE_3D, t);
      gl.texParameteri(gl.TEXTURE_3D, gl.TEXTURE_MIN_FILTER, gl.LINEAR);
      gl.texParameteri(gl.TEXTURE_3D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
      gl.texParameteri(gl.TEXTURE_3D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
      gl.texParameteri(gl.TEXTURE_3D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
      gl.texParameteri(gl.TEXTURE_3D, gl.TEXTURE_WRAP_R, gl.CLAMP_TO_EDGE);
      gl.texParameteri(gl.TEXTURE_3D, gl.TEXTURE_MAX_LEVEL, 0);
      gl.texImage3D(gl.TEXTURE_3D, 0, gl.RGBA16F, dims[0], dims[1], dims[2], 0, gl.RGBA, gl.HALF_FLOAT, null);
      this.volumeTextures.push(t);
      this.textures.push(t);
    }
    gl.bindTexture(gl.TEXTURE_3D, null);
    this.fboVol = gl.createFramebuffer();
    this.framebuffers.push(this.fboVol);
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.fboVol);
    for (let i = 0; i < 3; i++) gl.framebufferTextureLayer(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0 + i, this.volumeTextures[i], 0, 0);
    if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) !== gl.FRAMEBUFFER_COMPLETE) return;
    const p = this.progVolume = this.program(FS_VOLUME, 'volume');
    gl.useProgram(p);
    ['u_faces', 'u_list', 'u_weight', 'u_irr', 'u_direct', 'u_albedo'].forEach((u, i) => gl.uniform1i(this.uniform(p, u), i));
    gl.uniform1i(this.uniform(p, 'u_gather'), f.gather ? 1 : 0);
    gl.uniform1i(this.uniform(p, 'u_w'), this.outW);
    gl.uniform3i(this.uniform(p, 'u_dims'), dims[0], dims[1], dims[2]);
    gl.useProgram(null);
    this.volumeDims = dims;
    this.volumeCell = f.cell;
    this.volumeGather = f.gather;
    this.volumeOrigin = m.gridOrigin.slice();
    this.volumeExtent = m.gridDims.map((d) => Math.fround(d * m.voxelSize));
    this.volumeOk = true;
  }

  // ---- frames
  /** direct: N * 3 floats (patch order). A value that is not finite is refused. */
  setDirect(direct) {
    const gl = this.gl, n = this.n;
    if (!direct || direct.length < 3 * n) throw new Error(`radm: setDirect needs ${3 * n} values (N x 3)`);
    const d = this.directData;
    for (let p = 0; p < n; p++)
      for (let c = 0; c < 3; c++) {
        const v = direct[3 * p + c];
        if (!Number.isFinite(v)) throw new Error(`radm: setDirect: patch ${p} channel ${'RGB'[c]} is not finite (${v})`);
        d[4 * p + c] = v;
      }
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, this.texDirect);
    gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, this.dw, d.length / 4 / this.dw, gl.RGBA, gl.FLOAT, d);
    this.directSet = true;
  }

  solve() {
    const gl = this.gl;
    if (!this.directSet) throw new Error('radm: solve before any setDirect');
    const T2 = gl.TEXTURE_2D;
    gl.bindVertexArray(this.vao);
    gl.disable(gl.BLEND); gl.disable(gl.DEPTH_TEST); gl.disable(gl.SCISSOR_TEST); gl.disable(gl.STENCIL_TEST);
    gl.disable(gl.CULL_FACE); gl.disable(gl.RASTERIZER_DISCARD); gl.colorMask(true, true, true, true);
    // (1) the direct light into storage order
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.fboX);
    gl.drawBuffers([gl.COLOR_ATTACHMENT0]);
    gl.viewport(0, 0, this.ts, this.tiles || 1);
    gl.useProgram(this.progGather);
    this.bind(0, T2, this.texDirect);
    this.bind(1, T2, this.texPerm);
    this.draw();
    this.checkError('solve (gather pass)');
    // (2) the matrix, per tile row
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.fboAcc);
    gl.drawBuffers([gl.COLOR_ATTACHMENT0]);
    gl.viewport(0, 0, this.ts, this.tiles ? this.tiles * this.parts : 1);
    gl.clearColor(0, 0, 0, 0);
    gl.clear(gl.COLOR_BUFFER_BIT);
    const p = this.progDense;
    gl.useProgram(p);
    this.bind(0, T2, this.texX);
    this.bind(1, T2, this.texLut);
    if (this.needsBlend) { gl.enable(gl.BLEND); gl.blendEquation(gl.FUNC_ADD); gl.blendFunc(gl.ONE, gl.ONE); }
    for (let ty = 0; ty < this.tiles; ty++) {
      const row = this.rowTiles[ty];
      const rows = (ty + 1) * this.ts <= this.mp ? this.ts : this.mp - ty * this.ts;
      gl.viewport(0, ty * this.parts, rows, this.parts);
      gl.uniform1i(this.uniform(p, 'u_y0'), ty * this.parts);
      for (let g = 0; g < row.length; g += SLOTS) {
        const count = Math.min(SLOTS, row.length - g);
        const w = new Int32Array(SLOTS), tx = new Int32Array(SLOTS);
        for (let s = 0; s < count; s++) {
          w[s] = row[g + s].width;
          tx[s] = row[g + s].tx;
          this.bind(2 + s, T2, row[g + s].texture);
        }
        // every sampler of the program is checked against its unit's texture, used or not: the
        // units past count must not keep another's (three.js's shadow maps, a float tile)
        for (let s = count; s < SLOTS; s++) this.bind(2 + s, T2, null);
        gl.uniform1i(this.uniform(p, 'u_count'), count);
        gl.uniform1iv(this.uniform(p, 'u_w'), w);
        gl.uniform1iv(this.uniform(p, 'u_tx'), tx);
        this.draw();
      }
    }
    gl.disable(gl.BLEND);
    this.checkError('solve (matrix pass)');
    // (3) sparse rows, the feed, back to patch order; the irradiance beside it
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.fboOut);
    gl.drawBuffers([gl.COLOR_ATTACHMENT0, gl.COLOR_ATTACHMENT1]);
    gl.viewport(0, 0, this.outW, this.outH);
    gl.useProgram(this.progFinal);
    [this.texDirect, this.texInverse, this.texEmission, this.texRowStart, this.texCol, this.texVal, this.texAcc,
     this.texX, this.texAlbedo].forEach((t, i) => this.bind(i, T2, t));
    this.draw();
    this.checkError('solve (final pass)');
    // (4) the irradiance volume, a z slice per pair of draws
    if (this.volumeOk) {
      gl.bindFramebuffer(gl.FRAMEBUFFER, this.fboVol);
      gl.viewport(0, 0, this.volumeDims[0], this.volumeDims[1]);
      gl.useProgram(this.progVolume);
      [this.texFaces, this.texList, this.texWeight, this.texIrr, this.texDirect, this.texAlbedo].forEach((t, i) => this.bind(i, T2, t));
      gl.drawBuffers([gl.COLOR_ATTACHMENT0, gl.COLOR_ATTACHMENT1, gl.COLOR_ATTACHMENT2]);
      const locZ = this.uniform(this.progVolume, 'u_z'), locA = this.uniform(this.progVolume, 'u_axis0');
      for (let z = 0; z < this.volumeDims[2]; z++)
        for (let half = 0; half < 2; half++) {
          for (let i = 0; i < 3; i++)
            gl.framebufferTextureLayer(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0 + i, this.volumeTextures[3 * half + i], 0, z);
          gl.uniform1i(locZ, z);
          gl.uniform1i(locA, 3 * half);
          this.draw();
        }
    }
    for (let u = 0; u < 2 + SLOTS; u++) this.bind(u, T2, null);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.useProgram(null);
    gl.bindVertexArray(null);
    this.checkError('solve (volume pass)');
    return this.texOut;
  }

  /** B per patch, Float32Array(N * 3), read back from the output texture (stalls the GPU). */
  readRadiosity() {
    const gl = this.gl;
    const px = new Float32Array(this.outW * this.outH * 4);
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, this.fboOut);
    gl.readBuffer(gl.COLOR_ATTACHMENT0);
    gl.pixelStorei(gl.PACK_ALIGNMENT, 4);
    gl.readPixels(0, 0, this.outW, this.outH, gl.RGBA, gl.FLOAT, px);
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
    this.checkError('readRadiosity');
    const out = new Float32Array(3 * this.n);
    for (let p = 0; p < this.n; p++) for (let c = 0; c < 3; c++) out[3 * p + c] = px[4 * p + c];
    return out;
  }

  dispose() {
    const gl = this.gl;
    for (const t of this.textures) gl.deleteTexture(t);
    for (const f of this.framebuffers) gl.deleteFramebuffer(f);
    for (const p of this.programs) gl.deleteProgram(p);
    gl.deleteVertexArray(this.vao);
    this.textures = []; this.framebuffers = []; this.programs = [];
    this.volumeOk = false;
  }
}
