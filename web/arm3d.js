// The arm in 3D with three.js: the board and its tags, the blocks of the world model as cubes, the
// links through the chain's points (forward kinematics at the measured joints, done by the
// daemon) and the commanded pose as a ghost. World frame, millimetres, z up.

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const kBlockColours = { red: 0xe53935, orange: 0xfb8c00, yellow: 0xfdd835, green: 0x43a047,
  blue: 0x1e88e5, violet: 0x8e24aa, purple: 0x8e24aa, pink: 0xf48fb1, unknown: 0xbdbdbd };
const kLinkRadius = [28, 22, 20, 18, 16, 14, 10]; // mm: base column, then out along the chain

export function start(container, onRender) {
  const width = container.clientWidth || 600;
  const height = container.clientHeight || 420;
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setSize(width, height);
  container.replaceChildren(renderer.domElement);

  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x0d1117);
  const camera = new THREE.PerspectiveCamera(45, width / height, 10, 5000);
  camera.up.set(0, 0, 1);
  camera.position.set(0, -520, 460);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.set(0, 130, 90);
  controls.update();
  scene.add(new THREE.HemisphereLight(0xffffff, 0x303030, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.5);
  sun.position.set(300, -400, 900);
  scene.add(sun);

  const boardGroup = new THREE.Group();
  const blockGroup = new THREE.Group();
  scene.add(boardGroup, blockGroup);
  const measured = chain(new THREE.MeshStandardMaterial({ color: 0xff8a3d, metalness: 0.2, roughness: 0.6 }));
  const commanded = chain(new THREE.MeshStandardMaterial({ color: 0x58a6ff, transparent: true, opacity: 0.25, depthWrite: false }));
  scene.add(measured.group, commanded.group);
  let boardKey = '';

  // Drawn on the next animation frame, at most one frame per 4 times the last one took: without a
  // GPU (software WebGL) a frame can take 50 ms, and the rest of the page needs the thread too.
  let pending = false;
  let last = 0;
  let cost = 0;
  function draw(now) {
    if (now - last < Math.max(50, 4 * cost)) {
      requestAnimationFrame(draw);
      return;
    }
    pending = false;
    last = now;
    renderer.render(scene, camera);
    cost = performance.now() - now;
    onRender();
  }
  function render() {
    if (pending) return;
    pending = true;
    requestAnimationFrame(draw);
  }
  controls.addEventListener('change', render);
  render();

  return {
    // The chain's points: {measured: [[x, y, z], ...], commanded: [...]}.
    arm(chain_mm) {
      measured.set(chain_mm.measured);
      commanded.set(chain_mm.commanded);
      render();
    },
    // The board, its tags and the blocks, from a camera view message.
    scene(view) {
      const key = JSON.stringify(view.board);
      if (key !== boardKey) {
        boardKey = key;
        boardGroup.clear();
        const [x0, x1] = view.board.x_mm;
        const [y0, y1] = view.board.y_mm;
        const board = new THREE.Mesh(new THREE.BoxGeometry(x1 - x0, y1 - y0, 6),
          new THREE.MeshStandardMaterial({ color: 0xd7d2c8 }));
        board.position.set((x0 + x1) / 2, (y0 + y1) / 2, -3);
        boardGroup.add(board);
        for (const t of view.board.tags) {
          const xs = t.corners_mm.map((c) => c[0]);
          const ys = t.corners_mm.map((c) => c[1]);
          const side = Math.max(...xs) - Math.min(...xs);
          const tag = new THREE.Mesh(new THREE.BoxGeometry(side, side, 1),
            new THREE.MeshStandardMaterial({ color: 0x111111 }));
          tag.position.set(xs.reduce((a, b) => a + b) / 4, ys.reduce((a, b) => a + b) / 4, 0.5);
          boardGroup.add(tag);
        }
      }
      blockGroup.clear();
      for (const b of view.blocks) {
        const side = b.side_m * 1e3;
        const cube = new THREE.Mesh(new THREE.BoxGeometry(side, side, side),
          new THREE.MeshStandardMaterial({ color: kBlockColours[b.colour] ?? 0xbdbdbd,
                                           transparent: b.hidden, opacity: b.hidden ? 0.5 : 1 }));
        const [x, y, z] = b.top_centre_m.map((c) => c * 1e3);
        cube.position.set(x, y, z - side / 2);
        cube.rotation.z = b.yaw_rad;
        blockGroup.add(cube);
      }
      render();
    },
  };
}

// Cylinders between consecutive points and spheres at the joints, moved in place each update.
function chain(material) {
  const group = new THREE.Group();
  const links = [];
  const joints = [];
  const up = new THREE.Vector3(0, 1, 0);
  return {
    group,
    set(points) {
      while (links.length < points.length - 1) {
        const r = kLinkRadius[Math.min(links.length, kLinkRadius.length - 1)];
        const link = new THREE.Mesh(new THREE.CylinderGeometry(r, r, 1, 20), material);
        const joint = new THREE.Mesh(new THREE.SphereGeometry(r * 1.15, 20, 12), material);
        links.push(link); joints.push(joint);
        group.add(link, joint);
      }
      for (let i = 0; i + 1 < points.length; ++i) {
        const a = new THREE.Vector3(...points[i]);
        const b = new THREE.Vector3(...points[i + 1]);
        const d = b.clone().sub(a);
        const length = Math.max(d.length(), 0.1);
        links[i].scale.set(1, length, 1);
        links[i].position.copy(a).add(b).multiplyScalar(0.5);
        links[i].quaternion.setFromUnitVectors(up, d.normalize());
        joints[i].position.copy(b);
      }
    },
  };
}
