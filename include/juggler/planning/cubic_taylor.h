#pragma once
// The Taylor-series integrator of the Riemannian cubic (riemannian_cubic.h): the
// recurrences of the Euler-Lagrange equation w''' + w x w'' = 0 and of the quaternion
// (q' = q (0, w) / 2), the step advance, the dense-output evaluation, the step cost and
// the truncation estimate, for a Taylor order K. RiemannianCubic (compiled in
// src/planning/) is built on these; they are public so that a peer solver (the
// benchmark's MINPACK shooting) integrates the very same map. No allocation, no throw.
#include <cmath>

#include <juggler/core/types.h>
#include <juggler/planning/riemannian_cubic.h>

namespace juggler::planning::cubic_detail {

/// Fill w[3..K] and q[1..K] from w[0..2] (w, w', w''/2) and q[0].
template <int K>
inline void expand(TaylorNode<K>& n) {
  for (int m = 0; m + 3 <= K; ++m) {
    // (m+1)(m+2)(m+3) W_{m+3} = - sum_{j=0}^{m} i (i-1) W_j x W_i,  i = m - j + 2
    double a0 = 0, a1 = 0, a2 = 0;
    for (int j = 0; j <= m; ++j) {
      const int i = m - j + 2;
      const double c = double(i * (i - 1));
      const double* u = n.w[j];
      const double* v = n.w[i];
      a0 += c * (u[1] * v[2] - u[2] * v[1]);
      a1 += c * (u[2] * v[0] - u[0] * v[2]);
      a2 += c * (u[0] * v[1] - u[1] * v[0]);
    }
    const double d = -1.0 / double((m + 1) * (m + 2) * (m + 3));
    n.w[m + 3][0] = a0 * d;
    n.w[m + 3][1] = a1 * d;
    n.w[m + 3][2] = a2 * d;
  }
  for (int m = 0; m < K; ++m) {
    // (m+1) Q_{m+1} = 1/2 sum_{j=0}^{m} Q_j (0, W_{m-j})
    double s = 0, x = 0, y = 0, z = 0;
    for (int j = 0; j <= m; ++j) {
      const double* q = n.q[j];
      const double* v = n.w[m - j];
      s -= q[1] * v[0] + q[2] * v[1] + q[3] * v[2];
      x += q[0] * v[0] + q[2] * v[2] - q[3] * v[1];
      y += q[0] * v[1] + q[3] * v[0] - q[1] * v[2];
      z += q[0] * v[2] + q[1] * v[1] - q[2] * v[0];
    }
    const double d = 0.5 / double(m + 1);
    n.q[m + 1][0] = s * d;
    n.q[m + 1][1] = x * d;
    n.q[m + 1][2] = y * d;
    n.q[m + 1][3] = z * d;
  }
}

/// Start of the next step: b.w[0..2] and b.q[0] (normalised) from a's polynomials at h.
template <int K>
inline void advance(const TaylorNode<K>& a, double h, TaylorNode<K>& b) {
  for (int c = 0; c < 3; ++c) {
    double v0 = a.w[K][c], v1 = K * a.w[K][c], v2 = 0.5 * K * (K - 1) * a.w[K][c];
    for (int n = K - 1; n >= 0; --n) v0 = v0 * h + a.w[n][c];
    for (int n = K - 1; n >= 1; --n) v1 = v1 * h + n * a.w[n][c];
    for (int n = K - 1; n >= 2; --n) v2 = v2 * h + 0.5 * n * (n - 1) * a.w[n][c];
    b.w[0][c] = v0;
    b.w[1][c] = v1;
    b.w[2][c] = v2;
  }
  double nn = 0;
  for (int c = 0; c < 4; ++c) {
    double v = a.q[K][c];
    for (int n = K - 1; n >= 0; --n) v = v * h + a.q[n][c];
    b.q[0][c] = v;
    nn += v * v;
  }
  nn = 1.0 / std::sqrt(nn);
  for (int c = 0; c < 4; ++c) b.q[0][c] *= nn;
}

/// Quaternion, w, w', w'' of a step's polynomials at s.
template <int K>
inline void evaluate(const TaylorNode<K>& a, double s, Quat& q, Vec3& w, Vec3& dw, Vec3& ddw) {
  for (int c = 0; c < 3; ++c) {
    double v0 = a.w[K][c], v1 = K * a.w[K][c], v2 = double(K * (K - 1)) * a.w[K][c];
    for (int n = K - 1; n >= 0; --n) v0 = v0 * s + a.w[n][c];
    for (int n = K - 1; n >= 1; --n) v1 = v1 * s + n * a.w[n][c];
    for (int n = K - 1; n >= 2; --n) v2 = v2 * s + double(n * (n - 1)) * a.w[n][c];
    w[c] = v0;
    dw[c] = v1;
    ddw[c] = v2;
  }
  double v[4];
  for (int c = 0; c < 4; ++c) {
    double x = a.q[K][c];
    for (int n = K - 1; n >= 0; --n) x = x * s + a.q[n][c];
    v[c] = x;
  }
  const double inv = 1.0 / std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
  q = Quat(v[0] * inv, v[1] * inv, v[2] * inv, v[3] * inv);
}

/// Integral over [0, h] of |w'(s)|^2 for one step: sum n m W_n.W_m h^(n+m-1)/(n+m-1).
template <int K>
inline double step_cost(const TaylorNode<K>& a, double h) {
  double hp[2 * K];
  hp[0] = 1.0;
  for (int i = 1; i < 2 * K; ++i) hp[i] = hp[i - 1] * h;
  double sum = 0;
  for (int n = 1; n <= K; ++n)
    for (int m = 1; m <= K; ++m) {
      const double d = a.w[n][0] * a.w[m][0] + a.w[n][1] * a.w[m][1] + a.w[n][2] * a.w[m][2];
      sum += double(n * m) * d * hp[n + m - 1] / double(n + m - 1);
    }
  return sum;
}

/// Truncation estimate of one step (rad): T-scaled size of the last Taylor terms of w and
/// q at s = h, |W_K| h^K T + |Q_K| h^K.
template <int K>
inline double truncation(const TaylorNode<K>& a, double h, double T) {
  const double hk = std::pow(h, K);
  const double ew = std::sqrt(a.w[K][0] * a.w[K][0] + a.w[K][1] * a.w[K][1] + a.w[K][2] * a.w[K][2]);
  const double eq = std::sqrt(a.q[K][0] * a.q[K][0] + a.q[K][1] * a.q[K][1] +
                              a.q[K][2] * a.q[K][2] + a.q[K][3] * a.q[K][3]);
  return hk * (ew * T + eq);
}

/// Integrate from q_a, w_a with w'(0) = dw_a, w''(0) = ddw_a over N steps of h; fills
/// nodes[0..N] (node N holds only the end state).
template <int K>
inline void shoot(TaylorNode<K>* nodes, int n_steps, double h, const Quat& q_a, const Vec3& w_a,
                  const Vec3& dw_a, const Vec3& ddw_a) {
  TaylorNode<K>& n0 = nodes[0];
  n0.q[0][0] = q_a.w();
  n0.q[0][1] = q_a.x();
  n0.q[0][2] = q_a.y();
  n0.q[0][3] = q_a.z();
  for (int c = 0; c < 3; ++c) {
    n0.w[0][c] = w_a[c];
    n0.w[1][c] = dw_a[c];
    n0.w[2][c] = 0.5 * ddw_a[c];
  }
  for (int k = 0; k < n_steps; ++k) {
    expand(nodes[k]);
    advance(nodes[k], h, nodes[k + 1]);
  }
}

}  // namespace juggler::planning::cubic_detail
