// GLTFRadmPlugin.js: the RADM_radiosity_transfer glTF extension for three.js's GLTFLoader
// (formats/gltf/extension/RADM_radiosity_transfer/README.md). It loads the .radm the extension
// references (its `uri` beside the glTF, or its `bufferView` in a .glb), checks it as the
// extension says (byteLength, sha256, the container's own checks, META against the extension),
// runs the transfer on the renderer's WebGL 2 context (radm-webgl.js) and gives the materials of
// the baked nodes the indirect light: albedo x radm_indirect(world position, world normal), the
// installed GLSL include's sampling of the irradiance volume, added to three.js's indirect
// diffuse light (three.js shows radiance: albedo x E / pi; radm's images show pi x radiance).
//
//   import { GLTFRadmPlugin } from './GLTFRadmPlugin.js';
//   loader.register((parser) => new GLTFRadmPlugin(parser, { renderer }));
//   const gltf = await loader.loadAsync('scene.glb');
//   const radm = gltf.userData.radm;                // a RadmScene, or undefined without the extension
//   radm.update(direct);                             // per frame: D per patch (N x 3), then the solve
//   radm.setIndirect(false);                         // the switch
//
// A damaged or missing .radm rejects the load (GLTFLoader's onError) with an Error naming the file
// and, for the container, the section and byte (radm-reader.js). Not handled: InstancedMesh (the
// instance matrix is not applied to the sampled position), and more than one scene per glTF
// beyond the default one.

import * as THREE from 'three';
import { parseRadm } from './radm-reader.js';
import { RadmWebGL, RADM_INDIRECT_GLSL, VOLUME_UNIFORMS } from './radm-webgl.js';
import { RadmDirect } from './radm-direct.js';

export const EXTENSION = 'RADM_radiosity_transfer';

// SHA-256 (FIPS 180-4), so that the check runs on plain http too (crypto.subtle needs a secure context).
export function sha256Hex(bytes) {
  const K = new Uint32Array([
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5, 0xd807aa98,
    0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786,
    0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8,
    0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13,
    0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819,
    0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a,
    0x5b9cca4f, 0x682e6ff3, 0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
    0xc67178f2]);
  const H = new Uint32Array([0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19]);
  const n = bytes.length, total = Math.ceil((n + 9) / 64) * 64;
  const tail = new Uint8Array(total - Math.floor(n / 64) * 64);
  tail.set(bytes.subarray(Math.floor(n / 64) * 64));
  tail[n % 64] = 0x80;
  const bits = n * 8, tv = new DataView(tail.buffer);
  tv.setUint32(tail.length - 8, Math.floor(bits / 4294967296));
  tv.setUint32(tail.length - 4, bits >>> 0);
  const w = new Uint32Array(64);
  const rotr = (x, r) => (x >>> r) | (x << (32 - r));
  const block = (src, o) => {
    for (let i = 0; i < 16; i++) w[i] = (src[o + 4 * i] << 24) | (src[o + 4 * i + 1] << 16) | (src[o + 4 * i + 2] << 8) | src[o + 4 * i + 3];
    for (let i = 16; i < 64; i++) {
      const s0 = rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >>> 3);
      const s1 = rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >>> 10);
      w[i] = (w[i - 16] + s0 + w[i - 7] + s1) | 0;
    }
    let [a, b, c, d, e, f, g, h] = H;
    for (let i = 0; i < 64; i++) {
      const t1 = (h + (rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25)) + ((e & f) ^ (~e & g)) + K[i] + w[i]) | 0;
      const t2 = ((rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c))) | 0;
      h = g; g = f; f = e; e = (d + t1) | 0; d = c; c = b; b = a; a = (t1 + t2) | 0;
    }
    H[0] += a; H[1] += b; H[2] += c; H[3] += d; H[4] += e; H[5] += f; H[6] += g; H[7] += h;
  };
  for (let o = 0; o + 64 <= n; o += 64) block(bytes, o);
  for (let o = 0; o < tail.length; o += 64) block(tail, o);
  return Array.from(H, (x) => x.toString(16).padStart(8, '0')).join('');
}

/** The loaded transfer of one glTF: its runtime, its volume as three.js uniforms, the switch. */
export class RadmScene {
  constructor(renderer, asset, runtime, extension) {
    this.renderer = renderer;
    this.asset = asset;
    this.runtime = runtime;
    this.extension = extension;
    this.direct = new RadmDirect(asset);
    this.uniforms = { radm_strength: { value: 1 }, radm_volume_origin: { value: new THREE.Vector3() },
                      radm_volume_extent: { value: new THREE.Vector3() } };
    this.volumeTextures = [];
    if (runtime.volumeOk) {
      this.uniforms.radm_volume_origin.value.fromArray(runtime.volumeOrigin);
      this.uniforms.radm_volume_extent.value.fromArray(runtime.volumeExtent);
      runtime.volumeTextures.forEach((glTex, i) => {
        // three.js binds a texture it did not upload by its WebGL name (version 0: never uploaded)
        const t = new THREE.Texture();
        renderer.properties.get(t).__webglTexture = glTex;
        this.volumeTextures.push(t);
        this.uniforms[VOLUME_UNIFORMS[i]] = { value: t };
      });
    }
  }

  /** One frame: direct (Float32Array N x 3, patch order) through the transfer into the volume. */
  update(direct) {
    this.runtime.setDirect(direct);
    this.runtime.solve();
    this.renderer.resetState(); // the runtime moved GL state three.js caches
  }

  /** Point lights ([{position, color, intensity}]) to D with the helper, then update. */
  updateLights(lights, options) { this.update(this.direct.compute(lights, options)); }

