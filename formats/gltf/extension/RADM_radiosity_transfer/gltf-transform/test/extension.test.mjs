// The extension through glTF-Transform's script API (node --test test/extension.test.mjs).
// Environment: RADM (the radm command), CORNELL (examples/cornell/cornell.gltf), WORK (an empty
// folder for its files). Each test bakes nothing itself: the bake is made once, below.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { copyFileSync, existsSync, mkdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { Accessor, NodeIO } from '@gltf-transform/core';
import { ALL_EXTENSIONS, KHRDracoMeshCompression } from '@gltf-transform/extensions';
import draco3d from 'draco3dgltf';
import semver from 'semver';
import { POSITION_TOLERANCE, RADMRadiosityTransfer, RADM_RADIOSITY_TRANSFER as NAME } from '../index.js';

const here = dirname(fileURLToPath(import.meta.url));
const { RADM, CORNELL, WORK } = process.env;
if (!RADM || !CORNELL || !WORK) throw new Error('set RADM, CORNELL and WORK (tests/gltf_transform/CMakeLists.txt)');
rmSync(WORK, { recursive: true, force: true });
const BAKED = join(WORK, 'baked', 'cornell.gltf');
radm(['bake', CORNELL, '-o', BAKED, '--patches', '600', '--quiet']);
const bakedJSON = JSON.parse(readFileSync(BAKED, 'utf8'));
const bakedExt = bakedJSON.extensions[NAME];
const radmBytes = readFileSync(join(WORK, 'baked', bakedExt.uri));

function radm(args, expect = 0) {
  const p = spawnSync(RADM, args, { encoding: 'utf8' });
  assert.equal(p.status, expect, `radm ${args.join(' ')}: exit ${p.status}\n${p.stdout}${p.stderr}`);
  return p;
}

/** An I/O with every extension and this one, and a logger that keeps the warnings. */
async function makeIO() {
  const warnings = [];
  const logger = {
    debug() {},
    info() {},
    warn: (m) => warnings.push(m),
    error: (m) => warnings.push(m),
  };
  const io = new NodeIO()
    .registerExtensions([...ALL_EXTENSIONS, RADMRadiosityTransfer])
    .registerDependencies({ 'draco3d.encoder': await draco3d.createEncoderModule() })
    .setLogger(logger);
  return { io, warnings };
}

function out(name) {
  const dir = join(WORK, name);
  rmSync(dir, { recursive: true, force: true });
  mkdirSync(dir, { recursive: true });
  return dir;
}

function nodeByName(doc, name) {
  return doc.getRoot().listNodes().find((n) => n.getName() === name);
}

/** Moves vertex 0 of the node's first primitive by d along x (the mesh is its own). */
function nudge(doc, name, d) {
  const prim = nodeByName(doc, name).getMesh().listPrimitives()[0];
  const position = prim.getAttribute('POSITION');
  const copy = position.clone();
  const p = copy.getElement(0, [0, 0, 0]);
  copy.setElement(0, [p[0] + d, p[1], p[2]]);
  prim.setAttribute('POSITION', copy);
}

test('the package pins the glTF-Transform that tools/node installs, and its engines admit Node.js 18.20.4', () => {
  const pkg = JSON.parse(readFileSync(join(here, '..', 'package.json'), 'utf8'));
  const lock = JSON.parse(readFileSync(join(here, '..', '..', '..', '..', '..', '..', 'tools', 'node', 'package-lock.json'), 'utf8'));
  for (const [name, version] of Object.entries(pkg.peerDependencies)) {
    assert.equal(version, lock.packages[`node_modules/${name}`].version, `${name} is pinned to tools/node's version`);
  }
  assert.ok(semver.satisfies('18.20.4', pkg.engines.node), pkg.engines.node);
  assert.equal(pkg.type, 'module');
});

