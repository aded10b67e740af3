// Browser test of the replay page (docs/replay.md), in headless Debian chromium driven by
// playwright-core (from viewer/node_modules: no browser download).
//
//   node tests/browser/replay_test.cjs --replays DIR --shots DIR --viewer-src viewer
//        [--chromium /usr/bin/chromium] [--urdf examples/robot/semi_humanoid.urdf] [--baxter-urdf FILE] [--mesh-urdf FILE]
//
// DIR holds case1/, case3-paper/ (replay_case) and synthetic-20min/ (replay_synthetic).
// Checks, each a number that could be wrong:
//   - case 1: the scene has the URDF's links (counted here from the file), both paddles
//     and the ball; the replay data's impacts are the simulator's own CSV (a second
//     writer); at the first impact time the ball drawn on the screen (centroid of the
//     pixels of the ball rendered alone) is the recorded impact point projected through
//     the page's camera (computed here), within PIXEL_TOL; the drawn ball centre in the
//     scene graph is the recorded point to 1e-9 m; the robot's hand links (urdf-loader's
//     kinematics of the recorded q) sit on the recorded paddle centres (the simulator's
//     KDL kinematics) to 1e-5 m; the panel shows impact 1, its paddle and its error;
//     nothing was logged as an error.
//   - case 3 (paper timing): loads without errors; screenshot.
//   - Baxter (a public URDF naming package:// meshes that are not shipped): the URDF's
//     links, fallback shapes from collision primitives, nothing logged as an error.
//   - PR2 (placeholder inertias, 0.1 kg with I = 0.01: 0.77 m inertia boxes): the boxes
//     above the page's cap are skipped and counted on the panel; with the ball in flight,
//     both paddles and the ball keep at least MIN_UNOCCLUDED of their pixels with the robot
//     drawn in front of them (depth-tested, each alone against the robot); the "robot" box
//     hides the robot; screenshot.
//   - a small arm with STL meshes shipped beside its URDF: both embedded and drawn as its
//     visuals, its one missing mesh replaced by its collision cylinder.
//   - the 20-minute synthetic run: loads (navigation to first frame drawn) within LOAD_S;
//     its playback frame rate is measured (software rendering, SwiftShader).
// Prints "RESULT replay links=... load_s=... fps=... errors=0" and "N passed, M failed".
'use strict';
const fs = require('fs');
const path = require('path');
const vm = require('vm');

const PIXEL_TOL = 1.5;   // px: sub-pixel rasterisation and antialiasing of a ~20 px sphere
const LOAD_S = 3.0;      // s: the load-time target of docs/replay.md
const FPS_SECONDS = 3.0; // s of playback measured
const MIN_UNOCCLUDED = 0.9;  // of a paddle's or the ball's pixels: the robot may cross a rim, not hide it

function parseArgs(argv) {
  const a = { chromium: '/usr/bin/chromium' };
  for (let i = 2; i < argv.length; i += 2) {
    const k = argv[i].replace(/^--/, '').replace(/-/g, '_');
    a[k] = argv[i + 1];
  }
  for (const k of ['replays', 'shots', 'viewer_src']) {
    if (!a[k]) { console.error(`usage: node replay_test.cjs --replays DIR --shots DIR --viewer-src DIR [--chromium EXE] [--urdf FILE]`); process.exit(2); }
  }
  if (!a.urdf) a.urdf = path.join(a.viewer_src, '..', 'examples', 'robot', 'semi_humanoid.urdf');
  return a;
}