  setIndirect(on) { this.uniforms.radm_strength.value = on ? 1 : 0; }

  readRadiosity() {
    const b = this.runtime.readRadiosity();
    this.renderer.resetState();
    return b;
  }

  /** Adds the indirect light to a three.js material (Lambert, Phong, Standard, Physical, Toon). */
  patchMaterial(material) {
    if (!this.runtime.volumeOk || material.userData.radmPatched) return;
    material.userData.radmPatched = true;
    const uniforms = this.uniforms;
    const previous = material.onBeforeCompile;
    material.onBeforeCompile = (shader, renderer) => {
      if (previous) previous(shader, renderer);
      Object.assign(shader.uniforms, uniforms);
      shader.vertexShader = shader.vertexShader
        .replace('#include <common>', '#include <common>\nout vec3 radm_wpos;\nout vec3 radm_wnormal;')
        .replace('#include <project_vertex>', '#include <project_vertex>\n' +
                 'radm_wpos = (modelMatrix * vec4(transformed, 1.0)).xyz;\n' +
                 'radm_wnormal = (vec4(transformedNormal, 0.0) * viewMatrix).xyz;');
      shader.fragmentShader = shader.fragmentShader
        .replace('#include <common>', '#include <common>\nin vec3 radm_wpos;\nin vec3 radm_wnormal;\n' +
                 'uniform float radm_strength;\n' + RADM_INDIRECT_GLSL)
        .replace('#include <lights_fragment_end>', '#include <lights_fragment_end>\n' +
                 '#ifdef DOUBLE_SIDED\nvec3 radm_n = radm_wnormal * faceDirection;\n#else\nvec3 radm_n = radm_wnormal;\n#endif\n' +
                 'reflectedLight.indirectDiffuse += radm_strength * radm_indirect(radm_wpos, radm_n) * BRDF_Lambert(material.diffuseColor);');
    };
    const key = material.customProgramCacheKey ? material.customProgramCacheKey.bind(material) : () => '';
    material.customProgramCacheKey = () => key() + '|radm';
    material.needsUpdate = true;
  }

  dispose() { this.runtime.dispose(); }
}

export class GLTFRadmPlugin {
  /** options.renderer: the THREE.WebGLRenderer whose context runs the transfer (WebGL 2). */
  constructor(parser, options = {}) {
    this.name = EXTENSION;
    this.parser = parser;
    this.renderer = options.renderer;
    this.fetch = options.fetch || ((url) => fetch(url));
  }

  async loadBytes(ext) {
    const parser = this.parser;
    if ((ext.uri === undefined) === (ext.bufferView === undefined))
      throw new Error(`${EXTENSION}: exactly one of uri and bufferView must be given`);
    let bytes, name;
    if (ext.bufferView !== undefined) {
      name = `bufferView ${ext.bufferView}`;
      bytes = new Uint8Array(await parser.getDependency('bufferView', ext.bufferView));
    } else {
      if (/^[a-z][a-z0-9+.-]*:/i.test(ext.uri) || ext.uri.startsWith('/'))
        throw new Error(`${EXTENSION}: uri ${JSON.stringify(ext.uri)} must be a relative path`);
      const base = new URL(parser.options.path || './', globalThis.location ? globalThis.location.href : 'file:///');
      const url = new URL(ext.uri, base);
      name = decodeURIComponent(url.pathname.split('/').pop());
      const res = await this.fetch(url.href);
      if (!res.ok) throw new Error(`${name}: ${res.status} ${res.statusText} (${url.href})`);
      bytes = new Uint8Array(await res.arrayBuffer());
    }
    if (bytes.length !== ext.byteLength)
      throw new Error(`${name}: ${bytes.length} bytes, the extension's byteLength says ${ext.byteLength}`);
    if (typeof ext.sha256 !== 'string' || sha256Hex(bytes) !== ext.sha256.toLowerCase())
      throw new Error(`${name}: SHA-256 differs from the extension's sha256 (not the .radm baked for this glTF)`);
    return { bytes, name };
  }

  async afterRoot(gltf) {
    const ext = this.parser.json.extensions && this.parser.json.extensions[EXTENSION];
    if (!ext) return;
    if (!this.renderer) throw new Error(`${EXTENSION}: GLTFRadmPlugin needs { renderer }`);
    const { bytes, name } = await this.loadBytes(ext);
    const asset = parseRadm(bytes, name);
    const m = asset.meta;
    const same = (a, b) => a.length === b.length && a.every((x, i) => Math.fround(x) === Math.fround(b[i]));
    if (m.patchCount !== ext.patchCount || !same(m.gridDims, ext.gridDims) || !same(m.gridOrigin, ext.gridOrigin) ||
        Math.fround(m.voxelSize) !== Math.fround(ext.voxelSize))
      throw new Error(`${name}: META (patch_count, grid) does not match the glTF's ${EXTENSION}`);
    const runtime = new RadmWebGL(this.renderer.getContext(), asset);
    this.renderer.resetState();
    const radm = new RadmScene(this.renderer, asset, runtime, ext);
    // a mesh is baked when the nearest glTF node above it (or it itself) is in the extension's nodes
    const baked = new Set(ext.nodes || []);
    gltf.scene.traverse((o) => {
      if (!o.isMesh) return;
      let n = o, assoc;
      while (n && !((assoc = this.parser.associations.get(n)) && assoc.nodes !== undefined)) n = n.parent;
      if (!n || !baked.has(assoc.nodes)) return;
      for (const mat of Array.isArray(o.material) ? o.material : [o.material]) radm.patchMaterial(mat);
    });
    gltf.userData.radm = radm;
  }
}
