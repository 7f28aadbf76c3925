// RADM_radiosity_transfer for glTF-Transform 4 (written against @gltf-transform/core 4.5.1, what
// tools/node's @gltf-transform/cli 4.3.0 runs on; README.md beside this file).
//
// Reads and writes the root extension of ../README.md: the `.radm` bytes travel with the
// Document (read from the file its `uri` names, or from the GLB bufferView), and are written
// beside a .gltf output as `<output name>.radm` or into a .glb's BIN chunk (`bufferView`).
//
// The bake is a world-space voxel grid built from the triangles of the listed nodes, so it is
// only valid for those triangles where they were. At read time the extension keeps those
// triangles in world space; at write time it finds them again among the nodes of the default
// scene (in any order, any node, any vertex and index layout) and writes `nodes` as the nodes
// that now hold them. When a baked triangle is gone or moved by more than
// POSITION_TOLERANCE x voxelSize (after the Draco encoder's position quantization, if the
// output is Draco-compressed), or a node holds both baked and other triangles, the extension is
// dropped from the output with a warning through the Document's logger: never a stale bake.
import { createHash } from 'node:crypto';
import { posix } from 'node:path';
import { Extension, ExtensionProperty, Format, MathUtils, PlatformIO, PropertyType } from '@gltf-transform/core';

export const RADM_RADIOSITY_TRANSFER = 'RADM_radiosity_transfer';

/** How far (a fraction of the bake's voxelSize) a baked vertex may move and the bake stay. */
export const POSITION_TOLERANCE = 0.01;

const TRIANGLES = 4;
const NAME = RADM_RADIOSITY_TRANSFER;

/** The extension object of one baked scene, on the Document's Root. */
export class RadiosityTransfer extends ExtensionProperty {
  static EXTENSION_NAME = NAME;

  init() {
    this.extensionName = NAME;
    this.propertyType = 'RadiosityTransfer';
    this.parentTypes = [PropertyType.ROOT];
  }

  getDefaults() {
    return Object.assign(super.getDefaults(), {
      radm: null,
      sha256: '',
      gridOrigin: [0, 0, 0],
      voxelSize: 0,
      gridDims: [1, 1, 1],
      patchCount: 0,
      triangles: null,
      bakedNodes: null,
    });
  }

  /** The `.radm` container's bytes. */
  getRadm() {
    return this.get('radm');
  }

  /** Sets the `.radm` bytes (their SHA-256 follows). */
  setRadm(bytes) {
    this.set('sha256', sha256(bytes));
    return this.set('radm', bytes);
  }

  getSHA256() {
    return this.get('sha256');
  }

  getGridOrigin() {
    return this.get('gridOrigin');
  }

  setGridOrigin(origin) {
    return this.set('gridOrigin', [origin[0], origin[1], origin[2]]);
  }

  getVoxelSize() {
    return this.get('voxelSize');
  }

  setVoxelSize(size) {
    return this.set('voxelSize', size);
  }

  getGridDims() {
    return this.get('gridDims');
  }

  setGridDims(dims) {
    return this.set('gridDims', [dims[0], dims[1], dims[2]]);
  }

  getPatchCount() {
    return this.get('patchCount');
  }

  setPatchCount(count) {
    return this.set('patchCount', count);
  }

  /**
   * Declares these nodes, as they are now (their world-space triangles), the bake's geometry.
   * read() calls it with the listed nodes; write() checks the Document against it.
   */
  setNodes(nodes) {
    const parts = nodes.map((node) => worldTriangles(node));
    const n = parts.reduce((sum, p) => sum + p.length, 0);
    const all = new Float64Array(n);
    let at = 0;
    for (const p of parts) {
      all.set(p, at);
      at += p.length;
    }
    this.set('triangles', all);
    return this.set('bakedNodes', new WeakSet(nodes));
  }

  /** The baked triangles, 9 world-space coordinates each (3 corners, front face counter-clockwise). */
  getTriangles() {
    return this.get('triangles');
  }

  /** Whether the node was one of the bake's nodes when setNodes() was called. */
  wasBaked(node) {
    const set = this.get('bakedNodes');
    return !!set && set.has(node);
  }

