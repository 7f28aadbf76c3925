// make_scenes.mjs CORNELL.gltf OUT_DIR: the unbaked scenes the gltf-transform tests bake
// (tests/gltf_transform/gltf_transform_cli.py), written with glTF-Transform's own API:
//
//   OUT_DIR/cornell.glb   the Cornell box as a .glb (radm bake keeps the form: a baked .glb
//                         whose .radm is a file beside it, `uri`)
//   OUT_DIR/nested.gltf   the same room under a parent node "room" (the second node) with a
//                         translation, a rotation and a mirroring scale (determinant < 0),
//                         each mesh moved by the inverse so the world stays where it was; plus "bumps", a bumpy
//                         unwelded grid on the floor (weld merges its vertices without moving
//                         them, simplify moves them), and an 8 x 8 uniform white PNG as the
//                         white material's base colour texture (resize has an image to resize)
import { deflateSync } from 'node:zlib';
import { mkdirSync } from 'node:fs';
import { Accessor, NodeIO } from '@gltf-transform/core';
import { ALL_EXTENSIONS } from '@gltf-transform/extensions';
import { transformMesh } from '@gltf-transform/functions';

const [cornell, out] = process.argv.slice(2);
if (!cornell || !out) {
  console.error('usage: node make_scenes.mjs CORNELL.gltf OUT_DIR');
  process.exit(2);
}
mkdirSync(out, { recursive: true });
const io = new NodeIO().registerExtensions(ALL_EXTENSIONS);

await io.write(`${out}/cornell.glb`, await io.read(cornell));

const doc = await io.read(cornell);
const root = doc.getRoot();
const scene = root.getDefaultScene() || root.listScenes()[0];
const white = root.listMaterials().find((m) => m.getName() === 'white');
const buffer = root.listBuffers()[0].setURI('nested.bin');

// The bumps: 6 x 6 cells, two triangles each, every triangle with its own three vertices.
const n = 6;
const height = (i, j) => 0.004 + 0.012 * (((i * 7 + j * 13) % 5) / 4);
const corner = (i, j) => [0.35 + (0.15 * i) / n, height(i, j), 0.05 + (0.15 * j) / n];
const pos = [];
for (let i = 0; i < n; i++)
  for (let j = 0; j < n; j++) {
    const a = corner(i, j), b = corner(i + 1, j), c = corner(i + 1, j + 1), d = corner(i, j + 1);
    // Counter-clockwise seen from above (+y).
    pos.push(...a, ...d, ...c, ...a, ...c, ...b);
  }
const bumpsPrim = doc
  .createPrimitive()
  .setMaterial(white)
  .setAttribute('POSITION', doc.createAccessor('bumps_position', buffer).setType(Accessor.Type.VEC3).setArray(new Float32Array(pos)));
const bumps = doc.createNode('bumps').setMesh(doc.createMesh('bumps').addPrimitive(bumpsPrim));
scene.addChild(bumps);

// The white material's texture, and a TEXCOORD_0 on every primitive that uses it.
const png = solidPNG(8, 8, [255, 255, 255]);
white.setBaseColorTexture(doc.createTexture('white').setImage(png).setMimeType('image/png').setURI('white.png'));
for (const mesh of root.listMeshes())
  for (const prim of mesh.listPrimitives()) {
    if (prim.getMaterial() !== white) continue;
    const count = prim.getAttribute('POSITION').getCount();
    const uv = new Float32Array(count * 2).fill(0.5);
    prim.setAttribute('TEXCOORD_0', doc.createAccessor('', buffer).setType(Accessor.Type.VEC2).setArray(uv));
  }

// The parent: world = T R S applied to local; children hold the inverse. The mesh nodes are
// made anew after it, so that the nodes' order is camera, room, then the meshes: when flatten
// and prune remove the room, every baked node's index changes.
const c = Math.cos(Math.PI / 6), s = Math.sin(Math.PI / 6);
const room = doc.createNode('room').setTranslation([0.3, 0.05, -0.2]).setRotation([0, s, 0, c]).setScale([-1.25, 1.25, 1.25]);
const inverse = invert(room.getMatrix());
for (const node of scene.listChildren()) {
  if (!node.getMesh()) continue;
  transformMesh(node.getMesh(), inverse);
  room.addChild(doc.createNode(node.getName()).setMesh(node.getMesh()).setMatrix(node.getMatrix()));
  node.dispose();
}
scene.addChild(room);
await io.write(`${out}/nested.gltf`, doc);

function invert(m) {
  // Affine 4x4, column-major: inverse of the linear part (cofactors), then the translation.
  const a = [m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]];
  const det = a[0] * (a[4] * a[8] - a[7] * a[5]) - a[3] * (a[1] * a[8] - a[7] * a[2]) + a[6] * (a[1] * a[5] - a[4] * a[2]);
  const inv = [
    (a[4] * a[8] - a[5] * a[7]) / det, (a[2] * a[7] - a[1] * a[8]) / det, (a[1] * a[5] - a[2] * a[4]) / det,
    (a[5] * a[6] - a[3] * a[8]) / det, (a[0] * a[8] - a[2] * a[6]) / det, (a[2] * a[3] - a[0] * a[5]) / det,
    (a[3] * a[7] - a[4] * a[6]) / det, (a[1] * a[6] - a[0] * a[7]) / det, (a[0] * a[4] - a[1] * a[3]) / det,
  ];
  const t = [m[12], m[13], m[14]];
  const it = [0, 1, 2].map((r) => -(inv[r] * t[0] + inv[3 + r] * t[1] + inv[6 + r] * t[2]));
  return [inv[0], inv[1], inv[2], 0, inv[3], inv[4], inv[5], 0, inv[6], inv[7], inv[8], 0, it[0], it[1], it[2], 1];
}

function solidPNG(w, h, rgb) {
  const crcTable = Array.from({ length: 256 }, (_, k) => {
    let c = k;
    for (let i = 0; i < 8; i++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    return c >>> 0;
  });
  const crc = (bytes) => {
    let c = 0xffffffff;
    for (const b of bytes) c = crcTable[(c ^ b) & 0xff] ^ (c >>> 8);
    return (c ^ 0xffffffff) >>> 0;
  };
  const chunk = (type, data) => {
    const body = Buffer.concat([Buffer.from(type, 'ascii'), data]);
    const len = Buffer.alloc(4);
    len.writeUInt32BE(data.length);
    const sum = Buffer.alloc(4);
    sum.writeUInt32BE(crc(body));
    return Buffer.concat([len, body, sum]);
  };
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(w, 0);
  ihdr.writeUInt32BE(h, 4);
  ihdr[8] = 8; // bit depth
  ihdr[9] = 2; // RGB
  const rows = Buffer.alloc(h * (1 + 3 * w));
  for (let y = 0; y < h; y++)
    for (let x = 0; x < w; x++) rows.set(rgb, y * (1 + 3 * w) + 1 + 3 * x);
  const sig = Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);
  return new Uint8Array(Buffer.concat([sig, chunk('IHDR', ihdr), chunk('IDAT', deflateSync(rows)), chunk('IEND', Buffer.alloc(0))]));
}
