// The run's data as functions of time (docs/replay.md, "Data format" and "Thinning").
// Pure data, no three.js: frames are flat binary channels (t; ball xyz; paddle_p and
// paddle_n, 6 numbers per frame, right then left; q, nq per frame); between frames everything is
// interpolated linearly (normals renormalised). The ball's track also holds the recorded
// ball centre of every impact, so at an impact time the drawn ball is exactly the
// recorded contact point and the kink of the bounce is where it happened.

/** Largest i with t[i] <= x (0 when x < t[0]); binary search on an increasing array. */
export function floorIndex(t, x) {
  let lo = 0, hi = t.length - 1;
  if (hi <= 0 || x <= t[0]) return 0;
  if (x >= t[hi]) return hi;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (t[mid] <= x) lo = mid; else hi = mid;
  }
  return lo;
}

/**
 * A frame channel as a typed array: {dtype: 'float32' | 'float64', base64} (little-endian
 * bytes, as replay_data.js holds them) or a plain array of numbers.
 */
export function channel(c) {
  if (!c) return new Float64Array(0);
  if (Array.isArray(c)) return Float64Array.from(c);
  const bin = atob(c.base64);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
  return c.dtype === 'float64' ? new Float64Array(bytes.buffer) : new Float32Array(bytes.buffer);
}

export class Track {
  constructor(data) {
    const f = data.frames;
    this.data = data;
    this.t = channel(f.t);
    this.n = this.t.length;
    this.ballFrames = channel(f.ball);
    this.paddleP = channel(f.paddle_p);
    this.paddleN = channel(f.paddle_n);
    this.q = channel(f.q);
    this.nq = data.robot ? data.robot.joint_names.length : 0;
    this.impacts = data.impacts || [];
    this.t0 = this.n ? this.t[0] : 0;
    this.t1 = this.n ? this.t[this.n - 1] : 0;
    // Ball keyframes: frames and impact points merged in time order (an impact at a
    // frame's very time replaces that frame's ball).
    const bt = [], bp = [];
    let j = 0;
    const imp = this.impacts.filter((m) => m.t >= this.t0 && m.t <= this.t1);
    for (let i = 0; i < this.n; ++i) {
      while (j < imp.length && imp[j].t < this.t[i]) {
        bt.push(imp[j].t); bp.push(imp[j].point[0], imp[j].point[1], imp[j].point[2]); ++j;
      }
      if (j < imp.length && imp[j].t === this.t[i]) {
        bt.push(imp[j].t); bp.push(imp[j].point[0], imp[j].point[1], imp[j].point[2]); ++j;
        continue;
      }
      bt.push(this.t[i]); bp.push(this.ballFrames[3 * i], this.ballFrames[3 * i + 1], this.ballFrames[3 * i + 2]);
    }
    this.ballT = Float64Array.from(bt);
    this.ballP = Float32Array.from(bp);   // also the trail's vertex buffer
    this.ballP64 = Float64Array.from(bp);
    this.impactT = Float64Array.from(this.impacts.map((m) => m.t));
  }

  /** Frame index and fraction at time x: state = (1 - s) frame[i] + s frame[i + 1]. */
  locate(x) {
    const i = floorIndex(this.t, x);
    if (i >= this.n - 1) return { i: this.n - 1, s: 0 };
    const s = (x - this.t[i]) / (this.t[i + 1] - this.t[i]);
    return { i, s: Math.min(Math.max(s, 0), 1) };
  }

  /** Ball centre at time x into out (length 3); returns the keyframe index below x. */
  ball(x, out) {
    const t = this.ballT, p = this.ballP64;
    const i = floorIndex(t, x);
    if (i >= t.length - 1 || x <= t[0]) {
      const k = x <= t[0] ? 0 : t.length - 1;
      out[0] = p[3 * k]; out[1] = p[3 * k + 1]; out[2] = p[3 * k + 2];
      return k;
    }
    const s = (x - t[i]) / (t[i + 1] - t[i]);
    for (let c = 0; c < 3; ++c) out[c] = p[3 * i + c] + s * (p[3 * i + 3 + c] - p[3 * i + c]);
    return i;
  }

  /** Paddle k (0 right, 1 left): surface centre and unit normal at (i, s). */
  paddle(k, loc, pOut, nOut) {
    const { i, s } = loc;
    const j = i + (s > 0 ? 1 : 0);
    const a = 6 * i + 3 * k, b = 6 * j + 3 * k;
    let len = 0;
    for (let c = 0; c < 3; ++c) {
      pOut[c] = this.paddleP[a + c] + s * (this.paddleP[b + c] - this.paddleP[a + c]);
      nOut[c] = this.paddleN[a + c] + s * (this.paddleN[b + c] - this.paddleN[a + c]);
      len += nOut[c] * nOut[c];
    }
    len = Math.sqrt(len) || 1;
    for (let c = 0; c < 3; ++c) nOut[c] /= len;
  }

  /** Joint value q[jIndex] at (i, s). */
  joint(jIndex, loc) {
    const { i, s } = loc;
    const a = this.nq * i + jIndex;
    if (s === 0) return this.q[a];
    return this.q[a] + s * (this.q[a + this.nq] - this.q[a]);
  }

  /** Index in impacts of the last impact at or before x (-1 before the first). */
  lastImpactIndex(x) {
    if (!this.impacts.length || x < this.impactT[0]) return -1;
    return floorIndex(this.impactT, x);
  }

  /** The last impact at or before x (null before the first). */
  lastImpact(x) {
    if (!this.impacts.length || x < this.impactT[0]) return null;
    return this.impacts[floorIndex(this.impactT, x)];
  }
}
