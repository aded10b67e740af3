#pragma once
// Robust losses of juggler::nls (definitions: lm_options.h, LossKind; docs/nls.md, "Robust
// losses"): their value and first two derivatives, the robust cost of a residual vector
// in blocks, and the correction of the residuals and the Jacobian that turns the robust
// problem into a least-squares model for the Levenberg-Marquardt step.
//
// The correction (Triggs et al. 2000, "Bundle adjustment - a modern synthesis", section
// 4.3), as Ceres applies it. For a block r_b with s = |r_b|^2 the robust cost 1/2 rho(s)
// has the gradient rho' J_b^T r_b and the Gauss-Newton Hessian
// J_b^T (rho' I + 2 rho'' r_b r_b^T) J_b. The corrected block
//     r~ = sqrt(rho') / (1 - alpha) r_b,     J~ = sqrt(rho') (I - alpha r_b r_b^T / s) J_b,
// with alpha the smaller root of 1/2 alpha^2 - alpha - s rho''/rho' = 0, reproduces both
// (J~^T r~ = gradient, J~^T J~ = that Hessian). Where rho'' <= 0 (or s = 0) Ceres keeps
// alpha = 0, i.e. r~ = sqrt(rho') r_b, J~ = sqrt(rho') J_b: the curvature term would make
// the model indefinite in the outlier region (and slows convergence there). All four
// losses here are concave (rho'' <= 0 everywhere), so for them the correction is this
// reweighting; the general branch serves any convex part of a loss.
#include <cmath>

#include "juggler/nls/lm_options.h"

namespace juggler::nls {

/// rho(s) and its derivatives with respect to s (SciPy's rho[0], rho[1], rho[2]).
struct LossValue {
  double rho = 0, d1 = 1, d2 = 0;
};

/// The loss at the squared norm s >= 0 of a residual block.
inline LossValue evaluate(const RobustLoss& loss, double s) {
  const double c2 = loss.scale * loss.scale;
  const double z = s / c2;
  LossValue v;
  switch (loss.kind) {
    case LossKind::kTrivial:
      v.rho = s;
      break;
    case LossKind::kHuber:
      if (z <= 1.0) {
        v.rho = s;
      } else {
        const double sz = std::sqrt(z);
        v.rho = c2 * (2.0 * sz - 1.0);
        v.d1 = 1.0 / sz;
        v.d2 = -0.5 * v.d1 / (z * c2);
      }
      break;
    case LossKind::kSoftL1: {
      const double t = 1.0 + z, st = std::sqrt(t);
      v.rho = 2.0 * c2 * (z / (st + 1.0));  // = 2 C^2 (sqrt(1 + z) - 1), without cancellation
      v.d1 = 1.0 / st;
      v.d2 = -0.5 * v.d1 / (t * c2);
      break;
    }
    case LossKind::kCauchy: {
      const double t = 1.0 + z;
      v.rho = c2 * std::log1p(z);
      v.d1 = 1.0 / t;
      v.d2 = -v.d1 * v.d1 / c2;
      break;
    }
    case LossKind::kArctan: {
      const double t = 1.0 + z * z;
      v.rho = c2 * std::atan(z);
      v.d1 = 1.0 / t;
      v.d2 = -2.0 * z * v.d1 * v.d1 / c2;
      break;
    }
  }
  return v;
}

namespace detail {

/// The correction of one residual block (see the top of this file).
struct LossCorrector {
  double sqrt_rho1 = 1;         ///< sqrt(rho'): the Jacobian's scale
  double residual_scaling = 1;  ///< sqrt(rho') / (1 - alpha): the residual's scale
  double alpha_sq_norm = 0;     ///< alpha / s: the rank-one part of the Jacobian's correction
};

inline LossCorrector make_corrector(double sq_norm, const LossValue& rho) {
  LossCorrector c;
  c.sqrt_rho1 = std::sqrt(rho.d1);
  if (sq_norm == 0.0 || rho.d2 <= 0.0 || !(rho.d1 > 0.0)) {
    c.residual_scaling = c.sqrt_rho1;
    c.alpha_sq_norm = 0.0;
    return c;
  }
  // rho', rho'' > 0: D > 1, alpha < 0.
  const double D = 1.0 + 2.0 * sq_norm * rho.d2 / rho.d1;
  const double alpha = 1.0 - std::sqrt(D);
  c.residual_scaling = c.sqrt_rho1 / (1.0 - alpha);
  c.alpha_sq_norm = alpha / sq_norm;
  return c;
}

/// 1/2 sum_b rho(|r_b|^2) over the m / bs blocks of r; also the plain squared norm of r
/// (non-finite when r is: the robust cost can be finite for an infinite residual).
inline double robust_cost(const RobustLoss& loss, const double* r, int m, int bs, double* raw_squared_norm) {
  double cost = 0, raw = 0;
  for (int i0 = 0; i0 < m; i0 += bs) {
    double s = 0;
    for (int i = i0; i < i0 + bs; ++i) s += r[i] * r[i];
    raw += s;
    cost += evaluate(loss, s).rho;
  }
  *raw_squared_norm = raw;
  return 0.5 * cost;
}

/// Corrects the raw residuals r (m) and Jacobian J (m x n, column-major, leading
/// dimension m; may be null) block by block in place, and stores each block's corrector
/// in scale[b] = sqrt_rho1, alpha[b] = alpha_sq_norm (b < m / bs), for correct_vector.
inline void correct(const RobustLoss& loss, double* r, double* J, int m, int n, int bs, double* scale,
                    double* alpha) {
  for (int i0 = 0, b = 0; i0 < m; i0 += bs, ++b) {
    double s = 0;
    for (int i = i0; i < i0 + bs; ++i) s += r[i] * r[i];
    const LossCorrector c = make_corrector(s, evaluate(loss, s));
    scale[b] = c.sqrt_rho1;
    alpha[b] = c.alpha_sq_norm;
    if (J) {
      for (int j = 0; j < n; ++j) {
        double* col = J + static_cast<long>(j) * m;
        if (c.alpha_sq_norm != 0.0) {
          double rj = 0;
          for (int i = i0; i < i0 + bs; ++i) rj += r[i] * col[i];
          const double k = c.alpha_sq_norm * rj;
          for (int i = i0; i < i0 + bs; ++i) col[i] = c.sqrt_rho1 * (col[i] - k * r[i]);
        } else {
          for (int i = i0; i < i0 + bs; ++i) col[i] *= c.sqrt_rho1;
        }
      }
    }
    for (int i = i0; i < i0 + bs; ++i) r[i] *= c.residual_scaling;
  }
}

/// v <- the Jacobian's correction applied to v, block by block: sqrt_rho1 (v_b - alpha_sq_norm
/// r_b (r_b . v_b)), with the raw residuals r and the correctors stored by correct().
inline void correct_vector(const double* r, const double* scale, const double* alpha, int m, int bs, double* v) {
  for (int i0 = 0, b = 0; i0 < m; i0 += bs, ++b) {
    double k = 0;
    if (alpha[b] != 0.0) {
      for (int i = i0; i < i0 + bs; ++i) k += r[i] * v[i];
      k *= alpha[b];
    }
    for (int i = i0; i < i0 + bs; ++i) v[i] = scale[b] * (v[i] - k * r[i]);
  }
}

}  // namespace detail
}  // namespace juggler::nls
