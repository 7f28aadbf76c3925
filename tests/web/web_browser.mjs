// web_browser: examples/web in headless Chromium (Debian's chromium, driven by playwright-core
// from tools/node; no browser is downloaded), on a Cornell box baked here:
//   1. the page loads the baked glb (GLTFRadmPlugin; the .radm beside it, by the extension's uri);
//   2. the browser's per-patch radiosity (WebGL 2, read back as float32) equals the CPU runtime's
//      (radm_test_web_ref light) for the same direct light, the one `radm render` feeds, within
//      1e-4 relative RMS;
//   3. a screenshot of the indirect light alone equals `radm render` minus `radm render
//      --direct-only` of the same view (radm_test_web_ref compare) within REL_L1_MAX (below);
//   4. a corrupted .radm (a flipped byte: the SHA-256 check; a flipped byte with the extension's
//      sha256 made to match: the container's CRC check naming the section and byte) shows an
//      error on the page, not a blank page.
// Chromium runs with --use-angle=swiftshader (WebGL 2 on the CPU, with S3TC and float targets).
import { chromium } from '../../tools/node/node_modules/playwright-core/index.mjs';
import { execFileSync } from 'node:child_process';
import { createHash } from 'node:crypto';
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';

// The screenshot's tolerance: sum |browser - radm render| / sum radm render over the pixels (linear
// light, after the 8-bit sRGB encoding), the emitter and pixels the PNG clamps left out. What differs
// by design: the volume is half float in the browser and float on radm render's CPU backend; radm
// render averages sub-pixel samples at edges, the page takes one sample per pixel; the PNG rounds to 8
// bits. Measured 0.018 on SwiftShader (docs/ENGINE.md); 0.05 leaves room for another rasterizer's
// edges, and is far below what a wrong volume, normal, camera, exposure or colour space gives (> 0.2).
const REL_L1_MAX = 0.05;
const RAD_REL_RMS_MAX = 1e-4;
const EXPOSURE = 1;
const CHROMIUM_FLAGS = ['--headless=new', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
                        '--ignore-gpu-blocklist', '--no-sandbox'];

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
const work = path.resolve(args.work);
fs.rmSync(work, { recursive: true, force: true });
fs.mkdirSync(work, { recursive: true });
let failures = 0;
const check = (ok, what) => { console.log(`${ok ? 'ok' : 'FAIL'}: ${what}`); if (!ok) failures++; };
const run = (cmd, a) => execFileSync(cmd, a, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'inherit'] });
const f32 = (file) => { const b = fs.readFileSync(file); return new Float32Array(b.buffer.slice(b.byteOffset, b.byteOffset + b.length)); };
const t0 = Date.now();

// The bake (a glb, the .radm beside it) and a .gltf + .radm copy for the corruption cases.
run(args.radm, ['bake', args.cornell, '-o', path.join(work, 'cornell.glb'), '--patches', '1024', '--quiet']);
fs.mkdirSync(path.join(work, 'gltf'));
run(args.radm, ['bake', args.cornell, '-o', path.join(work, 'gltf', 'cornell.gltf'), '--patches', '300', '--quiet']);
// The same patches with fine receivers (SPEC 11a): the browser's volume is then the receivers' grid.
fs.mkdirSync(path.join(work, 'rcvr'), { recursive: true });
run(args.radm, ['bake', args.cornell, '-o', path.join(work, 'rcvr', 'cornell.glb'), '--patches', '1024',
  '--receivers', '2', '--receiver-rays', '32', '--quiet']);
const light = JSON.parse(run(args.ref, ['light', path.join(work, 'cornell.glb'), work]));
const render = (out, extra, glb = path.join(work, 'cornell.glb')) => run(args.radm, ['render', glb,
  '-o', path.join(work, out), '--backend', 'cpu', '--indirect', 'volume', '--width', '256', '--height', '256',
  '--quiet', ...extra]);
render('render.exr', []);
render('direct.exr', ['--direct-only']);
render('render-rcvr.exr', [], path.join(work, 'rcvr', 'cornell.glb'));

