// schema_check.cjs SCHEMA_DIR NODE_MODULES BAKED...: the extension's JSON
// schema (ajv, draft-07) accepts its example and the extension objects that
// radm_gltf_write_baked wrote, and rejects broken variants. Exit 1 on any
// unexpected outcome.
'use strict';
const fs = require('fs');
const path = require('path');
const [schemaDir, nodeModules, ...baked] = process.argv.slice(2);
const Ajv = require(path.resolve(nodeModules, 'ajv'));
const ajv = new Ajv({ allErrors: true });
// The two core glTF schemas the extension refers to, reduced to what they
// say about an extension object.
ajv.addSchema({ $id: 'glTFProperty.schema.json', type: 'object',
                properties: { extensions: { type: 'object' }, extras: {} } });
ajv.addSchema({ $id: 'glTFid.schema.json', type: 'integer', minimum: 0 });
const schema = JSON.parse(fs.readFileSync(path.join(schemaDir, 'glTF.RADM_radiosity_transfer.schema.json')));
const validate = ajv.compile(schema);
let bad = 0;
function expect(name, obj, ok) {
  const got = validate(obj);
  if (got !== ok) {
    bad++;
    console.log(`${name}: expected ${ok ? 'valid' : 'invalid'}, got ${got ? 'valid' : ajv.errorsText(validate.errors)}`);
  } else {
    console.log(`${name}: ${ok ? 'valid' : 'invalid'} as expected`);
  }
}
const example = JSON.parse(fs.readFileSync(path.join(schemaDir, 'glTF.RADM_radiosity_transfer.example.json')));
expect('example', example, true);
function extOf(file) {
  const b = fs.readFileSync(file);
  let text;
  if (b.slice(0, 4).toString() === 'glTF') text = b.slice(20, 20 + b.readUInt32LE(12)).toString();
  else text = b.toString();
  return JSON.parse(text).extensions.RADM_radiosity_transfer;
}
for (const f of baked) expect(f, extOf(f), true);
const broken = {
  'no sha256': (e) => { delete e.sha256; },
  'short sha256': (e) => { e.sha256 = 'abc'; },
  'uri and bufferView': (e) => { e.bufferView = 0; e.uri = 'x.radm'; },
  'neither uri nor bufferView': (e) => { delete e.uri; delete e.bufferView; },
  'voxelSize 0': (e) => { e.voxelSize = 0; },
  'gridDims of 2': (e) => { e.gridDims = [1, 1]; },
  'patchCount 0': (e) => { e.patchCount = 0; },
  'negative node': (e) => { e.nodes = [-1]; },
  'repeated node': (e) => { e.nodes = [1, 1]; },
};
for (const [name, change] of Object.entries(broken)) {
  const e = JSON.parse(JSON.stringify(example));
  change(e);
  expect(name, e, false);
}
process.exit(bad ? 1 : 0);
