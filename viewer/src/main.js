// The juggler replay page (docs/replay.md). Reads window.JUGGLER_REPLAY (replay_data.js,
// loaded before this script) and draws, world z up: the robot from its URDF, both paddles
// as disks of their true radius, the ball as a sphere of its true radius with its trail,
// the planned impact points and the targets. Controls: play/pause (button or space),
// scrub (slider), speed, camera orbit (drag), zoom (wheel). The panel shows, at the
// current time, the last impact's number, its paddle and its error. replay.html?antialias=1
// (or 0) forces multisampling on (off); by default it is off on a software renderer. The
// "robot" box (or replay.html?robot=0) hides the robot, leaving paddles, ball and marks.
//
// window.jugglerViewer is the page's interface for scripts and the browser test:
//   ready, error           true once drawn / the reason it could not be
//   seek(t), play(), pause(), setSpeed(x), time()
//   info()                 counts: links, paddles, balls, frames, impacts, notes
//   ballWorld()            the drawn ball centre (scene graph, world frame)
//   linkWorld(name)        a link's drawn world position
//   camera()               {projection, view, width, height} (column-major 4x4)
//   measureBallPixels()    renders the ball alone, reads the pixels back: centroid, count
//   setRobotVisible(b)     shows or hides the robot (the "robot" box)
//   unoccluded()           per paddle and the ball: pixels drawn alone, and drawn with the
//                          robot in front (depth-tested): the fraction the robot leaves visible
//   stats()                frames rendered and the time they took
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { Track } from './track.js';
import { buildRobot } from './robot.js';

const BALL_LAYER = 1;
const TRAIL_SECONDS = 1.0;
const SPEEDS = [0.05, 0.1, 0.25, 0.5, 1, 2, 4];

function el(id) { return document.getElementById(id); }

function fail(message) {
  const api = window.jugglerViewer;
  api.error = message;
  const p = el('status');
  if (p) p.textContent = message;
  console.error('juggler viewer: ' + message);
}