// Corrupted copies: one byte of the .radm flipped (sha256 left: the plugin's hash check), and the
// same with the extension's sha256 updated (the container's own check must name the place).
const gdir = path.join(work, 'gltf');
const gjson = JSON.parse(fs.readFileSync(path.join(gdir, 'cornell.gltf'), 'utf8'));
const radmName = gjson.extensions.RADM_radiosity_transfer.uri;
const radmBytes = fs.readFileSync(path.join(gdir, radmName));
const bad = Buffer.from(radmBytes);
bad[bad.length >> 1] ^= 0x40;
fs.writeFileSync(path.join(gdir, 'bad.radm'), bad);
for (const [name, sha] of [['bad-hash.gltf', gjson.extensions.RADM_radiosity_transfer.sha256],
                           ['bad-crc.gltf', createHash('sha256').update(bad).digest('hex')]]) {
  const g = structuredClone(gjson);
  g.extensions.RADM_radiosity_transfer.uri = 'bad.radm';
  g.extensions.RADM_radiosity_transfer.sha256 = sha;
  fs.writeFileSync(path.join(gdir, name), JSON.stringify(g));
}

// A static server: /repo/ the source tree (the page, runtime/web, tools/node's three), /work/ the bakes.
const types = { '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.json': 'application/json' };
const server = http.createServer((req, res) => {
  const url = new URL(req.url, 'http://x');
  const [, top, ...rest] = decodeURIComponent(url.pathname).split('/');
  const base = top === 'repo' ? path.resolve(args.root) : top === 'work' ? work : null;
  const file = base && path.resolve(base, rest.join('/'));
  if (!file || !file.startsWith(base) || !fs.existsSync(file) || !fs.statSync(file).isFile()) {
    res.writeHead(404);
    res.end('not found');
    return;
  }
  res.writeHead(200, { 'Content-Type': types[path.extname(file)] || 'application/octet-stream' });
  fs.createReadStream(file).pipe(res);
});
await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
const origin = `http://127.0.0.1:${server.address().port}`;

const browser = await chromium.launch({ executablePath: args.chromium, args: CHROMIUM_FLAGS, headless: true });
const tb = Date.now();
async function open(scene) {
  const page = await browser.newPage({ viewport: { width: 256, height: 256 }, deviceScaleFactor: 1 });
  const log = [];
  page.on('console', (m) => log.push(`console.${m.type()}: ${m.text()}`));
  page.on('pageerror', (e) => log.push(`pageerror: ${e.message}`));
  await page.goto(`${origin}/repo/examples/web/index.html?mode=test&exposure=${EXPOSURE}&scene=${encodeURIComponent(scene)}`);
  await page.waitForFunction(() => window.radmStatus && window.radmStatus.state !== 'loading', null, { timeout: 240000 });
  const status = await page.evaluate(() => window.radmStatus);
  return { page, status, log };
}