  /**
   * Where the bake's triangles are in `document` now. Returns { ok, nodes, moved, reason }:
   * nodes (in scene order) hold the baked triangles and nothing else; moved is the largest
   * distance a baked corner moved; reason says why the bake no longer holds when !ok.
   * extraMove is added to each move (an encoder's quantization, for instance).
   */
  locate(document, extraMove = 0) {
    const tol = POSITION_TOLERANCE * this.getVoxelSize();
    const baked = this.getTriangles();
    if (!baked) return { ok: false, nodes: [], moved: 0, reason: 'it has no baked triangles (setNodes was never called)' };
    if (extraMove > tol) {
      return {
        ok: false,
        nodes: [],
        moved: extraMove,
        reason: `the output's encoding moves vertices by up to ${fmt(extraMove)} m, more than the ${fmt(tol)} m (voxelSize x ${POSITION_TOLERANCE}) the bake allows`,
      };
    }
    const root = document.getRoot();
    const scene = root.getDefaultScene() || root.listScenes()[0];
    const meshNodes = [];
    if (scene) scene.traverse((node) => node.getMesh() && meshNodes.push(node));
    // Nodes that were baked first: a copy of the geometry in another node takes what is left.
    const ordered = [...meshNodes.filter((n) => this.wasBaked(n)), ...meshNodes.filter((n) => !this.wasBaked(n))];
    const index = new TriangleIndex(baked, tol);
    const holders = new Set();
    let moved = 0;
    for (const node of ordered) {
      const tris = worldTriangles(node);
      let hit = 0;
      let miss = 0;
      for (let t = 0; t < tris.length; t += 9) {
        const d = index.take(tris, t);
        if (d < 0) miss++;
        else {
          hit++;
          moved = Math.max(moved, d);
        }
      }
      if (hit > 0 && miss > 0) {
        return {
          ok: false,
          nodes: [],
          moved,
          reason: `node "${node.getName()}" holds ${hit} baked triangles and ${miss} that are not in the bake (new, or moved by more than ${fmt(tol)} m)`,
        };
      }
      if (hit > 0 || (miss === 0 && this.wasBaked(node))) holders.add(node);
      else if (miss > 0 && this.wasBaked(node)) {
        return {
          ok: false,
          nodes: [],
          moved,
          reason: `the ${miss} triangles of node "${node.getName()}" are not the baked ones (moved by more than ${fmt(tol)} m, or changed)`,
        };
      }
    }
    const left = index.left();
    if (left > 0) {
      return {
        ok: false,
        nodes: [],
        moved,
        reason: `${left} of the ${baked.length / 9} baked triangles are gone from the default scene or moved by more than ${fmt(tol)} m`,
      };
    }
    if (moved + extraMove > tol) {
      return { ok: false, nodes: [], moved, reason: `vertices moved by ${fmt(moved)} m + ${fmt(extraMove)} m of encoding, more than ${fmt(tol)} m` };
    }
    return { ok: true, nodes: meshNodes.filter((n) => holders.has(n)), moved, reason: '' };
  }
}

/**
 * The glTF-Transform extension. Register it as any other (`io.registerExtensions([..., RADMRadiosityTransfer])`,
 * or in the CLI's config file: gltf-transform.config.mjs beside this file).
 */
export class RADMRadiosityTransfer extends Extension {
  static EXTENSION_NAME = NAME;
  extensionName = NAME;
  prewriteTypes = [PropertyType.BUFFER];

  /**
   * Called by registerExtensions(). glTF-Transform's I/O reads external files only for buffers and
   * images, and gives extensions neither the file's path nor a file system; so the first
   * registration teaches PlatformIO.readAsJSON to read the `.radm` the extension's `uri` names,
   * with the I/O's own URI resolution and file reading, into jsonDoc.resources[uri] (where
   * read() looks, as the reader does for buffers). Only I/O instances that registered this
   * extension do so; everything else is untouched.
   */
  static register() {
    const proto = PlatformIO.prototype;
    if (proto.readAsJSON[PATCHED]) return;
    const readAsJSON = proto.readAsJSON;
    const patched = async function (uri) {
      const jsonDoc = await readAsJSON.call(this, uri);
      const registered = this._extensions && [...this._extensions].some((e) => e.EXTENSION_NAME === NAME);
      const def = jsonDoc.json.extensions && jsonDoc.json.extensions[NAME];
      if (registered && def && typeof def.uri === 'string' && !(def.uri in jsonDoc.resources)) {
        checkURI(def.uri);
        const bytes = await this.readURI(this.resolve(this.dirname(uri), def.uri), 'view');
        jsonDoc.resources[def.uri] = bytes;
        this.lastReadBytes += bytes.byteLength;
      }
      return jsonDoc;
    };
    patched[PATCHED] = true;
    proto.readAsJSON = patched;
  }

