// The robot drawn from its URDF text with urdf-loader (docs/replay.md, "Robot").
// Each link shows, in this order of preference:
//   1. its <visual> geometry: box, cylinder, sphere, or a mesh embedded in the data;
//   2. when a visual mesh is missing (a package:// file not shipped): its <collision>
//      geometry, primitives or embedded meshes;
//   3. when neither gives anything: its inertia box (the uniform box with the link's mass
//      and principal moments, placed at the inertial frame), the bounding shape the URDF
//      itself implies, when no side exceeds MAX_INERTIA_BOX;
//   4. a larger inertia box is skipped and counted (placeholder inertias such as PR2's
//      0.1 kg with I = 0.01 kg m^2 give 0.77 m boxes that would hide the paddles): the
//      link is drawn as a stick figure instead, thin lines from its origin to its child
//      joints and a dot of STICK_DOT m, small whatever the URDF says;
//   5. nothing (a massless frame such as a camera optical frame or a tool point).
// Missing meshes and skipped boxes are counted for the panel, never logged as errors.
import * as THREE from 'three';
import URDFLoader from 'urdf-loader';
import { STLLoader } from 'three/examples/jsm/loaders/STLLoader.js';
import { ColladaLoader } from 'three/examples/jsm/loaders/ColladaLoader.js';
import { OBJLoader } from 'three/examples/jsm/loaders/OBJLoader.js';

function decodeBase64(b64) {
  const bin = atob(b64);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
  return bytes;
}

/** Eigen-decomposition of a symmetric 3x3 matrix (cyclic Jacobi): {values, vectors (columns)}. */
export function symmetricEigen3(a) {
  const A = [a[0].slice(), a[1].slice(), a[2].slice()];
  const V = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
  for (let sweep = 0; sweep < 50; ++sweep) {
    const off = Math.abs(A[0][1]) + Math.abs(A[0][2]) + Math.abs(A[1][2]);
    if (off < 1e-15 * (Math.abs(A[0][0]) + Math.abs(A[1][1]) + Math.abs(A[2][2]) + 1e-300)) break;
    for (const [p, q] of [[0, 1], [0, 2], [1, 2]]) {
      if (A[p][q] === 0) continue;
      const theta = (A[q][q] - A[p][p]) / (2 * A[p][q]);
      const t = Math.sign(theta || 1) / (Math.abs(theta) + Math.sqrt(theta * theta + 1));
      const c = 1 / Math.sqrt(t * t + 1), s = t * c;
      for (let k = 0; k < 3; ++k) {  // A = J^T A J
        const akp = A[k][p], akq = A[k][q];
        A[k][p] = c * akp - s * akq; A[k][q] = s * akp + c * akq;
      }
      for (let k = 0; k < 3; ++k) {
        const apk = A[p][k], aqk = A[q][k];
        A[p][k] = c * apk - s * aqk; A[q][k] = s * apk + c * aqk;
      }
      for (let k = 0; k < 3; ++k) {
        const vkp = V[k][p], vkq = V[k][q];
        V[k][p] = c * vkp - s * vkq; V[k][q] = s * vkp + c * vkq;
      }
    }
  }
  return { values: [A[0][0], A[1][1], A[2][2]], vectors: V };
}

/** Box sides (m) and rotation (columns) of the uniform box with mass m and inertia I. */
export function inertiaBox(mass, I) {
  const { values: d, vectors: V } = symmetricEigen3([
    [I.ixx, I.ixy, I.ixz], [I.ixy, I.iyy, I.iyz], [I.ixz, I.iyz, I.izz]]);
  // I1 = m (b^2 + c^2) / 12 and cyclic: a^2 = 6 (I2 + I3 - I1) / m.
  const side = (i) => Math.sqrt(Math.max(6 * (d[(i + 1) % 3] + d[(i + 2) % 3] - d[i]) / mass, 0));
  return { size: [side(0), side(1), side(2)], axes: V };
}

/** m: an inertia box with a longer side is skipped (docs/replay.md, "Robot"). */
export const MAX_INERTIA_BOX = 0.25;
/** m: radius of the dot at the origin of a link drawn as a stick figure. */
export const STICK_DOT = 0.012;

const fallbackMaterial = new THREE.MeshLambertMaterial({ color: 0x8fa3b8 });
const stickMaterial = new THREE.LineBasicMaterial({ color: 0x5a6878 });
const stickDotMaterial = new THREE.MeshLambertMaterial({ color: 0x5a6878 });
const stickDot = new THREE.SphereGeometry(STICK_DOT, 10, 6);

/** A stick figure for a link without usable geometry: lines to its child joints, a dot. */
function addStick(link) {
  const frame = new THREE.Object3D();
  frame.userData.jugglerFallback = true;
  const pts = [];
  for (const c of link.children)
    if (c.isURDFJoint && c.position.lengthSq() > 0) pts.push(0, 0, 0, c.position.x, c.position.y, c.position.z);
  if (pts.length) {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute(pts, 3));
    frame.add(new THREE.LineSegments(g, stickMaterial));
  }
  frame.add(new THREE.Mesh(stickDot, stickDotMaterial));
  link.add(frame);
}
const collisionMaterial = new THREE.MeshLambertMaterial({ color: 0xb8a38f });