try {
  // 1. the page loads the bake
  const { page, status, log } = await open('/work/cornell.glb');
  check(status.state === 'ready', `the page loads cornell.glb (${status.message || status.state})`);
  if (status.state !== 'ready') throw new Error(log.join('\n'));
  const info = await page.evaluate(() => window.radmTest.info());
  console.log(`browser: ${info.renderer}; ${info.summary}; probe mismatches per rule ${JSON.stringify(info.probeMismatch.slice(1))}`);

  // 2. per-patch radiosity for the same direct light
  const direct = Array.from(f32(path.join(work, 'direct.f32')));
  const want = f32(path.join(work, 'radiosity.f32'));
  const ts = Date.now();
  const got = await page.evaluate((d) => window.radmTest.solve(d), direct);
  const solveMs = Date.now() - ts;
  let num = 0, den = 0, worst = 0;
  for (let i = 0; i < want.length; i++) {
    num += (got[i] - want[i]) ** 2;
    den += want[i] ** 2;
    if (want[i] > 1e-3) worst = Math.max(worst, Math.abs(got[i] - want[i]) / want[i]);
  }
  const relRms = Math.sqrt(num / den);
  check(got.length === want.length && relRms <= RAD_REL_RMS_MAX,
        `radiosity of ${light.patches} patches: browser vs CPU runtime relative RMS ${relRms.toExponential(3)} ` +
        `(limit ${RAD_REL_RMS_MAX}), worst patch ${worst.toExponential(3)}; solve + read-back ${solveMs} ms`);

  // 3. the indirect light's screenshot against radm render's
  await page.evaluate((d) => window.radmTest.indirectOnly(d), direct);
  const shot = path.join(work, 'browser-indirect.png');
  await page.locator('canvas').screenshot({ path: shot });
  const cmp = JSON.parse(run(args.ref, ['compare', path.join(work, 'render.exr'), path.join(work, 'direct.exr'), shot, String(EXPOSURE)]));
  check(cmp.rel_l1 <= REL_L1_MAX && cmp.pixels > 0.8 * 256 * 256,
        `screenshot vs radm render (indirect light): relative L1 ${cmp.rel_l1.toFixed(4)} (limit ${REL_L1_MAX}), ` +
        `relative RMS ${cmp.rel_rms.toFixed(4)}, mean ratio ${cmp.mean_ratio.toFixed(4)}, ${cmp.pixels} pixels, ` +
        `${cmp.left_out} left out (emitter or clamped)`);
  await page.close();

  // 3b. the same with the receivers' bake: its volume over the fine grid against radm render's
  {
    const r = await open('/work/rcvr/cornell.glb');
    check(r.status.state === 'ready', `the page loads the receivers' bake (${r.status.message || r.status.state})`);
    if (r.status.state !== 'ready') throw new Error(r.log.join('\n'));
    await r.page.evaluate((d) => window.radmTest.indirectOnly(d), direct);
    const rshot = path.join(work, 'browser-indirect-rcvr.png');
    await r.page.locator('canvas').screenshot({ path: rshot });
    const rc = JSON.parse(run(args.ref, ['compare', path.join(work, 'render-rcvr.exr'), path.join(work, 'direct.exr'), rshot,
                                         String(EXPOSURE)]));
    check(rc.rel_l1 <= REL_L1_MAX && rc.pixels > 0.8 * 256 * 256,
          `receivers' bake: screenshot vs radm render (indirect light): relative L1 ${rc.rel_l1.toFixed(4)} ` +
          `(limit ${REL_L1_MAX}), relative RMS ${rc.rel_rms.toFixed(4)}, mean ratio ${rc.mean_ratio.toFixed(4)}`);
    await r.page.close();
  }

  // 4. corrupted files: an error on the page
  for (const [name, expect] of [['bad-hash.gltf', /bad\.radm: SHA-256 differs/],
                                ['bad-crc.gltf', /bad\.radm: section \w+ at byte \d+: payload CRC mismatch \(section-crc, spec 4\.3\)/]]) {
    const c = await open(`/work/gltf/${name}`);
    const shown = await c.page.evaluate(() => {
      const e = document.getElementById('error');
      return { visible: getComputedStyle(e).display !== 'none' && e.getBoundingClientRect().height > 0, text: e.textContent };
    });
    check(c.status.state === 'error' && shown.visible && expect.test(shown.text),
          `${name}: the page shows ${JSON.stringify(shown.text)}`);
    await c.page.screenshot({ path: path.join(work, name.replace('.gltf', '.png')) });
    await c.page.close();
  }
} catch (e) {
  check(false, `the browser test ran: ${e.stack || e}`);
} finally {
  await browser.close();
  server.close();
}
console.log(`web_browser: ${failures ? 'FAILED' : 'passed'} in ${((Date.now() - t0) / 1000).toFixed(1)} s ` +
            `(browser ${((Date.now() - tb) / 1000).toFixed(1)} s); files in ${work}`);
process.exit(failures ? 1 : 0);