  /** Creates a new RadiosityTransfer, to be set on the Root (root.setExtension(NAME, property)). */
  createRadiosityTransfer() {
    return new RadiosityTransfer(this.document.getGraph());
  }

  // Never required: a viewer that does not know it still shows the scene (../README.md).
  isRequired() {
    return false;
  }

  setRequired() {
    return this;
  }

  /** @hidden */
  read(context) {
    const json = context.jsonDoc.json;
    const def = json.extensions && json.extensions[NAME];
    if (!def) return this;
    const where = `${NAME} (root extensions)`;
    if ((def.uri === undefined) === (def.bufferView === undefined)) {
      throw new Error(`${where}: exactly one of uri and bufferView must be given`);
    }
    let bytes;
    if (def.bufferView !== undefined) {
      const view = context.bufferViews[def.bufferView];
      if (!Number.isInteger(def.bufferView) || !view) throw new Error(`${where}: bufferView ${def.bufferView} does not exist`);
      bytes = view.slice();
    } else {
      checkURI(def.uri);
      bytes = context.jsonDoc.resources[def.uri];
      if (!bytes) {
        throw new Error(
          `${where}: "${def.uri}" was not read: read the glTF with io.read(path) from an I/O that registered ` +
            `RADMRadiosityTransfer, or put the file's bytes in jsonDoc.resources["${def.uri}"]`,
        );
      }
      bytes = new Uint8Array(bytes);
    }
    if (bytes.byteLength !== def.byteLength) {
      throw new Error(`${where}: the .radm has ${bytes.byteLength} bytes, byteLength says ${def.byteLength}`);
    }
    const sum = sha256(bytes);
    if (typeof def.sha256 !== 'string' || sum !== def.sha256.toLowerCase()) {
      throw new Error(`${where}: the .radm's SHA-256 is ${sum}, sha256 says ${def.sha256}: not the file this scene was baked with`);
    }
    const nodes = (def.nodes || []).map((i) => {
      const node = context.nodes[i];
      if (!Number.isInteger(i) || !node) throw new Error(`${where}: nodes names node ${i}, which does not exist`);
      return node;
    });
    // The bake saw the default scene (scene, or scene 0) only: a listed node outside it added nothing.
    const root = this.document.getRoot();
    const scene = root.getDefaultScene() || root.listScenes()[0];
    const inScene = new Set();
    if (scene) scene.traverse((node) => inScene.add(node));
    const transfer = this.createRadiosityTransfer()
      .setRadm(bytes)
      .setGridOrigin(def.gridOrigin)
      .setVoxelSize(def.voxelSize)
      .setGridDims(def.gridDims)
      .setPatchCount(def.patchCount)
      .setNodes(nodes.filter((node) => inScene.has(node)));
    if (def.extras) transfer.setExtras(def.extras);
    this.document.getRoot().setExtension(NAME, transfer);
    return this;
  }

  /** @hidden Decides whether the bake still holds, before the buffers are laid out (a GLB embeds it). */
  prewrite(context, propertyType) {
    if (propertyType !== PropertyType.BUFFER) return this;
    const state = { transfer: null, nodes: [], view: null };
    context.extensionData[NAME] = state;
    const transfer = this.document.getRoot().getExtension(NAME);
    if (!transfer) return this;
    const result = transfer.locate(this.document, dracoPositionError(this.document));
    if (!result.ok) {
      context.logger.warn(`${NAME}: the bake no longer matches the scene and is left out of the output: ${result.reason}.`);
      return this;
    }
    state.transfer = transfer;
    state.nodes = result.nodes;
    if (context.options.format === Format.GLB) {
      const buffer = this.document.getRoot().listBuffers()[0];
      if (!buffer) {
        context.logger.warn(`${NAME}: a GLB without a buffer cannot hold the .radm; the bake is left out of the output.`);
        state.transfer = null;
        return this;
      }
      const views = context.otherBufferViews.get(buffer) || [];
      state.view = transfer.getRadm();
      views.push(state.view);
      context.otherBufferViews.set(buffer, views);
    }
    return this;
  }