test('reads the extension and writes it, with the .radm, beside a .gltf in another folder', async () => {
  const { io, warnings } = await makeIO();
  const doc = await io.read(BAKED);
  const transfer = doc.getRoot().getExtension(NAME);
  assert.ok(transfer, 'the Root carries the extension');
  assert.deepEqual(Buffer.from(transfer.getRadm()), radmBytes);
  assert.equal(transfer.getSHA256(), bakedExt.sha256);
  assert.deepEqual(transfer.getGridOrigin(), bakedExt.gridOrigin);
  assert.equal(transfer.getVoxelSize(), bakedExt.voxelSize);
  assert.deepEqual(transfer.getGridDims(), bakedExt.gridDims);
  assert.equal(transfer.getPatchCount(), bakedExt.patchCount);
  const dir = out('roundtrip');
  await io.write(join(dir, 'scene two.gltf'), doc);
  const json = JSON.parse(readFileSync(join(dir, 'scene two.gltf'), 'utf8'));
  const ext = json.extensions[NAME];
  assert.equal(ext.uri, 'scene%20two.radm', 'named after the output, percent-encoded');
  assert.deepEqual(readFileSync(join(dir, 'scene two.radm')), radmBytes);
  for (const key of ['byteLength', 'sha256', 'gridOrigin', 'voxelSize', 'gridDims', 'patchCount', 'nodes']) {
    assert.deepEqual(ext[key], bakedExt[key], key);
  }
  assert.ok(json.extensionsUsed.includes(NAME));
  assert.ok(!(json.extensionsRequired || []).includes(NAME), 'never required');
  assert.deepEqual(warnings, []);
  radm(['validate', join(dir, 'scene two.gltf')]);
});

test('writes a .glb with the .radm in its BIN chunk, and reads it back from there', async () => {
  const { io, warnings } = await makeIO();
  const glb = await io.writeBinary(await io.read(BAKED));
  const dir = out('glb');
  writeFileSync(join(dir, 'scene.glb'), glb);
  radm(['validate', join(dir, 'scene.glb')]);
  const json = (await io.binaryToJSON(glb)).json;
  const ext = json.extensions[NAME];
  assert.equal(ext.uri, undefined);
  const view = json.bufferViews[ext.bufferView];
  assert.equal(view.buffer, 0);
  assert.equal(view.byteStride, undefined);
  assert.equal(view.target, undefined);
  const back = await io.readBinary(glb);
  assert.deepEqual(Buffer.from(back.getRoot().getExtension(NAME).getRadm()), radmBytes);
  assert.deepEqual(warnings, []);
});

test('nodes follows the nodes that hold the baked triangles when nodes are removed, added or reordered', async () => {
  const { io, warnings } = await makeIO();
  const doc = await io.read(BAKED);
  const scene = doc.getRoot().getDefaultScene();
  // A copy of the walls' node takes its place (last in the output), the original goes.
  const walls = nodeByName(doc, 'walls');
  const moved = doc.createNode('walls again').setMesh(walls.getMesh()).setMatrix(walls.getMatrix());
  scene.addChild(moved);
  walls.dispose();
  // A dynamic object, not baked: stays out of nodes.
  const tri = doc.createAccessor('tri', doc.getRoot().listBuffers()[0]).setType(Accessor.Type.VEC3)
    .setArray(new Float32Array([0.1, 0.2, 0.1, 0.2, 0.2, 0.1, 0.1, 0.3, 0.1]));
  const mesh = doc.createMesh('dynamic').addPrimitive(doc.createPrimitive().setAttribute('POSITION', tri));
  scene.addChild(doc.createNode('dynamic').setMesh(mesh));
  const dir = out('renumbered');
  await io.write(join(dir, 'out.gltf'), doc);
  const json = JSON.parse(readFileSync(join(dir, 'out.gltf'), 'utf8'));
  const names = json.extensions[NAME].nodes.map((i) => json.nodes[i].name);
  assert.deepEqual(names, ['short_block', 'tall_block', 'light', 'walls again']);
  assert.deepEqual(warnings, []);
  radm(['validate', join(dir, 'out.gltf')]);
});

test(`a vertex moved by less than ${POSITION_TOLERANCE} voxel keeps the bake, one moved by more drops it with a warning`, async () => {
  const tol = POSITION_TOLERANCE * bakedExt.voxelSize;
  for (const [d, keeps] of [[0.4 * tol, true], [3 * tol, false]]) {
    const { io, warnings } = await makeIO();
    const doc = await io.read(BAKED);
    nudge(doc, 'short_block', d);
    const json = (await io.writeJSON(doc)).json;
    assert.equal(!!(json.extensions && json.extensions[NAME]), keeps, `moved by ${d}`);
    assert.equal((json.extensionsUsed || []).includes(NAME), keeps);
    if (keeps) assert.deepEqual(warnings, []);
    else assert.match(warnings.join('\n'), /RADM_radiosity_transfer: the bake no longer matches the scene.*short_block/);
  }
});

