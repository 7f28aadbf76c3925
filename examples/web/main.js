// The radm web viewer (index.html): three.js + GLTFRadmPlugin (runtime/web). Direct light is
// three.js's own point light (with a shadow map); the indirect light is the .radm's, fed each
// frame with the per-patch direct light of the same point light (radm-direct.js), as `radm view`
// does. Pixels show radm's unit (pi x radiance, what `radm render` writes) times ?exposure.
//
// ?mode=test (tests/web/web_browser.mjs): no animation; window.radmTest drives the page.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { GLTFRadmPlugin } from '../../runtime/web/GLTFRadmPlugin.js';

const params = new URLSearchParams(location.search);
const sceneUrl = params.get('scene') || 'cornell-baked.glb';
const exposure = Number(params.get('exposure') || '1');
const testMode = params.get('mode') === 'test';
const width = Number(params.get('width') || (testMode ? 256 : innerWidth));
const height = Number(params.get('height') || (testMode ? 256 : innerHeight));
const info = document.getElementById('info');
if (testMode) document.getElementById('bar').style.display = 'none'; // the canvas alone in screenshots
window.radmStatus = { state: 'loading' };

function showError(message) {
  const box = document.getElementById('error');
  box.textContent = `Cannot show ${sceneUrl}:\n${message}`;
  box.style.display = 'block';
  info.textContent = 'error';
  window.radmStatus = { state: 'error', message };
}
addEventListener('error', (e) => showError(e.message));
addEventListener('unhandledrejection', (e) => showError(String(e.reason && e.reason.message || e.reason)));

const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setSize(width, height);
renderer.outputColorSpace = THREE.SRGBColorSpace;
// three.js shades radiance; radm's images are pi x radiance: a linear exposure of pi x ?exposure
// then the sRGB encoding is what `radm render --exposure X` writes to a PNG.
renderer.toneMapping = THREE.LinearToneMapping;
renderer.toneMappingExposure = Math.PI * exposure;
renderer.shadowMap.enabled = true;
renderer.shadowMap.type = THREE.PCFSoftShadowMap;
document.body.appendChild(renderer.domElement);

const loader = new GLTFLoader();
loader.register((parser) => new GLTFRadmPlugin(parser, { renderer }));

async function main() {
  const gltf = await loader.loadAsync(sceneUrl);
  const radm = gltf.userData.radm;
  if (!radm) throw new Error(`${sceneUrl} has no RADM_radiosity_transfer extension (bake it with radm bake)`);
  const scene = gltf.scene;
  scene.updateMatrixWorld(true);
  const box = new THREE.Box3().setFromObject(scene);
  const size = box.getSize(new THREE.Vector3()), centre = box.getCenter(new THREE.Vector3());
  let camera = gltf.cameras[0];
  if (!camera) {
    camera = new THREE.PerspectiveCamera(50, 1, size.length() / 1000, size.length() * 10);
    camera.position.copy(centre).add(new THREE.Vector3(0, 0, size.length()));
    camera.lookAt(centre);
    scene.add(camera);
  }
  camera.aspect = width / height;
  camera.updateProjectionMatrix();
  scene.traverse((o) => { if (o.isMesh) { o.castShadow = true; o.receiveShadow = true; } });

  const light = new THREE.PointLight(0xffffff, Number(params.get('intensity') || '0.05'), 0, 2);
  light.castShadow = true;
  light.shadow.mapSize.set(1024, 1024);
  light.shadow.camera.near = size.length() / 500;
  light.shadow.camera.far = size.length() * 2;
  light.shadow.bias = -0.0005;
  scene.add(light);
  const lightAt = (t) => new THREE.Vector3(centre.x + 0.3 * size.x * Math.cos(t), box.min.y + 0.7 * size.y,
                                           centre.z + 0.3 * size.z * Math.sin(t));
  const r = radm.runtime;
  const rules = ['none of the four', 'd3d10', 'nvidia', 'amd', 'mesa'];
  const summary = `${radm.asset.meta.patchCount} patches; BC1 rule: file ${rules[r.fileRule]}, browser ` +
                  `${rules[r.driverRule]}${r.decodesInShader ? ' (decoded in the shader)' : ''}`;
  info.textContent = summary;

  const rendererName = () => {
    const gl = renderer.getContext(), d = gl.getExtension('WEBGL_debug_renderer_info');
    return gl.getParameter(d ? d.UNMASKED_RENDERER_WEBGL : gl.RENDERER);
  };
  if (testMode) {
    window.radmTest = {
      info: () => ({ patches: radm.asset.meta.patchCount, fileRule: r.fileRule, driverRule: r.driverRule,
                     decodesInShader: r.decodesInShader, probeMismatch: r.probeMismatch, summary,
                     renderer: rendererName() }),
      // B per patch for a direct light D (both N x 3, patch order)
      solve: (direct) => { radm.update(Float32Array.from(direct)); return Array.from(radm.readRadiosity()); },
      // the indirect light alone, as `radm render` minus `radm render --direct-only` shows it
      indirectOnly: (direct) => {
        scene.remove(light);
        scene.traverse((o) => {
          if (!o.isMesh) return;
          for (const m of Array.isArray(o.material) ? o.material : [o.material]) if (m.emissive) m.emissive.setRGB(0, 0, 0);
        });
        radm.update(Float32Array.from(direct));
        renderer.render(scene, camera);
        return true;
      },
    };
    renderer.render(scene, camera);
    window.radmStatus = { state: 'ready' };
    return;
  }

  const indirect = document.getElementById('indirect'), move = document.getElementById('move');
  indirect.addEventListener('change', () => radm.setIndirect(indirect.checked));
  let t = 0, last = performance.now();
  renderer.setAnimationLoop((now) => {
    if (move.checked) t += (now - last) / 2000;
    last = now;
    light.position.copy(lightAt(t));
    const p = light.position;
    radm.updateLights([{ position: [p.x, p.y, p.z], color: [1, 1, 1], intensity: light.intensity }]);
    renderer.render(scene, camera);
  });
  addEventListener('resize', () => {
    renderer.setSize(innerWidth, innerHeight);
    camera.aspect = innerWidth / innerHeight;
    camera.updateProjectionMatrix();
  });
  window.radmStatus = { state: 'ready' };
}

main().catch((e) => showError(e && e.message ? e.message : String(e)));