  /** @hidden */
  write(context) {
    const json = context.jsonDoc.json;
    const state = context.extensionData[NAME];
    if (!state || !state.transfer) {
      // Dropped (or never set): no extension object, so no extensionsUsed entry either.
      json.extensionsUsed = (json.extensionsUsed || []).filter((name) => name !== NAME);
      return this;
    }
    const transfer = state.transfer;
    const bytes = transfer.getRadm();
    const def = {};
    if (state.view) {
      def.bufferView = context.otherBufferViewsIndexMap.get(state.view);
    } else {
      def.uri = radmURI(context);
      context.assignResourceURI(def.uri, bytes, true);
    }
    def.byteLength = bytes.byteLength;
    def.sha256 = transfer.getSHA256();
    def.gridOrigin = transfer.getGridOrigin().slice();
    def.voxelSize = transfer.getVoxelSize();
    def.gridDims = transfer.getGridDims().slice();
    def.patchCount = transfer.getPatchCount();
    def.nodes = state.nodes.map((node) => context.nodeIndexMap.get(node)).sort((a, b) => a - b);
    if (Object.keys(transfer.getExtras()).length > 0) def.extras = transfer.getExtras();
    json.extensions = json.extensions || {};
    json.extensions[NAME] = def;
    return this;
  }
}

const PATCHED = Symbol.for('radm.gltf-transform.readAsJSON');

function sha256(bytes) {
  return createHash('sha256').update(bytes).digest('hex');
}

function fmt(x) {
  return Number(x.toPrecision(3)).toString();
}

/** The spec's rule for `uri` (../README.md, condition 2): relative, in the glTF's folder. */
function checkURI(uri) {
  const where = `${NAME}/uri "${uri}"`;
  if (typeof uri !== 'string' || uri.length === 0) throw new Error(`${NAME}: uri must be a non-empty string`);
  if (/^[a-zA-Z][a-zA-Z0-9+.-]*:/.test(uri)) throw new Error(`${where}: data: and absolute URIs are not allowed`);
  let path;
  try {
    path = decodeURIComponent(uri);
  } catch (e) {
    throw new Error(`${where}: bad percent-encoding`);
  }
  if (path.includes('\0')) throw new Error(`${where}: holds a NUL`);
  if (path.startsWith('/')) throw new Error(`${where}: absolute paths are not allowed`);
  const norm = posix.normalize(path);
  if (norm === '..' || norm.startsWith('../')) throw new Error(`${where}: leads out of the glTF's folder`);
}

/** `<output name>.radm` (as radm bake names it), unique among the output's resources. */
function radmURI(context) {
  const base = encodeURIComponent(context.options.basename || 'scene');
  let uri = `${base}.radm`;
  for (let i = 1; uri in context.jsonDoc.resources; i++) uri = `${base}_${i}.radm`;
  return uri;
}

/**
 * The largest world-space distance the Draco encoder's position quantization may move a vertex
 * of the default scene, when the output is Draco-compressed (the Document keeps the exact
 * positions; the file gets them rounded to 2^bits - 1 steps over the quantization volume).
 */
