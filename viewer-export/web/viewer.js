// The semexp offline viewer: every layer is an embedded GLB (base64 in a script element),
// parsed by three's GLTFLoader; layers toggle by kind, and a slider picks the time.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const KIND_LABELS = {
  background: 'background mesh',
  objects: 'objects',
  path: 'MAV path',
  candidates: 'planned candidates',
  ground_truth: 'ground truth',
};

function decodeBase64(text) {
  const bin = atob(text.trim());
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
  return bytes.buffer;
}

function parseGlb(loader, buffer) {
  return new Promise((resolve, reject) => loader.parse(buffer, '', resolve, reject));
}

async function main() {
  const data = JSON.parse(document.getElementById('semexp-data').textContent);
  document.getElementById('title').textContent = data.title;

  const canvas = document.getElementById('view');
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(window.innerWidth, window.innerHeight, false);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x20242b);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x606060, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.2);
  sun.position.set(3, -2, 6);
  scene.add(sun);

  const camera = new THREE.PerspectiveCamera(50, window.innerWidth / window.innerHeight, 0.01, 500);
  camera.up.set(0, 0, 1);  // the world is Z-up
  const controls = new OrbitControls(camera, canvas);

  const loader = new GLTFLoader();
  const loaded = [];
  let vertices = 0;
  for (const layer of data.layers) {
    const blob = document.getElementById(layer.blob);
    if (!blob) throw new Error('missing embedded mesh ' + layer.blob);
    const object = (await parseGlb(loader, decodeBase64(blob.textContent))).scene;
    object.rotation.x = Math.PI / 2;  // glTF is Y-up: back into the Z-up world
    object.updateMatrixWorld(true);
    object.traverse((o) => {
      if (o.geometry && o.geometry.attributes.position) vertices += o.geometry.attributes.position.count;
    });
    scene.add(object);
    loaded.push({ layer, object });
  }

  const kinds = [...new Set(data.layers.map((l) => l.kind))];
  const visibleKinds = {};
  const onlyGroundTruth = kinds.length === 1 && kinds[0] === 'ground_truth';
  const layersDiv = document.getElementById('layers');
  for (const kind of kinds) {
    visibleKinds[kind] = kind !== 'ground_truth' || onlyGroundTruth;
    const label = document.createElement('label');
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.checked = visibleKinds[kind];
    box.dataset.kind = kind;
    box.addEventListener('change', () => { visibleKinds[kind] = box.checked; update(); });
    label.appendChild(box);
    label.appendChild(document.createTextNode(' ' + (KIND_LABELS[kind] || kind)));
    layersDiv.appendChild(label);
  }

  let timeIndex = Math.max(0, data.times_s.length - 1);
  const slider = document.getElementById('slider');
  const timeLabel = document.getElementById('time-label');
  if (data.times_s.length > 1) {
    document.getElementById('time').hidden = false;
    slider.max = String(data.times_s.length - 1);
    slider.value = String(timeIndex);
    slider.addEventListener('input', () => { timeIndex = Number(slider.value); update(); });
  }

  if (data.legend) {
    document.getElementById('legend').hidden = false;
    const stops = data.legend.stops.map((s) => `rgb(${s.rgb.join(',')}) ${(100 * s.t).toFixed(0)}%`);
    document.getElementById('legend-bar').style.background = `linear-gradient(to right, ${stops.join(', ')})`;
    document.getElementById('legend-min').textContent = data.legend.min.toFixed(2) + ' m';
    document.getElementById('legend-max').textContent = data.legend.max.toFixed(2) + ' m';
  }

  function render() { renderer.render(scene, camera); }

  function update() {
    for (const { layer, object } of loaded) {
      const atTime = layer.time_index === undefined || layer.time_index === timeIndex;
      object.visible = visibleKinds[layer.kind] && atTime;
    }
    if (data.times_s.length > 0) {
      timeLabel.textContent = `t = ${data.times_s[timeIndex].toFixed(2)} s (${timeIndex + 1} of ${data.times_s.length})`;
    }
    render();
  }
  update();

  // Frame what is visible (everything if nothing is).
  const box = new THREE.Box3();
  for (const { object } of loaded) if (object.visible) box.expandByObject(object);
  if (box.isEmpty()) for (const { object } of loaded) box.expandByObject(object);
  if (box.isEmpty()) box.set(new THREE.Vector3(-1, -1, -1), new THREE.Vector3(1, 1, 1));
  const centre = box.getCenter(new THREE.Vector3());
  const radius = Math.max(box.getSize(new THREE.Vector3()).length() / 2, 0.1);
  const dist = radius / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2));
  camera.position.copy(centre).add(new THREE.Vector3(0.55, -0.65, 0.55).normalize().multiplyScalar(dist));
  camera.near = dist / 100;
  camera.far = dist * 10;
  camera.updateProjectionMatrix();
  controls.target.copy(centre);
  controls.update();

  window.addEventListener('resize', () => {
    camera.aspect = window.innerWidth / window.innerHeight;
    camera.updateProjectionMatrix();
    renderer.setSize(window.innerWidth, window.innerHeight, false);
    render();
  });
  // Render on demand (no animation loop): cheap on laptops and in headless test browsers.
  controls.addEventListener('change', render);
  render();

  document.getElementById('status').textContent =
    `${loaded.length} layers, ${vertices} vertices, ${data.times_s.length} times`;
  if (window.semexpErrors.length === 0) document.title = 'ready';
}

main().catch((e) => window.semexpReportError(e && e.message ? e.message : e));
