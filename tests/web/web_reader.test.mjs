// web_reader: runtime/web/radm-reader.js against the C library (tests/web/CMakeLists.txt).
// Every golden file of tests/data/radm and the baked fixtures: the C verdict (radm_parse through
// radm_test_web_ref dump) and the JavaScript one agree (a file the C library refuses is refused
// with a RadmError of the same spec section), and on the files it accepts every decoded entry is
// the C library's radm_decode_entry bit for bit, with the same header fields and permutation.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { createHash } from 'node:crypto';
import fs from 'node:fs';
import path from 'node:path';

const root = process.env.RADM_SOURCE_ROOT;
const { parseRadm, decodeAll, decodeEntry, crc32, RadmError } = await import(path.join(root, 'runtime/web/radm-reader.js'));
const work = process.env.WORK;
fs.mkdirSync(work, { recursive: true });

const f32 = (buf) => new Float32Array(buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.length));
function cDump(file) {
  const out = path.join(work, path.basename(file) + '.f32');
  try {
    const json = execFileSync(process.env.RADM_WEB_REF, ['dump', file, out], { encoding: 'utf8' });
    return { ok: true, info: JSON.parse(json), entries: f32(fs.readFileSync(out)) };
  } catch (e) {
    if (e.status !== 1) throw e;
    return { ok: false, line: e.stdout.trim() };
  }
}

const golden = fs.readdirSync(path.join(process.env.RADM_TEST_DATA, 'radm')).filter((f) => f.endsWith('.radm')).sort()
  .map((f) => path.join(process.env.RADM_TEST_DATA, 'radm', f));
const fixtures = ['cornell.radm', 'cornell-small.radm'].map((f) => path.join(process.env.RADM_FIXTURES, f));
for (const f of fixtures) assert.ok(fs.existsSync(f), `${f} is missing (the fixture_bake_cornell tests make it)`);

test('CRC-32 check value (SPEC 4.3)', () => {
  assert.equal(crc32(new TextEncoder().encode('123456789')), 0xcbf43926);
});

let accepted = 0, refused = 0, entries = 0;
for (const file of [...golden, ...fixtures]) {
  test(path.basename(file), () => {
    const c = cDump(file);
    const bytes = fs.readFileSync(file);
    let asset = null, error = null;
    try { asset = parseRadm(bytes, path.basename(file)); } catch (e) { error = e; }
    if (!c.ok) {
      assert.ok(error instanceof RadmError, `C refuses (${c.line}); JavaScript accepts`);
      const spec = /\(spec ([0-9a-z.]+)\)/.exec(c.line);
      assert.ok(spec, `no spec section in the C error: ${c.line}`);
      assert.equal(error.spec, spec[1], `C: ${c.line}\nJS: ${error.message}`);
      assert.match(error.message, new RegExp(`^${path.basename(file)}: .* \\(${error.problem}, spec ${error.spec}\\)$`));
      refused++;
      return;
    }
    assert.equal(error, null, `C accepts; JavaScript refuses: ${error && error.message}`);
    const m = asset.meta, i = c.info;
    assert.deepEqual([m.patchCount, m.matrixSize, m.channelCount, m.bounces, m.feed, m.transfer, m.bc1Decoder, m.tileSize],
                     [i.N, i.M, i.C, i.bounces, i.feed, i.transfer, i.bc1, i.tile]);
    assert.equal(asset.tiles, i.tiles);
    assert.deepEqual(m.gridDims, i.dims);
    assert.equal(Math.fround(m.voxelSize), Math.fround(i.voxel));
    assert.equal(asset.sparse ? asset.sparse.nnz : 0, i.nnz);
    assert.equal(asset.emitter ? asset.emitter.count : 0, i.emitters);
    assert.equal(asset.receivers ? asset.receivers.count : 0, i.receivers);
    assert.equal(asset.receivers ? asset.receivers.entries : 0, i.receiver_entries);
    assert.equal(Object.keys(asset.stats).length, i.stats);
    assert.equal(asset.sections.length, i.sections);
    assert.deepEqual(Array.from(asset.perm), i.perm);
    const js = decodeAll(asset);
    assert.equal(js.length, c.entries.length);
    const a = new Uint32Array(js.buffer), b = new Uint32Array(c.entries.buffer);
    let differ = 0, first = -1;
    for (let k = 0; k < a.length; k++) if (a[k] !== b[k]) { if (first < 0) first = k; differ++; }
    const C = m.channelCount, M = m.matrixSize;
    assert.equal(differ, 0, `${differ} of ${a.length} entries differ from radm_decode_entry; first at storage ` +
      `(${Math.floor(first / C / M)}, ${Math.floor(first / C) % M}, ${first % C}): JS ${js[first]}, C ${c.entries[first]}`);
    // the one-entry path agrees with the whole-image decode (a sample of entries)
    for (let k = 0; k < Math.min(a.length, 4096); k += 7) {
      const r = Math.floor(k / C / M), col = Math.floor(k / C) % M, ch = k % C;
      assert.equal(decodeEntry(asset, r, col, ch), js[k]);
    }
    accepted++;
    entries += a.length;
  });
}

test('a corrupted byte anywhere is refused with its place', () => {
  const bytes = new Uint8Array(fs.readFileSync(fixtures[1]));
  for (const at of [3, 70, 200, bytes.length >> 1, bytes.length - 100]) {
    const copy = bytes.slice();
    copy[at] ^= 0x10;
    assert.throws(() => parseRadm(copy, 'bad.radm'), (e) => e instanceof RadmError && /^bad\.radm: .* at byte \d+: /.test(e.message));
  }
  assert.throws(() => parseRadm(bytes.subarray(0, bytes.length - 64), 'cut.radm'), /cut\.radm: header at byte 32: .*truncated.*file-size/);
});

test('the embedded radm_indirect() is the installed include', async () => {
  const { RADM_INDIRECT_GLSL } = await import(path.join(root, 'runtime/web/radm-webgl.js'));
  const installed = fs.readFileSync(path.join(root, 'runtime/include/radm/radm_indirect.glsl'), 'utf8');
  const code = installed.split('\n').filter((l) => !l.startsWith('//')).join('\n');
  assert.equal(RADM_INDIRECT_GLSL.trim(), code.trim());
});

test('SHA-256 of the plugin is the standard one', async () => {
  // GLTFRadmPlugin imports three; its sha256Hex is plain code: load it without three
  const src = fs.readFileSync(path.join(root, 'runtime/web/GLTFRadmPlugin.js'), 'utf8');
  const body = src.slice(src.indexOf('export function sha256Hex'), src.indexOf('/** The loaded transfer'));
  const sha256Hex = new Function(body.replace('export ', '') + '\nreturn sha256Hex;')();
  for (const n of [0, 1, 55, 56, 63, 64, 65, 1000]) {
    const data = new Uint8Array(n).map((_, k) => (k * 31 + 7) & 255);
    assert.equal(sha256Hex(data), createHash('sha256').update(data).digest('hex'), `${n} bytes`);
  }
  const f = fs.readFileSync(fixtures[0]);
  assert.equal(sha256Hex(new Uint8Array(f)), createHash('sha256').update(f).digest('hex'));
});

test('summary', () => {
  console.log(`web_reader: ${accepted} files accepted (${entries} entries, all bit-identical to radm_decode_entry), ` +
              `${refused} refused as the C library refuses them`);
  assert.ok(accepted >= 5 && refused >= 25);
});