function dracoPositionError(document) {
  const draco = document
    .getRoot()
    .listExtensionsUsed()
    .find((e) => e.extensionName === 'KHR_draco_mesh_compression');
  if (!draco) return 0;
  const options = draco._encoderOptions || {};
  const bits = (options.quantizationBits && options.quantizationBits.POSITION) || 14;
  const volume = options.quantizationVolume || 'mesh';
  const root = document.getRoot();
  const scene = root.getDefaultScene() || root.listScenes()[0];
  let worst = 0;
  let sceneRange = 0;
  if (typeof volume === 'object') sceneRange = Math.max(...[0, 1, 2].map((k) => volume.max[k] - volume.min[k]));
  const nodes = [];
  if (scene) scene.traverse((node) => node.getMesh() && nodes.push(node));
  if (volume === 'scene') {
    // glTF-Transform's encoder then quantizes every primitive over the scene's bounds.
    for (const node of nodes) for (const m of instanceMatrices(node)) sceneRange = Math.max(sceneRange, worldRange(node, m));
  }
  for (const node of nodes) {
    for (const m of instanceMatrices(node)) {
      const norm = linearNorm(m);
      for (const prim of node.getMesh().listPrimitives()) {
        const position = prim.getAttribute('POSITION');
        if (!position || prim.getMode() !== TRIANGLES) continue;
        const range = volume === 'mesh' ? localRange(position) : sceneRange;
        const step = range / (2 ** bits - 1);
        worst = Math.max(worst, norm * Math.sqrt(3) * 0.5 * step);
      }
    }
  }
  return worst;
}

function localRange(accessor) {
  const min = accessor.getMin([]);
  const max = accessor.getMax([]);
  return Math.max(max[0] - min[0], max[1] - min[1], max[2] - min[2]);
}

function worldRange(node, m) {
  const lo = [Infinity, Infinity, Infinity];
  const hi = [-Infinity, -Infinity, -Infinity];
  for (const prim of node.getMesh().listPrimitives()) {
    const position = prim.getAttribute('POSITION');
    if (!position) continue;
    const p = [0, 0, 0];
    for (let i = 0; i < position.getCount(); i++) {
      position.getElement(i, p);
      for (let r = 0; r < 3; r++) {
        const w = m[r] * p[0] + m[4 + r] * p[1] + m[8 + r] * p[2] + m[12 + r];
        lo[r] = Math.min(lo[r], w);
        hi[r] = Math.max(hi[r], w);
      }
    }
  }
  return Math.max(0, hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
}

/** The Frobenius norm of a 4x4 column-major matrix's linear part (>= its largest stretch). */
function linearNorm(m) {
  let s = 0;
  for (const k of [0, 1, 2, 4, 5, 6, 8, 9, 10]) s += m[k] * m[k];
  return Math.sqrt(s);
}

function multiply(a, b) {
  const out = new Array(16);
  for (let c = 0; c < 4; c++)
    for (let r = 0; r < 4; r++) {
      out[c * 4 + r] = a[r] * b[c * 4] + a[4 + r] * b[c * 4 + 1] + a[8 + r] * b[c * 4 + 2] + a[12 + r] * b[c * 4 + 3];
    }
  return out;
}

/** The node's world matrices: one, or one per instance of EXT_mesh_gpu_instancing. */
function instanceMatrices(node) {
  const world = node.getWorldMatrix();
  const batch = node.getExtension('EXT_mesh_gpu_instancing');
  if (!batch) return [world];
  const t = batch.getAttribute('TRANSLATION');
  const r = batch.getAttribute('ROTATION');
  const s = batch.getAttribute('SCALE');
  const count = (t || r || s) ? (t || r || s).getCount() : 0;
  const out = [];
  for (let i = 0; i < count; i++) {
    const m = MathUtils.compose(
      t ? t.getElement(i, [0, 0, 0]) : [0, 0, 0],
      r ? r.getElement(i, [0, 0, 0, 1]) : [0, 0, 0, 1],
      s ? s.getElement(i, [1, 1, 1]) : [1, 1, 1],
      new Array(16),
    );
    out.push(multiply(world, m));
  }
  return out;
}

/**
 * The node's triangles as radm's importer sees them: mode-4 primitives of its mesh, corners in
 * world space (float64 from the stored floats), winding flipped under a negative determinant so
 * front faces stay counter-clockwise, zero-area triangles dropped by the importer's own rule
 * (formats/gltf/src/scene_import.cpp).
 */
export function worldTriangles(node) {
  const mesh = node.getMesh();
  if (!mesh) return new Float64Array(0);
  const out = [];
  const q = [0, 0, 0];
  const w = new Float64Array(9);
  for (const m of instanceMatrices(node)) {
    const det =
      m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2]) + m[8] * (m[1] * m[6] - m[5] * m[2]);
    const flip = det < 0;
    for (const prim of mesh.listPrimitives()) {
      if (prim.getMode() !== TRIANGLES) continue;
      const position = prim.getAttribute('POSITION');
      if (!position) continue;
      if (!position.getArray()) throw new Error(`${NAME}: mesh "${mesh.getName()}" has a sparse POSITION, which radm does not read`);
      const indices = prim.getIndices();
      const idx = indices ? indices.getArray() : null;
      const corners = idx ? idx.length : position.getCount();
      for (let t = 0; t + 3 <= corners; t += 3) {
        for (let k = 0; k < 3; k++) {
          const c = flip && k > 0 ? 3 - k : k;
          const v = idx ? idx[t + c] : t + c;
          position.getElement(v, q);
          for (let r = 0; r < 3; r++) w[k * 3 + r] = m[r] * q[0] + m[4 + r] * q[1] + m[8 + r] * q[2] + m[12 + r];
        }
        if (degenerate(w)) continue;
        for (let k = 0; k < 9; k++) out.push(w[k]);
      }
    }
  }
  return Float64Array.from(out);
}

