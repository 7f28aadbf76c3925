// meshopt-lossless.mjs: writes IN again with every accessor's bufferView
// compressed by EXT_meshopt_compression (required, with a fallback buffer)
// and nothing else changed: no quantization, no reordering, no filters, so
// an importer must read back the same numbers. (`gltf-transform meshopt`
// always quantizes first.) For the radm tests (tests/gltf).
//
//   node tools/node/meshopt-lossless.mjs IN.gltf|IN.glb OUT.gltf|OUT.glb
import process from 'node:process';
import { NodeIO } from '@gltf-transform/core';
import { ALL_EXTENSIONS, EXTMeshoptCompression } from '@gltf-transform/extensions';
import { MeshoptDecoder, MeshoptEncoder } from 'meshoptimizer';

if (process.argv.length !== 4) {
  process.stderr.write('usage: node tools/node/meshopt-lossless.mjs IN OUT\n');
  process.exit(2);
}
await MeshoptEncoder.ready;
await MeshoptDecoder.ready;
const io = new NodeIO()
  .registerExtensions(ALL_EXTENSIONS)
  .registerDependencies({ 'meshopt.encoder': MeshoptEncoder, 'meshopt.decoder': MeshoptDecoder });
const doc = await io.read(process.argv[2]);
doc.createExtension(EXTMeshoptCompression)
  .setRequired(true)
  .setEncoderOptions({ method: EXTMeshoptCompression.EncoderMethod.QUANTIZE });
await io.write(process.argv[3], doc);