function boot() {
  const api = (window.jugglerViewer = { ready: false, error: null, timing: { boot: performance.now() } });
  let panelReady = false;                          // the panel's elements are set up
  const data = window.JUGGLER_REPLAY;
  if (!data || data.format !== 'juggler-replay') {
    fail('no replay data: replay_data.js is missing beside replay.html, or is not a juggler replay');
    return;
  }
  const track = new Track(data);
  api.timing.track = performance.now();
  if (track.n === 0) { fail('the replay has no frames'); return; }
  document.title = `${data.name}: juggler replay`;

  // ---- renderer, scene, camera ---------------------------------------------------------
  const canvas = el('view');
  // Multisampling only on a GPU: a software renderer (SwiftShader, llvmpipe) is bound by
  // its fill rate and plays about twice as fast without it.
  const glRenderer = (() => {
    try {
      const gl = document.createElement('canvas').getContext('webgl2');
      const ext = gl && gl.getExtension('WEBGL_debug_renderer_info');
      const name = gl ? String(gl.getParameter(ext ? ext.UNMASKED_RENDERER_WEBGL : gl.RENDERER)) : '';
      if (gl) { const lose = gl.getExtension('WEBGL_lose_context'); if (lose) lose.loseContext(); }
      return name;
    } catch (e) { return ''; }
  })();
  const software = /swiftshader|llvmpipe|softpipe|software/i.test(glRenderer);
  // Lambert shading throughout (urdf-loader's own materials are Phong): short shaders,
  // quick to compile and to run on a software renderer.
  const aaParam = new URLSearchParams(window.location.search).get('antialias');   // ?antialias=1 or 0
  const antialias = aaParam === '1' ? true : aaParam === '0' ? false : !software;
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ canvas, antialias, preserveDrawingBuffer: true });
  } catch (e) {
    fail('WebGL is not available in this browser: ' + e.message);
    return;
  }
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f5f7);
  const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
  camera.up.set(0, 0, 1);                         // world z up
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8f99, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(1.5, -2.0, 3.0);
  scene.add(sun);

  // ---- robot -----------------------------------------------------------------------------
  let robot = null, robotInfo = null;
  const jointObjects = [];
  if (data.robot) {
    robotInfo = buildRobot(data.robot);
    robot = robotInfo.robot;
    const T = data.robot.world_T_root;            // [x, y, z, qx, qy, qz, qw]
    robot.position.set(T[0], T[1], T[2]);
    robot.quaternion.set(T[3], T[4], T[5], T[6]);
    scene.add(robot);
    data.robot.joint_names.forEach((name, j) => {
      const joint = robot.joints[name];
      if (joint) jointObjects.push([j, joint]);
    });
  }

  // ---- paddles, ball, trail, markers ---------------------------------------------------
  const thickness = 0.01;
  const paddleGeom = new THREE.CylinderGeometry(data.paddle_radius, data.paddle_radius, thickness, 64);
  paddleGeom.rotateX(Math.PI / 2);                // axis along z = the normal
  paddleGeom.translate(0, 0, -thickness / 2);     // top face is the hitting surface
  const paddleColors = [0x1f77b4, 0x2ca02c];        // right blue, left green (as the 2-D figures)
  const paddles = [0, 1].map((k) => {
    // polygon offset: the disk wins over a hand link's shape lying in its very plane
    const m = new THREE.Mesh(paddleGeom, new THREE.MeshLambertMaterial({
      color: paddleColors[k], polygonOffset: true, polygonOffsetFactor: -2, polygonOffsetUnits: -4 }));
    m.name = `paddle_${data.paddle_names[k]}`;
    m.userData.jugglerKind = 'paddle';
    scene.add(m);
    return m;
  });
  const ball = new THREE.Mesh(new THREE.SphereGeometry(data.ball_radius, 32, 16),
    new THREE.MeshLambertMaterial({ color: 0xff7f0e }));
  ball.name = 'ball';
  ball.userData.jugglerKind = 'ball';
  ball.layers.enable(BALL_LAYER);
  scene.add(ball);

  const trailGeom = new THREE.BufferGeometry();
  trailGeom.setAttribute('position', new THREE.BufferAttribute(track.ballP, 3));
  const trail = new THREE.Line(trailGeom, new THREE.LineBasicMaterial({ color: 0xd62728 }));
  trail.frustumCulled = false;
  scene.add(trail);
  const headGeom = new THREE.BufferGeometry();
  const headPos = new Float32Array(6);
  headGeom.setAttribute('position', new THREE.BufferAttribute(headPos, 3));
  const head = new THREE.Line(headGeom, trail.material);
  head.frustumCulled = false;
  scene.add(head);

  // Planned impact points and targets: all of them for a short run; for a long one (more
  // than MARKERS_ALL impacts, where they would pile up and cost a software renderer
  // millions of triangles) those of the impacts around the current time only.
  const MARKERS_ALL = 100, MARKERS_AROUND = 3;
  const windowed = track.impacts.length > MARKERS_ALL;
  const markers = (points, geom, color) => {
    if (!points.length) return null;
    const count = windowed ? 2 * MARKERS_AROUND + 1 : points.length;
    const m = new THREE.InstancedMesh(geom, new THREE.MeshBasicMaterial({ color, transparent: true, opacity: 0.75 }), count);
    m.userData.points = points;
    m.frustumCulled = false;
    scene.add(m);
    return m;
  };
  const M4 = new THREE.Matrix4();
  let markerFirst = -1;
  function placeMarkers(first) {
    if (first === markerFirst) return;
    markerFirst = first;
    for (const m of [planned, targets]) {
      if (!m) continue;
      const pts = m.userData.points;
      let n = 0;
      for (let j = first; j < pts.length && n < m.instanceMatrix.count; ++j, ++n) {
        M4.makeTranslation(pts[j][0], pts[j][1], pts[j][2]);
        m.setMatrixAt(n, M4);
      }
      m.count = n;
      m.instanceMatrix.needsUpdate = true;
    }
  }
  const rMark = Math.max(0.6 * data.ball_radius, 0.008);
  const planned = markers(track.impacts.map((m) => m.planned_point), new THREE.TorusGeometry(1.6 * rMark, 0.25 * rMark, 6, 20), 0x17becf);
  const targets = markers(track.impacts.map((m) => m.target), new THREE.OctahedronGeometry(rMark), 0x9467bd);
  placeMarkers(0);

  // scratch of applyTime()
  const tmp = new Float64Array(3), pv = new Float64Array(3), nv = new Float64Array(3);
  const zAxis = new THREE.Vector3(0, 0, 1), nVec = new THREE.Vector3();

  // ---- framing: floor grid under everything, camera from the front, above ------------
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (const a of [track.ballP, track.paddleP])
    for (let i = 0; i < a.length; ++i) {
      const c = i % 3;
      if (a[i] < lo[c]) lo[c] = a[i];
      if (a[i] > hi[c]) hi[c] = a[i];
    }
  const box = new THREE.Box3(new THREE.Vector3(...lo), new THREE.Vector3(...hi));
  const action = box.clone();
  const seekFrame = (x) => { applyTime(x); scene.updateMatrixWorld(true); };
  let current = track.t0;
  seekFrame(track.t0);
  if (robot) box.union(new THREE.Box3().setFromObject(robot));
  const size = box.getSize(new THREE.Vector3());
  const grid = new THREE.GridHelper(Math.ceil(Math.max(size.x, size.y, 1) + 1), Math.ceil(Math.max(size.x, size.y, 1) + 1) * 4, 0x9aa0a8, 0xd0d4da);
  grid.rotation.x = Math.PI / 2;                  // GridHelper lies in x-z: turn it into x-y
  const centre = box.getCenter(new THREE.Vector3());
  grid.position.set(centre.x, centre.y, box.min.z - (robot ? 0 : 0.3));   // no robot: a floor below the paddles
  scene.add(grid);
  const look = action.getCenter(new THREE.Vector3());
  const radius = Math.max(action.getSize(new THREE.Vector3()).length() / 2, 0.4);
  const dir = new THREE.Vector3(0.45, -1.0, 0.6).normalize();
  camera.position.copy(look).addScaledVector(dir, 1.6 * radius / Math.tan(THREE.MathUtils.degToRad(camera.fov / 2)));
  const controls = new OrbitControls(camera, canvas);
  controls.target.copy(look);
  controls.update();

  // ---- time -----------------------------------------------------------------------------
  function applyTime(x) {
    current = Math.min(Math.max(x, track.t0), track.t1);
    const loc = track.locate(current);
    for (let k = 0; k < 2; ++k) {
      track.paddle(k, loc, pv, nv);
      paddles[k].position.set(pv[0], pv[1], pv[2]);
      paddles[k].quaternion.setFromUnitVectors(zAxis, nVec.set(nv[0], nv[1], nv[2]));
    }
    const kb = track.ball(current, tmp);
    ball.position.set(tmp[0], tmp[1], tmp[2]);
    // trail: keyframes in [current - TRAIL_SECONDS, current], then a head to the ball
    let k0 = kb;
    while (k0 > 0 && track.ballT[k0 - 1] >= current - TRAIL_SECONDS) --k0;
    trailGeom.setDrawRange(k0, kb - k0 + 1);
    headPos.set([track.ballP[3 * kb], track.ballP[3 * kb + 1], track.ballP[3 * kb + 2], tmp[0], tmp[1], tmp[2]]);
    headGeom.attributes.position.needsUpdate = true;
    for (const [j, joint] of jointObjects) joint.setJointValue(track.joint(j, loc));
    if (windowed) {
      placeMarkers(Math.max(track.lastImpactIndex(current) - MARKERS_AROUND + 1, 0));
    }
    updatePanel();
  }

  // ---- panel and controls ---------------------------------------------------------------
  const slider = el('scrub'), playBtn = el('play'), speedSel = el('speed');
  slider.min = track.t0; slider.max = track.t1; slider.step = 'any';
  SPEEDS.forEach((s) => {
    const o = document.createElement('option');
    o.value = s; o.textContent = `${s}x`;
    if (s === 0.25) o.selected = true;
    speedSel.appendChild(o);
  });
  let speed = 0.25, playing = false;
  const fmt = (x, d) => x.toFixed(d);
  function updatePanel() {
    if (!panelReady) return;
    el('time').textContent = `${fmt(current, 3)} / ${fmt(track.t1, 3)} s`;
    if (document.activeElement !== slider) slider.value = current;
    const m = track.lastImpact(current);
    el('impact').textContent = m ? `${m.index} of ${track.impacts.length}` : `none yet (of ${track.impacts.length})`;
    el('paddle').textContent = m ? data.paddle_names[m.paddle] : '-';
    el('error').textContent = m ? `${fmt(1e3 * m.error, 3)} mm` : '-';
  }
  panelReady = true;
  el('name').textContent = data.name;
  const th = data.thinning || {};
  el('frames').textContent = `${track.n} frames` + (th.source_frames && th.source_frames !== track.n ? ` (of ${th.source_frames} recorded, <= ${th.max_frame_rate}/s)` : '');
  el('robot').textContent = robot
    ? `${robotInfo.linkCount} links, ${jointObjects.length} joints` + (robotInfo.notes.length ? '; ' + robotInfo.notes.join('; ') : '')
    : 'none (paddles only)';
  playBtn.onclick = () => (playing ? api.pause() : api.play());
  slider.oninput = () => { api.pause(); seekFrame(parseFloat(slider.value)); };
  speedSel.onchange = () => { speed = parseFloat(speedSel.value); };
  window.addEventListener('keydown', (e) => {
    if (e.code === 'Space' && e.target.tagName !== 'SELECT') { e.preventDefault(); playBtn.onclick(); }
  });

  // ---- loop -----------------------------------------------------------------------------
  function resize() {
    const w = canvas.clientWidth, h = canvas.clientHeight;
    if (canvas.width !== Math.floor(w * renderer.getPixelRatio()) || canvas.height !== Math.floor(h * renderer.getPixelRatio())) {
      renderer.setSize(w, h, false);
      camera.aspect = w / h;
      camera.updateProjectionMatrix();
    }
  }
  const stats = { frames: 0, renderMs: 0 };
  // Robot shown or hidden: the "robot" box of the bar, replay.html?robot=0.
  const robotBox = el('show-robot');
  const setRobotVisible = (v) => {
    if (robot) robot.visible = !!v;
    if (robotBox) robotBox.checked = !!v;
  };
  if (robotBox) {
    robotBox.disabled = !robot;
    robotBox.onchange = () => setRobotVisible(robotBox.checked);
  }
  if (new URLSearchParams(window.location.search).get('robot') === '0') setRobotVisible(false);
  /** White pixels of the current frame (the object measured drawn white on black). */
  function whitePixels() {
    resize();
    renderer.render(scene, camera);
    const gl = renderer.getContext();
    const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
    const px = new Uint8Array(4 * w * h);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    let n = 0;
    for (let i = 0; i < px.length; i += 4) if (px[i] > 127) n++;
    return n;
  }
  /** For each paddle and the ball: its pixels alone and with the robot (black) in front. */
  function unoccluded() {
    const saved = [];
    scene.traverse((o) => { if (o.isMesh || o.isLine || o.isPoints) saved.push([o, o.visible, o.material]); });
    const bg = scene.background, robotShown = robot ? robot.visible : false;
    const white = new THREE.MeshBasicMaterial({ color: 0xffffff, side: THREE.DoubleSide });
    const black = new THREE.MeshBasicMaterial({ color: 0x000000 });
    const blackLine = new THREE.LineBasicMaterial({ color: 0x000000 });
    scene.background = new THREE.Color(0x000000);
    const inRobot = new Set();
    if (robot) robot.traverse((o) => inRobot.add(o));
    const out = {};
    for (const [name, target] of [['right_paddle', paddles[0]], ['left_paddle', paddles[1]], ['ball', ball]]) {
      for (const [o] of saved) o.visible = false;
      target.visible = true;
      target.material = white;
      const alone = whitePixels();
      if (robot) {
        robot.visible = true;
        for (const [o, v] of saved)
          if (inRobot.has(o) && v) { o.visible = true; o.material = o.isMesh ? black : blackLine; }
      }
      const withRobot = whitePixels();
      for (const [o, , m] of saved) o.material = m;
      if (robot) robot.visible = robotShown;
      out[name] = { alone, withRobot, visible: alone ? withRobot / alone : 0 };
    }
    for (const [o, v, m] of saved) { o.visible = v; o.material = m; }
    scene.background = bg;
    render();
    return out;
  }
  function render() {
    resize();
    const a = performance.now();
    renderer.render(scene, camera);
    stats.renderMs += performance.now() - a;
    stats.frames++;
  }
  let last = null;
  function tick(now) {
    if (playing) {
      if (last !== null) {
        let x = current + speed * (now - last) / 1000;
        if (x > track.t1) x = track.t0;                 // loop
        seekFrame(x);
      }
      last = now;
    }
    controls.update();
    render();
    requestAnimationFrame(tick);
  }

  // ---- interface --------------------------------------------------------------------------
  Object.assign(api, {
    seek(x) { seekFrame(x); render(); return current; },
    play() { playing = true; last = null; playBtn.textContent = 'Pause'; },
    pause() { playing = false; playBtn.textContent = 'Play'; },
    setSpeed(x) { speed = x; },
    time: () => current,
    info() {
      let paddleCount = 0, ballCount = 0;
      scene.traverse((o) => {
        if (o.userData.jugglerKind === 'paddle') paddleCount++;
        if (o.userData.jugglerKind === 'ball') ballCount++;
      });
      return {
        name: data.name, links: robot ? Object.keys(robot.links).length : 0,
        joints: jointObjects.length, paddles: paddleCount, balls: ballCount, frames: track.n,
        impacts: track.impacts.length, shapes: robotInfo ? robotInfo.shapes : null,
        skippedBoxes: robotInfo ? robotInfo.skipped : 0, robotVisible: robot ? robot.visible : false,
        notes: robotInfo ? robotInfo.notes : [], missing: robotInfo ? robotInfo.missing : [],
        drawnAs: robot ? Object.fromEntries(Object.entries(robot.links).map(([n, l]) => [n, l.userData.drawnAs])) : {},
        triangles: robot ? (() => { let n = 0; robot.traverse((o) => { if (o.isMesh && o.visible !== false && o.geometry) {
          const g = o.geometry; n += (g.index ? g.index.count : g.attributes.position.count) / 3; } }); return n; })() : 0,
        planned: planned ? planned.count : 0, targets: targets ? targets.count : 0,
        t0: track.t0, t1: track.t1, renderer: glRenderer, antialias,
      };
    },
    ballWorld() { const v = ball.getWorldPosition(new THREE.Vector3()); return [v.x, v.y, v.z]; },
    linkWorld(name) {
      const l = robot && robot.links[name];
      if (!l) return null;
      const v = l.getWorldPosition(new THREE.Vector3());
      return [v.x, v.y, v.z];
    },
    camera() {
      camera.updateMatrixWorld(true);
      return { projection: camera.projectionMatrix.elements.slice(), view: camera.matrixWorldInverse.elements.slice(),
        width: canvas.width, height: canvas.height };
    },
    measureBallPixels() {
      // The ball alone, flat white on black: every lit pixel is the drawn sphere.
      const bg = scene.background, om = scene.overrideMaterial;
      scene.background = new THREE.Color(0x000000);
      scene.overrideMaterial = new THREE.MeshBasicMaterial({ color: 0xffffff });
      camera.layers.set(BALL_LAYER);
      resize();
      renderer.render(scene, camera);
      const gl = renderer.getContext();
      const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
      const px = new Uint8Array(4 * w * h);
      gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
      camera.layers.set(0);
      scene.background = bg; scene.overrideMaterial = om;
      render();
      let n = 0, sx = 0, sy = 0;
      for (let y = 0; y < h; ++y)
        for (let x = 0; x < w; ++x) {
          const v = px[4 * (y * w + x)] / 255;   // coverage (antialiased edge pixels count in part)
          if (v > 0) { n += v; sx += v * (x + 0.5); sy += v * (h - y - 0.5); }
        }
      return { pixels: n, x: n ? sx / n : NaN, y: n ? sy / n : NaN, width: w, height: h };
    },
    stats: () => ({ ...stats }),
    setRobotVisible(v) { setRobotVisible(v); render(); },
    unoccluded,
  });
  api.timing.built = performance.now();
  seekFrame(track.t0);
  render();
  renderer.getContext().finish();
  api.timing.drawn = performance.now();
  api.ready = true;
  el('status').textContent = '';
  requestAnimationFrame(tick);
}

if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', boot);
else boot();
