// Unit test of the page's time model (viewer/src/track.js; docs/replay.md, "Thinning"):
// frame lookup, linear interpolation, the impact keyframes in the ball's track, the
// normal renormalisation and the binary channels, against values worked out by hand.
//   node --test tests/browser/track_test.mjs
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { Track, floorIndex, channel } from '../../viewer/src/track.js';

const f32 = (a) => ({ dtype: 'float32', per_frame: 1, base64: Buffer.from(new Float32Array(a).buffer).toString('base64') });
const f64 = (a) => ({ dtype: 'float64', per_frame: 1, base64: Buffer.from(new Float64Array(a).buffer).toString('base64') });

function data() {
  return {
    format: 'juggler-replay', version: 1, name: 't', ball_radius: 0.02, paddle_radius: 0.15, paddle_names: ['right', 'left'],
    robot: { joint_names: ['a', 'b'] },
    frames: {
      count: 4,
      t: f64([0, 0.1, 0.2, 0.3]),
      ball: f32([0, 0, 1, 1, 0, 1, 2, 0, 1, 3, 0, 1]),
      paddle_p: f32([0, 0, 0, 1, 0, 0, 0, 0, 2, 1, 0, 2, 0, 0, 4, 1, 0, 4, 0, 0, 6, 1, 0, 6]),
      paddle_n: f32([0, 0, 1, 0, 0, 1, 1, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1]),
      q: f32([0, 10, 1, 20, 2, 30, 3, 40]),
    },
    impacts: [
      { index: 1, t: 0.15, paddle: 0, point: [5, 5, 5], planned_point: [5, 5, 5], target: [0, 0, 0], error: 0.001 },
      { index: 2, t: 0.2, paddle: 1, point: [7, 7, 7], planned_point: [7, 7, 7], target: [0, 0, 0], error: 0.002 },
    ],
  };
}

test('floorIndex: largest i with t[i] <= x, clamped', () => {
  const t = [0, 1, 2, 3];
  assert.deepEqual([-1, 0, 0.5, 1, 2.999, 3, 10].map((x) => floorIndex(t, x)), [0, 0, 0, 1, 2, 3, 3]);
});

test('channel: little-endian float32 and float64 bytes, and plain arrays', () => {
  assert.deepEqual(Array.from(channel(f32([1.5, -2.25]))), [1.5, -2.25]);
  assert.deepEqual(Array.from(channel(f64([0.1, 1e-300]))), [0.1, 1e-300]);
  assert.deepEqual(Array.from(channel([1, 2])), [1, 2]);
});

test('ball track: impact points are keyframes; one at a frame time replaces that frame', () => {
  const tr = new Track(data());
  assert.deepEqual(Array.from(tr.ballT), [0, 0.1, 0.15, 0.2, 0.3]);
  const out = new Float64Array(3);
  tr.ball(0.15, out);
  assert.deepEqual(Array.from(out), [5, 5, 5]);
  tr.ball(0.2, out);
  assert.deepEqual(Array.from(out), [7, 7, 7]);
  tr.ball(0.125, out);   // halfway between frame 1 (1, 0, 1) and the impact (5, 5, 5)
  out.forEach((v, c) => assert.ok(Math.abs(v - [3, 2.5, 3][c]) < 1e-12, `${c}: ${v}`));
  tr.ball(-1, out);
  assert.deepEqual(Array.from(out), [0, 0, 1]);
  tr.ball(9, out);
  assert.deepEqual(Array.from(out), [3, 0, 1]);
});

test('paddles and joints: linear between frames, normals renormalised', () => {
  const tr = new Track(data());
  const loc = tr.locate(0.05);
  assert.equal(loc.i, 0);
  assert.ok(Math.abs(loc.s - 0.5) < 1e-12);
  const p = new Float64Array(3), n = new Float64Array(3);
  tr.paddle(0, loc, p, n);   // right: (0,0,0) -> (0,0,2); normal z -> x
  assert.deepEqual(Array.from(p).map((v) => +v.toFixed(12)), [0, 0, 1]);
  assert.ok(Math.abs(n[0] - Math.SQRT1_2) < 1e-7 && Math.abs(n[2] - Math.SQRT1_2) < 1e-7 && n[1] === 0);
  tr.paddle(1, loc, p, n);   // left: (1,0,0) -> (1,0,2), normal z throughout
  assert.deepEqual(Array.from(n), [0, 0, 1]);
  assert.ok(Math.abs(tr.joint(0, tr.locate(0.25)) - 2.5) < 1e-6);
  assert.ok(Math.abs(tr.joint(1, tr.locate(0.25)) - 35) < 1e-5);
  assert.equal(tr.joint(1, tr.locate(0.3)), 40);
});

test('last impact: none before the first, then the latest at or before t', () => {
  const tr = new Track(data());
  assert.equal(tr.lastImpact(0.1), null);
  assert.equal(tr.lastImpactIndex(0.1), -1);
  assert.equal(tr.lastImpact(0.15).index, 1);
  assert.equal(tr.lastImpact(0.19).index, 1);
  assert.equal(tr.lastImpact(0.3).index, 2);
});