function degenerate(w) {
  const e1 = [w[3] - w[0], w[4] - w[1], w[5] - w[2]];
  const e2 = [w[6] - w[0], w[7] - w[1], w[8] - w[2]];
  const gn = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
  const gl = Math.hypot(gn[0], gn[1], gn[2]);
  const scale = Math.max(...e1.map(Math.abs), ...e2.map(Math.abs));
  return !(gl > 1e-12 * scale * scale) || !(gl > 2e-24) || !Number.isFinite(gl);
}

/**
 * The baked triangles by their centroid's cell (cells 2 x tolerance wide): take() finds the
 * nearest not yet taken one whose corners, in the same cyclic order (the same front face), are
 * each within the tolerance of the given triangle's, takes it and returns the largest corner
 * distance; -1 when none is.
 */
class TriangleIndex {
  constructor(tris, tol) {
    this.tris = tris;
    this.tol = tol;
    this.cell = 2 * tol;
    this.taken = new Uint8Array(tris.length / 9);
    this.count = tris.length / 9;
    this.cells = new Map();
    for (let i = 0; i < this.count; i++) {
      const c = centroid(tris, i * 9);
      const key = this.key(Math.floor(c[0] / this.cell), Math.floor(c[1] / this.cell), Math.floor(c[2] / this.cell));
      const list = this.cells.get(key);
      if (list) list.push(i);
      else this.cells.set(key, [i]);
    }
  }

  key(x, y, z) {
    return `${x},${y},${z}`;
  }

  take(tris, at) {
    const c = centroid(tris, at);
    const lo = c.map((v) => Math.floor((v - this.tol) / this.cell));
    const hi = c.map((v) => Math.floor((v + this.tol) / this.cell));
    let best = -1;
    let bestD = Infinity;
    for (let x = lo[0]; x <= hi[0]; x++)
      for (let y = lo[1]; y <= hi[1]; y++)
        for (let z = lo[2]; z <= hi[2]; z++) {
          const list = this.cells.get(this.key(x, y, z));
          if (!list) continue;
          for (const i of list) {
            if (this.taken[i]) continue;
            const d = cornerDistance(this.tris, i * 9, tris, at);
            if (d <= this.tol && d < bestD) {
              bestD = d;
              best = i;
            }
          }
        }
    if (best < 0) return -1;
    this.taken[best] = 1;
    this.count--;
    return bestD;
  }

  left() {
    return this.count;
  }
}

function centroid(t, at) {
  return [0, 1, 2].map((r) => (t[at + r] + t[at + 3 + r] + t[at + 6 + r]) / 3);
}

/** The smallest, over the three rotations of b's corners, of the largest corner distance. */
function cornerDistance(a, ia, b, ib) {
  let best = Infinity;
  for (let k = 0; k < 3; k++) {
    let worst = 0;
    for (let v = 0; v < 3; v++) {
      const pa = ia + v * 3;
      const pb = ib + ((v + k) % 3) * 3;
      worst = Math.max(worst, Math.hypot(a[pa] - b[pb], a[pa + 1] - b[pb + 1], a[pa + 2] - b[pb + 2]));
    }
    best = Math.min(best, worst);
  }
  return best;
}