function hasGeometry(obj) {
  let found = false;
  obj.traverse((c) => { if (c.isMesh) found = true; });
  return found;
}

/**
 * Builds the robot. Returns {robot, notes, linkCount, shapes, skipped} where shapes counts
 * how each link is drawn: visual, collision, inertia, stick, none; skipped counts the
 * inertia boxes above MAX_INERTIA_BOX.
 */
export function buildRobot(robotData) {
  const meshes = robotData.meshes || {};
  const missing = new Set(robotData.missing_meshes || []);
  const failed = [];
  const loader = new URDFLoader();
  loader.parseCollision = true;
  loader.packages = (pkg) => 'package://' + pkg;   // keep names as written in the URDF
  loader.workingPath = '';
  loader.loadMeshCb = (path, manager, material, done) => {
    const m = meshes[path];
    if (!m) {
      missing.add(path);
      done(null);                                   // no error: the link falls back
      return;
    }
    try {
      const bytes = decodeBase64(m.base64);
      if (m.format === 'stl') {
        const geom = new STLLoader().parse(bytes.buffer);
        done(new THREE.Mesh(geom, material || new THREE.MeshPhongMaterial()));
      } else if (m.format === 'dae') {
        const dae = new ColladaLoader().parse(new TextDecoder().decode(bytes), '');
        done(dae.scene);
      } else if (m.format === 'obj') {
        done(new OBJLoader().parse(new TextDecoder().decode(bytes)));
      } else {
        failed.push(path);
        done(null);
      }
    } catch (e) {
      failed.push(path);
      done(null);
    }
  };
  const robot = loader.parse(robotData.urdf);
  const shapes = { visual: 0, collision: 0, inertia: 0, stick: 0, none: 0 };
  let skipped = 0, largest = 0;   // inertia boxes above MAX_INERTIA_BOX, and the largest side of those
  const links = Object.values(robot.links);
  for (const link of links) {
    const visuals = link.children.filter((c) => c.isURDFVisual);
    const colliders = link.children.filter((c) => c.isURDFCollider);
    const visualOk = visuals.length > 0 && visuals.every(hasGeometry);
    for (const c of colliders) c.visible = false;
    if (visualOk) { shapes.visual++; link.userData.drawnAs = 'visual'; continue; }
    const drawable = colliders.filter(hasGeometry);
    if (drawable.length) {
      for (const c of drawable) {
        c.visible = true;
        c.traverse((o) => { if (o.isMesh) o.material = collisionMaterial; });
      }
      shapes.collision++; link.userData.drawnAs = 'collision';
      continue;
    }
    const inert = link.inertial;
    if (inert && inert.mass > 0) {
      const box = inertiaBox(inert.mass, inert.inertia);
      const side = Math.max(...box.size);
      if (side > MAX_INERTIA_BOX) {
        skipped++; largest = Math.max(largest, side);
        addStick(link);
        shapes.stick++; link.userData.drawnAs = 'stick';
        continue;
      }
      if (box.size.every((s) => s > 1e-4)) {
        const mesh = new THREE.Mesh(new THREE.BoxGeometry(box.size[0], box.size[1], box.size[2]), fallbackMaterial);
        const frame = new THREE.Object3D();
        const [x, y, z] = inert.origin.xyz || [0, 0, 0];
        const [r, p, w] = inert.origin.rpy || [0, 0, 0];
        frame.position.set(x, y, z);
        frame.rotation.set(r, p, w, 'ZYX');   // URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll)
        const V = box.axes;
        const m = new THREE.Matrix4().set(
          V[0][0], V[0][1], V[0][2], 0, V[1][0], V[1][1], V[1][2], 0, V[2][0], V[2][1], V[2][2], 0, 0, 0, 0, 1);
        if (m.determinant() < 0) m.multiply(new THREE.Matrix4().makeScale(1, 1, -1));
        mesh.quaternion.setFromRotationMatrix(m);
        frame.add(mesh);
        frame.userData.jugglerFallback = true;
        link.add(frame);
        shapes.inertia++; link.userData.drawnAs = 'inertia';
        continue;
      }
    }
    shapes.none++; link.userData.drawnAs = 'none';
  }
  const notes = [];
  if (shapes.inertia) notes.push(`${shapes.inertia} link${shapes.inertia > 1 ? 's' : ''} without geometry drawn as inertia boxes`);
  if (skipped) notes.push(`${skipped} inertia box${skipped > 1 ? 'es' : ''} above ${MAX_INERTIA_BOX} m skipped (up to ${largest.toFixed(2)} m: placeholder inertias), drawn as sticks`);
  if (shapes.collision) notes.push(`${shapes.collision} drawn from collision geometry`);
  if (missing.size) notes.push(`${missing.size} mesh file${missing.size > 1 ? 's' : ''} not shipped: fallback shapes`);
  if (failed.length) notes.push(`${failed.length} mesh file${failed.length > 1 ? 's' : ''} unreadable: fallback shapes`);
  return { robot, notes, linkCount: links.length, shapes, skipped, missing: [...missing], failed };
}