let passed = 0, failed = 0;
function check(ok, what, detail = '') {
  if (ok) passed++; else failed++;
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}${detail ? ': ' + detail : ''}`);
  return ok;
}

/** Links of a URDF counted from its text (comments removed): <link name="..."> elements. */
function urdfLinkCount(file) {
  const text = fs.readFileSync(file, 'utf8').replace(/<!--[\s\S]*?-->/g, '');
  return (text.match(/<link\b[^>]*\bname\s*=/g) || []).length;
}

/** The replay data script run in a bare context: the object it sets as window.JUGGLER_REPLAY. */
function readReplay(dir) {
  const ctx = { window: {} };
  vm.runInNewContext(fs.readFileSync(path.join(dir, 'replay_data.js'), 'utf8'), ctx);
  const d = ctx.window.JUGGLER_REPLAY;
  for (const [k, c] of Object.entries(d.frames)) {   // binary channels -> arrays of numbers
    if (c && c.base64 !== undefined) {
      const b = Buffer.from(c.base64, 'base64');
      const n = c.dtype === 'float64' ? 8 : 4;
      d.frames[k] = Array.from({ length: b.length / n }, (_, i) => (n === 8 ? b.readDoubleLE(n * i) : b.readFloatLE(n * i)));
    }
  }
  return d;
}

/** Impacts of the simulator's CSV (sim::write_csv): index, time and actual ball point. */
function readImpactsCsv(file) {
  const [head, ...rows] = fs.readFileSync(file, 'utf8').trim().split('\n');
  const cols = head.split(',');
  const c = (n) => cols.indexOf(n);
  return rows.map((r) => r.split(',')).map((v) => ({
    index: +v[c('index')], t: +v[c('time')], paddle: v[c('paddle')],
    point: [+v[c('actual_x')], +v[c('actual_y')], +v[c('actual_z')]], error: +v[c('error_m')],
  }));
}

/** World point -> CSS pixels (origin top left) through column-major view and projection. */
function project(cam, p) {
  const mul = (m, v) => [0, 1, 2, 3].map((r) => m[r] * v[0] + m[4 + r] * v[1] + m[8 + r] * v[2] + m[12 + r] * v[3]);
  const clip = mul(cam.projection, mul(cam.view, [p[0], p[1], p[2], 1]));
  const ndc = [clip[0] / clip[3], clip[1] / clip[3]];
  return [(ndc[0] + 1) / 2 * cam.width, (1 - ndc[1]) / 2 * cam.height];
}

async function openReplay(browser, dir, errors, query = '') {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 }, deviceScaleFactor: 1 });
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`${path.basename(dir)}: console: ${m.text()}`); });
  page.on('pageerror', (e) => errors.push(`${path.basename(dir)}: page error: ${e.message}`));
  page.on('requestfailed', (r) => errors.push(`${path.basename(dir)}: request failed: ${r.url()}`));
  const url = 'file://' + path.resolve(dir, 'replay.html') + query;
  const t0 = Date.now();
  await page.goto(url, { waitUntil: 'load', timeout: 30000 });
  await page.waitForFunction(() => window.jugglerViewer && (window.jugglerViewer.ready || window.jugglerViewer.error), null, { timeout: 30000, polling: 50 });
  // Load time: navigation start to the first frame drawn (the page's own clock: the
  // GL work finished, so the replay is on the screen); goto's wall time beside it.
  const drawnMs = await page.evaluate(() => window.jugglerViewer.timing && window.jugglerViewer.timing.drawn);
  const loadS = drawnMs !== undefined ? drawnMs / 1000 : NaN;
  const wallS = (Date.now() - t0) / 1000;
  const err = await page.evaluate(() => window.jugglerViewer.error);
  if (err) errors.push(`${path.basename(dir)}: viewer: ${err}`);
  return { page, loadS, wallS };
}

async function main() {
  const args = parseArgs(process.argv);
  const { chromium } = require(path.resolve(args.viewer_src, 'node_modules', 'playwright-core'));
  fs.mkdirSync(args.shots, { recursive: true });
  const browser = await chromium.launch({
    executablePath: args.chromium,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync',
      // WebGL in software, asked for explicitly (Chromium is retiring its silent fallback)
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    ],
  });
  const errors = [];
  let links = 0, loadS = NaN, fps = NaN;
  try {
    // ---- case 1 ---------------------------------------------------------------------------
    const dir1 = path.join(args.replays, 'case1');
    const data = readReplay(dir1);
    const { page } = await openReplay(browser, dir1, errors, '?antialias=1');   // screenshot quality
    const info = await page.evaluate(() => window.jugglerViewer.info());
    links = info.links;
    const expectLinks = urdfLinkCount(args.urdf);
    check(info.links === expectLinks, 'case 1: the scene has the URDF\'s links', `${info.links} drawn, ${expectLinks} in ${path.basename(args.urdf)}`);
    check(info.paddles === 2 && info.balls === 1, 'case 1: two paddles and one ball', `${info.paddles} paddles, ${info.balls} ball`);
    check(info.joints === data.robot.joint_names.length, 'case 1: every recorded joint drives a URDF joint', `${info.joints} of ${data.robot.joint_names.length}`);

    const csv = readImpactsCsv(path.join(dir1, 'case1_impacts.csv'));
    const worst = Math.max(...csv.map((m, i) => Math.max(Math.abs(m.t - data.impacts[i].t),
      ...m.point.map((x, c) => Math.abs(x - data.impacts[i].point[c])))));
    check(csv.length === data.impacts.length && worst < 1e-8, 'case 1: replay impacts are the simulator\'s CSV', `${data.impacts.length} impacts, worst difference ${worst.toExponential(2)}`);

    const first = data.impacts[0];
    await page.evaluate((t) => window.jugglerViewer.seek(t), first.t);
    const drawn = await page.evaluate(() => window.jugglerViewer.ballWorld());
    const dWorld = Math.hypot(...drawn.map((x, c) => x - first.point[c]));
    check(dWorld < 1e-9, 'case 1: drawn ball centre at the first impact is the recorded point', `${dWorld.toExponential(2)} m`);
    const cam = await page.evaluate(() => window.jugglerViewer.camera());
    const px = await page.evaluate(() => window.jugglerViewer.measureBallPixels());
    const expectPx = project(cam, first.point);
    const dPx = Math.hypot(px.x - expectPx[0], px.y - expectPx[1]);
    check(px.pixels > 20 && dPx <= PIXEL_TOL, 'case 1: the rendered ball is at the recorded point on screen',
      `rendered (${px.x.toFixed(2)}, ${px.y.toFixed(2)}) px, projected (${expectPx[0].toFixed(2)}, ${expectPx[1].toFixed(2)}) px, ` +
      `off by ${dPx.toFixed(3)} px (tolerance ${PIXEL_TOL}), ${px.pixels.toFixed(0)} px of ball`);

    // robot kinematics (urdf-loader, recorded q) against the recorded paddle centres (KDL)
    const k = Math.min(data.frames.count - 1, Math.max(0, data.frames.t.findIndex((t) => t >= first.t)));
    await page.evaluate((t) => window.jugglerViewer.seek(t), data.frames.t[k]);
    let worstHand = 0;
    for (const [kk, name] of [[0, 'right_paddle'], [1, 'left_paddle']]) {
      const w = await page.evaluate((n) => window.jugglerViewer.linkWorld(n), name);
      const rec = data.frames.paddle_p.slice(6 * k + 3 * kk, 6 * k + 3 * kk + 3);
      worstHand = Math.max(worstHand, w ? Math.hypot(...w.map((x, c) => x - rec[c])) : Infinity);
    }
    check(worstHand < 1e-5, 'case 1: the robot\'s paddle links are on the recorded paddle centres', `${worstHand.toExponential(2)} m at t = ${data.frames.t[k]}`);

    await page.evaluate((t) => window.jugglerViewer.seek(t), first.t);
    const panel = await page.evaluate(() => ({ impact: document.getElementById('impact').textContent,
      paddle: document.getElementById('paddle').textContent, error: document.getElementById('error').textContent }));
    check(panel.impact.startsWith('1 of') && panel.paddle === data.paddle_names[first.paddle] &&
      panel.error === `${(1e3 * first.error).toFixed(3)} mm`, 'case 1: panel at the first impact', JSON.stringify(panel));
    await page.evaluate((t) => window.jugglerViewer.seek(t), data.impacts[Math.min(2, data.impacts.length - 1)].t + 0.05);
    await page.screenshot({ path: path.join(args.shots, 'replay_case1.png') });
    await page.close();

    // ---- case 3, paper timing -------------------------------------------------------------
    const dir3 = path.join(args.replays, 'case3-paper');
    if (fs.existsSync(dir3)) {
      const data3 = readReplay(dir3);
      const r3 = await openReplay(browser, dir3, errors, '?antialias=1');
      const m = data3.impacts[Math.min(4, data3.impacts.length - 1)];
      await r3.page.evaluate((t) => window.jugglerViewer.seek(t), m.t + 0.05);
      await r3.page.screenshot({ path: path.join(args.shots, 'replay_case3-paper.png') });
      check(await r3.page.evaluate(() => window.jugglerViewer.ready), 'case 3 (paper timing): drawn');
      await r3.page.close();
    }

    // ---- Baxter: a public URDF whose meshes are not shipped --------------------------------
    const dirB = path.join(args.replays, 'baxter');
    if (args.baxter_urdf && fs.existsSync(args.baxter_urdf) && fs.existsSync(dirB)) {
      const before = errors.length;
      const rb = await openReplay(browser, dirB, errors, '?antialias=1');
      const ib = await rb.page.evaluate(() => window.jugglerViewer.info());
      const nb = urdfLinkCount(args.baxter_urdf);
      check(ib.links === nb, 'Baxter: the scene has the URDF\'s links', `${ib.links} drawn, ${nb} in ${path.basename(args.baxter_urdf)}`);
      const s = ib.shapes;
      check(ib.missing.length > 0 && s.collision > 0 && errors.length === before,
        'Baxter: missing meshes fall back to collision primitives and inertia boxes, no error logged',
        `${ib.missing.length} meshes missing; links drawn: ${s.visual} visual, ${s.collision} collision, ${s.inertia} inertia box, ${s.none} none; panel: ${ib.notes.join('; ')}`);
      await rb.page.evaluate(() => window.jugglerViewer.seek(2.0));
      await rb.page.screenshot({ path: path.join(args.shots, 'replay_baxter.png') });
      await rb.page.close();
    }

    // ---- PR2: placeholder inertias must not hide the paddles ------------------------------
    const dirP = path.join(args.replays, 'pr2_case1');
    if (args.pr2_urdf && fs.existsSync(dirP)) {
      const before = errors.length;
      const dataP = readReplay(dirP);
      const rp = await openReplay(browser, dirP, errors, '?antialias=1');
      const ip = await rp.page.evaluate(() => window.jugglerViewer.info());
      const np = urdfLinkCount(args.pr2_urdf);
      check(ip.links === np && ip.skippedBoxes > 0 && ip.notes.some((n) => /skipped/.test(n)) && errors.length === before,
        'PR2: the URDF\'s links, oversized inertia boxes skipped and counted on the panel',
        `${ip.links} drawn, ${np} in ${path.basename(args.pr2_urdf)}; ${ip.skippedBoxes} boxes skipped; links drawn: ${JSON.stringify(ip.shapes)}; panel: ${ip.notes.join('; ')}`);
      // mid-flight between impacts 2 and 3: the ball in the air, both paddles in view
      const mid = 0.5 * (dataP.impacts[1].t + dataP.impacts[2].t);
      await rp.page.evaluate((t) => window.jugglerViewer.seek(t), mid);
      const u = await rp.page.evaluate(() => window.jugglerViewer.unoccluded());
      const ok = ['right_paddle', 'left_paddle', 'ball'].every((k) => u[k].alone > 30 && u[k].visible >= MIN_UNOCCLUDED);
      check(ok, `PR2: both paddles and the ball drawn and not hidden by the robot (>= ${MIN_UNOCCLUDED} of their pixels)`,
        Object.entries(u).map(([k, v]) => `${k} ${v.withRobot}/${v.alone} px`).join(', ') + ` at t = ${mid.toFixed(3)} s`);
      await rp.page.screenshot({ path: path.join(args.shots, 'replay_pr2.png') });
      await rp.page.click('#show-robot');
      const hidden = await rp.page.evaluate(() => window.jugglerViewer.info().robotVisible);
      await rp.page.evaluate(() => window.jugglerViewer.setRobotVisible(true));
      const shown = await rp.page.evaluate(() => window.jugglerViewer.info().robotVisible);
      check(hidden === false && shown === true, 'PR2: the "robot" box hides the robot', `after a click ${hidden}, then ${shown}`);
      await rp.page.close();
    }

    // ---- embedded meshes: a small arm with its STL files beside its URDF ------------------
    const dirM = path.join(args.replays, 'mesh_arm');
    if (args.mesh_urdf && fs.existsSync(args.mesh_urdf) && fs.existsSync(dirM)) {
      const before = errors.length;
      const dataM = readReplay(dirM);
      const rm = await openReplay(browser, dirM, errors);
      const im = await rm.page.evaluate(() => window.jugglerViewer.info());
      const a = im.drawnAs;
      check(Object.keys(dataM.robot.meshes).length === 2 && a.base === 'visual' && a.link1 === 'visual' && a.link2 === 'visual' &&
        a.tool === 'collision' && im.missing.length === 1 && im.missing[0] === 'package://mesh_arm/meshes/missing.stl' &&
        errors.length === before, 'mesh arm: embedded STL meshes drawn, the missing one replaced by its collision cylinder',
        `${Object.keys(dataM.robot.meshes).length} meshes embedded; ${JSON.stringify(a)}; missing ${JSON.stringify(im.missing)}`);
      await rm.page.close();
    }

    // ---- 20-minute synthetic run: load time and playback frame rate ---------------------
    const dirS = path.join(args.replays, 'synthetic-20min');
    const rs = await openReplay(browser, dirS, errors);
    loadS = rs.loadS;
    const infoS = await rs.page.evaluate(() => window.jugglerViewer.info());
    check(infoS.t1 - infoS.t0 >= 20 * 60 - 1, 'synthetic: 20 minutes of data', `${(infoS.t1 - infoS.t0).toFixed(1)} s, ${infoS.frames} frames, ${infoS.impacts} impacts`);
    check(loadS < LOAD_S, `synthetic: loads in under ${LOAD_S} s`, `${loadS.toFixed(2)} s from navigation to the first frame drawn (${rs.wallS.toFixed(2)} s to the test seeing it), ${(fs.statSync(path.join(dirS, 'replay_data.js')).size / 1e6).toFixed(1)} MB of data`);
    await rs.page.evaluate(() => { window.jugglerViewer.seek(600); window.jugglerViewer.setSpeed(1); window.jugglerViewer.play(); });
    const s0 = await rs.page.evaluate(() => ({ ...window.jugglerViewer.stats(), now: performance.now(), t: window.jugglerViewer.time() }));
    await rs.page.waitForTimeout(FPS_SECONDS * 1000);
    const s1 = await rs.page.evaluate(() => ({ ...window.jugglerViewer.stats(), now: performance.now(), t: window.jugglerViewer.time() }));
    fps = (s1.frames - s0.frames) / ((s1.now - s0.now) / 1000);
    const renderMs = (s1.renderMs - s0.renderMs) / Math.max(s1.frames - s0.frames, 1);
    check(fps > 0 && s1.t > s0.t, 'synthetic: plays', `${fps.toFixed(1)} frames/s (${infoS.renderer}${infoS.antialias ? ', multisampled' : ''}), ` +
      `${renderMs.toFixed(1)} ms of script per render, run time ${s0.t.toFixed(2)} -> ${s1.t.toFixed(2)} s`);
    await rs.page.screenshot({ path: path.join(args.shots, 'replay_synthetic.png') });
    await rs.page.close();
  } finally {
    await browser.close();
  }
  for (const e of errors) console.log('  logged: ' + e);
  check(errors.length === 0, 'no page logged an error', `${errors.length} errors`);
  console.log(`screenshots: ${path.resolve(args.shots)}`);
  console.log(`RESULT replay links=${links} load_s=${loadS.toFixed(2)} fps=${fps.toFixed(1)} errors=${errors.length}`);
  console.log(`browser: ${passed} passed, ${failed} failed`);
  process.exit(failed ? 1 : 0);
}

main().catch((e) => { console.error('replay_test:', e && e.stack || e); console.log(`browser: ${passed} passed, ${failed + 1} failed`); process.exit(1); });