test('a listed node moved, or baked and other triangles in one node, drop the bake', async () => {
  {
    const { io, warnings } = await makeIO();
    const doc = await io.read(BAKED);
    nodeByName(doc, 'tall_block').setTranslation([0, 0.01, 0]);
    const json = (await io.writeJSON(doc)).json;
    assert.equal(json.extensions && json.extensions[NAME], undefined);
    assert.match(warnings.join('\n'), /tall_block/);
  }
  {
    const { io, warnings } = await makeIO();
    const doc = await io.read(BAKED);
    const tri = doc.createAccessor('tri', doc.getRoot().listBuffers()[0]).setType(Accessor.Type.VEC3)
      .setArray(new Float32Array([0.1, 0.2, 0.1, 0.2, 0.2, 0.1, 0.1, 0.3, 0.1]));
    nodeByName(doc, 'light').getMesh().addPrimitive(doc.createPrimitive().setAttribute('POSITION', tri));
    const json = (await io.writeJSON(doc)).json;
    assert.equal(json.extensions && json.extensions[NAME], undefined);
    assert.match(warnings.join('\n'), /node "light" holds 2 baked triangles and 1 that are not in the bake/);
  }
});

test("Draco's position quantization counts: the default 14 bits keep the bake, 6 bits drop it", async () => {
  for (const [bits, keeps] of [[14, true], [6, false]]) {
    const { io, warnings } = await makeIO();
    const doc = await io.read(BAKED);
    doc.createExtension(KHRDracoMeshCompression).setRequired(true)
      .setEncoderOptions({ quantizationBits: { POSITION: bits } });
    const dir = out(`draco${bits}`);
    await io.write(join(dir, 'out.gltf'), doc);
    const json = JSON.parse(readFileSync(join(dir, 'out.gltf'), 'utf8'));
    assert.ok(json.extensionsRequired.includes('KHR_draco_mesh_compression'));
    assert.equal(!!(json.extensions && json.extensions[NAME]), keeps, `${bits} bits`);
    assert.equal(existsSync(join(dir, 'out.radm')), keeps);
    if (keeps) {
      assert.deepEqual(warnings, []);
      radm(['validate', join(dir, 'out.gltf')]);
    } else {
      assert.match(warnings.join('\n'), /encoding moves vertices by up to/);
    }
  }
});

test('reading refuses a .radm that is not the baked one, a missing one, and a uri out of the folder', async () => {
  const dir = out('bad');
  copyFileSync(BAKED, join(dir, 'scene.gltf'));
  copyFileSync(join(WORK, 'baked', 'cornell.bin'), join(dir, 'cornell.bin'));
  const { io } = await makeIO();
  await assert.rejects(io.read(join(dir, 'scene.gltf')), /ENOENT.*cornell\.radm/);
  const damaged = Buffer.from(radmBytes);
  damaged[100] ^= 1;
  writeFileSync(join(dir, 'cornell.radm'), damaged);
  await assert.rejects(io.read(join(dir, 'scene.gltf')), /SHA-256 is [0-9a-f]{64}, sha256 says/);
  writeFileSync(join(dir, 'cornell.radm'), radmBytes.subarray(0, 1000));
  await assert.rejects(io.read(join(dir, 'scene.gltf')), /has 1000 bytes, byteLength says/);
  const json = structuredClone(bakedJSON);
  for (const [uri, message] of [['../cornell.radm', /leads out of the glTF's folder/], ['data:application/octet-stream;base64,AA==', /data: and absolute URIs/], ['/tmp/x.radm', /absolute paths/]]) {
    json.extensions[NAME].uri = uri;
    writeFileSync(join(dir, 'scene.gltf'), JSON.stringify(json));
    await assert.rejects(io.read(join(dir, 'scene.gltf')), message, uri);
  }
});

test('an I/O without the extension registered reads nothing more than before', async () => {
  const dir = out('plain');
  copyFileSync(BAKED, join(dir, 'scene.gltf'));
  copyFileSync(join(WORK, 'baked', 'cornell.bin'), join(dir, 'cornell.bin'));
  // No .radm there: an I/O that did not register the extension must not look for it.
  const plain = new NodeIO().registerExtensions(ALL_EXTENSIONS);
  const doc = await plain.read(join(dir, 'scene.gltf'));
  assert.equal(doc.getRoot().getExtension(NAME), null);
});
