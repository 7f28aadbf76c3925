// radm-direct.js: the per-patch direct light D of a point light, for a page that moves one
// (the C helper radm_direct_compute, radm/runtime.h, for KHR_lights_punctual point lights): each
// patch is lit at its point lifted 1e-3 voxel off its face, with cos / d^2 and the light's
// colour x intensity (candela), and a shadow ray that marches the voxel grid from just in front
// of the face to the light's voxel (not included) through the voxels that hold patches (the
// opaque volume's surface), as the C helper's march does. Under feed direct, emissive patches
// light the others through the file's EMIT columns (SPEC 11) when `emitters` is set.
// It follows the C helper's rule in a plain step-by-step march (the C helper skips empty space
// with distance fields); it is not compared with it bit for bit: the tests feed the browser the
// C side's direct light (tests/web), and this helper only moves the viewer's light.

import { FEED_DIRECT, PATCH_EMITTER } from './radm-reader.js';

const NORMAL = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]];

export class RadmDirect {
  constructor(asset) {
    this.asset = asset;
    const m = asset.meta, P = asset.patches, n = P.count, h = m.voxelSize;
    this.dims = m.gridDims;
    this.occupied = new Set();
    for (let p = 0; p < n; p++)
      this.occupied.add(P.voxel[3 * p] + this.dims[0] * (P.voxel[3 * p + 1] + this.dims[1] * P.voxel[3 * p + 2]));
    this.c = new Float64Array(3 * n); // the lit point
    this.g = new Float64Array(3 * n); // the shadow ray's start, grid units
    for (let p = 0; p < n; p++) {
      const ax = P.axis[p], nn = NORMAL[ax], d = ax >> 1;
      for (let k = 0; k < 3; k++) {
        this.c[3 * p + k] = P.point[3 * p + k] + 1e-3 * h * nn[k];
        const lo = m.gridOrigin[k] + (P.voxel[3 * p + k] + 1e-3) * h, hi = lo + (1 - 2e-3) * h;
        const centre = Math.fround(m.gridOrigin[k] + (P.voxel[3 * p + k] + 0.5 + 0.5 * nn[k]) * h);
        const o = k === d ? centre + 1e-3 * h * nn[k] : Math.min(Math.max(this.c[3 * p + k], lo), hi);
        this.g[3 * p + k] = (o - m.gridOrigin[k]) / h;
      }
    }
  }

  // 1 when nothing occupied lies between grid points a and b (b's voxel not tested).
  visible(a, b) {
    const dims = this.dims, d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let t0 = 0, t1 = 1;
    for (let k = 0; k < 3; k++) {
      if (d[k] === 0) { if (a[k] < 0 || a[k] >= dims[k]) return true; continue; }
      let ta = -a[k] / d[k], tb = (dims[k] - a[k]) / d[k];
      if (ta > tb) [ta, tb] = [tb, ta];
      t0 = Math.max(t0, ta); t1 = Math.min(t1, tb);
    }
    if (!(t0 < t1)) return true;
    const v = [], step = [], tmax = [], tdelta = [], end = [];
    for (let k = 0; k < 3; k++) {
      v[k] = Math.min(dims[k] - 1, Math.max(0, Math.floor(a[k] + d[k] * t0)));
      end[k] = Math.floor(b[k]);
      if (d[k] > 0) { step[k] = 1; tmax[k] = (v[k] + 1 - a[k]) / d[k]; tdelta[k] = 1 / d[k]; }
      else if (d[k] < 0) { step[k] = -1; tmax[k] = (v[k] - a[k]) / d[k]; tdelta[k] = -1 / d[k]; }
      else { step[k] = 0; tmax[k] = Infinity; tdelta[k] = Infinity; }
    }
    for (;;) {
      if (v[0] === end[0] && v[1] === end[1] && v[2] === end[2]) return true;
      if (this.occupied.has(v[0] + dims[0] * (v[1] + dims[1] * v[2]))) return false;
      const k = tmax[0] < tmax[1] ? (tmax[0] < tmax[2] ? 0 : 2) : tmax[1] < tmax[2] ? 1 : 2;
      if (tmax[k] > t1) return true;
      v[k] += step[k];
      if (v[k] < 0 || v[k] >= dims[k]) return true;
      tmax[k] += tdelta[k];
    }
  }

  /**
   * lights: [{ position: [x, y, z], color: [r, g, b], intensity }] (point lights, candela).
   * options.emitters: add the emissive patches' light through EMIT (feed direct only).
   * Returns Float32Array(N * 3): D in patch order (feed emission: plus the emission).
   */
  compute(lights, options = {}, out = new Float32Array(3 * this.asset.patches.count)) {
    const a = this.asset, m = a.meta, P = a.patches, n = P.count, h = m.voxelSize;
    const feedDirect = m.feed === FEED_DIRECT;
    const lg = lights.map((l) => ({ ...l, g: l.position.map((x, k) => (x - m.gridOrigin[k]) / h) }));
    const gp = [0, 0, 0];
    for (let p = 0; p < n; p++) {
      const ax = P.axis[p], d = ax >> 1, sign = ax & 1 ? -1 : 1;
      const irr = [0, 0, 0];
      for (const l of lg) {
        const L = [0, 1, 2].map((k) => l.position[k] - this.c[3 * p + k]);
        if (!(sign * L[d] > 0)) continue;
        const dist = Math.hypot(L[0], L[1], L[2]);
        const cos = (sign * L[d]) / dist;
        gp[0] = this.g[3 * p]; gp[1] = this.g[3 * p + 1]; gp[2] = this.g[3 * p + 2];
        if (!this.visible(gp, l.g)) continue;
        for (let k = 0; k < 3; k++) irr[k] += (l.color[k] * l.intensity * cos) / (dist * dist);
      }
      if (feedDirect && options.emitters && a.emitter) {
        const s = a.inverse[p];
        if (s >= 0)
          for (let e = 0; e < a.emitter.count; e++) {
            const f = a.emitter.ff[e * m.matrixSize + s], em = a.perm[a.emitter.index[e]];
            for (let k = 0; k < 3; k++) irr[k] += f * P.emission[3 * em + k];
          }
      }
      for (let k = 0; k < 3; k++)
        out[3 * p + k] = P.albedo[3 * p + k] * irr[k] + (feedDirect ? 0 : P.emission[3 * p + k]);
    }
    return out;
  }
}

export { PATCH_EMITTER };
