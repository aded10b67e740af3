// The Riemannian cubic's boundary value solver: shooting on the Taylor integrator of
// cubic_taylor.h with Broyden, Newton and continuation (see riemannian_cubic.h).
#include <juggler/planning/riemannian_cubic.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>

#include <juggler/core/so3.h>
#include <juggler/core/validate.h>
#include <juggler/planning/cubic_taylor.h>

namespace juggler::planning {

void CubicBvpOptions::validate() const { validate(Validator("CubicBvpOptions")); }

void CubicBvpOptions::validate(const Validator& v) const {
  v.range("tolerance", tolerance, 1e-15, 1e-6, "a value in [1e-15, 1e-6] rad");
  v.require(max_iterations >= 8 && max_iterations <= 1000, "max_iterations", max_iterations,
            "an integer in [8, 1000]");
  v.require(steps >= 0 && steps <= 64, "steps", steps, "0 (automatic) or an integer in [1, 64]");
  v.range("truncation_tolerance", truncation_tolerance, 1e-16, 1e-3, "a value in [1e-16, 1e-3] rad");
}

/// The shooting solvers. They work on the cubic's boundary data (q_a_, w_a_, q_b_, w_b_,
/// T_), which the continuation moves.
struct RiemannianCubic::Shooting {
  template <int K, typename Nodes>
  static Vec6 residual(const RiemannianCubic& c, Nodes* nodes, int n, double h, const Vec6& x) {
    const double T = c.T_;
    cubic_detail::shoot<K>(nodes, n, h, c.q_a_, c.w_a_, x.head<3>() / (T * T), x.tail<3>() / (T * T * T));
    const auto& e = nodes[n];
    const Quat q_T(e.q[0][0], e.q[0][1], e.q[0][2], e.q[0][3]);
    Vec6 r;
    r.head<3>() = so3_log_quat<double>(c.q_b_.conjugate() * q_T);
    r.tail<3>() = (Vec3(e.w[0][0], e.w[0][1], e.w[0][2]) - c.w_b_) * T;
    if (!r.allFinite()) r.setConstant(std::numeric_limits<double>::infinity());
    return r;
  }

  static double rnorm(const Vec6& r) { return std::max(r.head<3>().norm(), r.tail<3>().norm()); }

  // Forward differences at x, whose residual r0 is known (6 evaluations).
  template <typename F>
  static bool finite_difference_jacobian(F& f, const Vec6& x, const Vec6& r0, Mat6& J) {
    if (!r0.allFinite()) return false;
    for (int i = 0; i < 6; ++i) {
      Vec6 xp = x;
      const double e = 1e-7 * std::max(1.0, std::abs(x[i]));
      xp[i] += e;
      J.col(i) = (f(xp) - r0) / e;
    }
    return J.allFinite();
  }

  // Broyden's method from x, whose residual r is known, with Jacobian estimate J. Stops
  // with x, r at the last accepted point (the last evaluation of f, except on a
  // divergence, where f is evaluated at x again so the node buffer matches x).
  template <typename F>
  static bool broyden(F& f, Vec6& x, Vec6& r, Mat6& J, double tol, int max_evals) {
    int evals = 0;
    const double r0 = rnorm(r);
    if (!std::isfinite(r0)) return false;
    while (rnorm(r) > tol) {
      if (evals >= max_evals) return false;
      const Vec6 dx = -J.partialPivLu().solve(r);
      if (!dx.allFinite()) return false;
      const Vec6 xn = x + dx;
      const Vec6 rn = f(xn);
      ++evals;
      if (!rn.allFinite() || rnorm(rn) > 10.0 * std::max(r0, 1.0)) {
        f(x);
        return false;
      }
      J.noalias() += (rn - r - J * dx) * (dx.transpose() / dx.squaredNorm());
      x = xn;
      r = rn;
    }
    return true;
  }

  // Continuation in the boundary angular velocities (fallback for data far from the
  // guess): lambda from 0 (rest to rest, where the guess is the exact solution) to 1,
  // Newton at each step from the previous solution, adaptive increments.
  template <typename F>
  static bool continuation(RiemannianCubic& c, F& f, Vec6& x, double tol, int max_evals, Vec6& r) {
    const Vec3 wa = c.w_a_, wb = c.w_b_;
    int evals = 0;
    auto counted = [&](const Vec6& xx) {
      ++evals;
      return f(xx);
    };
    c.w_a_.setZero();
    c.w_b_.setZero();
    Vec6 xs = initial_guess(c.q_a_, c.w_a_, c.q_b_, c.w_b_, c.T_);
    bool ok = newton(counted, xs, 1e-9, max_evals, r);
    double lambda = 0, step = 0.25;
    while (ok && lambda < 1.0 && evals < max_evals) {
      const double next = std::min(1.0, lambda + step);
      c.w_a_ = next * wa;
      c.w_b_ = next * wb;
      Vec6 xt = xs;
      if (newton(counted, xt, next < 1.0 ? 1e-9 : tol, max_evals - evals, r)) {
        xs = xt;
        lambda = next;
        step = std::min(0.5, 1.5 * step);
      } else {
        step *= 0.5;
        if (step < 1.0 / 256) break;
      }
    }
    c.w_a_ = wa;
    c.w_b_ = wb;
    if (!(ok && lambda == 1.0)) {
      r = f(x);  // leave the node buffer at x
      return false;
    }
    x = xs;
    r = f(x);
    return rnorm(r) <= tol;
  }

  // Newton with a finite-difference Jacobian and backtracking (fallback).
  template <typename F>
  static bool newton(F& f, Vec6& x, double tol, int max_evals, Vec6& r) {
    r = f(x);
    int evals = 1;
    Mat6 J;
    while (rnorm(r) > tol && evals + 7 <= max_evals) {
      if (!finite_difference_jacobian(f, x, r, J)) break;
      evals += 6;
      const Vec6 dx = -J.partialPivLu().solve(r);
      if (!dx.allFinite()) break;
      double step = 1.0;
      bool accepted = false;
      while (step > 1.0 / 64 && evals < max_evals) {
        const Vec6 xn = x + step * dx;
        const Vec6 rn = f(xn);
        ++evals;
        if (rn.allFinite() && rnorm(rn) < (1.0 - 1e-4 * step) * rnorm(r)) {
          x = xn;
          r = rn;
          accepted = true;
          break;
        }
        step *= 0.5;
      }
      if (!accepted) break;
    }
    r = f(x);  // the node buffer must hold the accepted point
    return rnorm(r) <= tol;
  }
};

Vec6 RiemannianCubic::initial_guess(const Quat& q_a, const Vec3& w_a, const Quat& q_b, const Vec3& w_b,
                                    double T) {
  const Vec3 phi = so3_log_quat<double>(q_a.conjugate() * q_b);
  const Vec3 xb = so3_right_jacobian_inverse<double>(phi) * w_b;
  const Vec3 c2 = (3.0 * phi / T - 2.0 * w_a - xb) / T;
  const Vec3 c3 = (w_a + xb - 2.0 * phi / T) / (T * T);
  Vec6 x;
  x.head<3>() = 2.0 * c2 * (T * T);
  x.tail<3>() = (6.0 * c3 - 0.5 * w_a.cross(2.0 * c2)) * (T * T * T);
  return x;
}

CubicBvpResult RiemannianCubic::solve(const Quat& q_a, const Vec3& w_a, const Quat& q_b, const Vec3& w_b,
                                      double T, const CubicBvpOptions& options) {
  using S = Shooting;
  CubicBvpResult result;
  q_a_ = q_a.normalized();
  q_b_ = q_b.normalized();
  w_a_ = w_a;
  w_b_ = w_b;
  T_ = T;
  valid_ = false;

  Vec6 x = initial_guess(q_a_, w_a, q_b_, w_b, T);  // scaled unknowns
  const Vec3 phi = so3_log_quat<double>(q_a_.conjugate() * q_b_);
  const Vec6 x_guess = x;

  int n = options.steps;
  if (n == 0) {
    // Fitted on the benchmark distribution: rotation scale plus the square root of the
    // guessed |w'(0)| T^2 (98% of cases then need no refinement).
    const double s = phi.norm() + 0.5 * T * (w_a.norm() + w_b.norm());
    n = std::clamp(int(std::ceil(0.5 * s + std::sqrt(x.head<3>().norm()))), 4, kMaxSteps);
  }

  // Level 1: coarse integrator. Finite-difference Jacobian at the guess, Broyden to a
  // loose tolerance (the coarse model is only ~1e-2..1e-3 accurate), and a fresh
  // finite-difference Jacobian at the coarse solution: with it the accurate level
  // converges in three to four Broyden steps.
  Mat6 J;
  {
    cubic_detail::TaylorNode<kCoarseOrder> coarse[kMaxSteps / 2 + 1];  // scratch, ~24 kB stack
    const int nc = std::max(2, n / 2);
    const double hc = T / nc;
    auto F1 = [&](const Vec6& xx) {
      ++result.coarse_iterations;
      return S::residual<kCoarseOrder>(*this, coarse, nc, hc, xx);
    };
    Vec6 r1 = F1(x);
    if (!S::finite_difference_jacobian(F1, x, r1, J) || !S::broyden(F1, x, r1, J, 1e-6, 30) ||
        !S::finite_difference_jacobian(F1, x, r1, J)) {
      // coarse stage failed: the accurate stage starts from the guess (Newton)
      x = x_guess;
      J.setZero();
    }
  }

  // Level 2: accurate integrator; refine the steps while truncation is too large.
  bool ok = false;
  for (;;) {
    if (int(nodes_.size()) < n + 1) nodes_.resize(n + 1);
    steps_ = n;
    h_ = T / n;
    auto F2 = [&](const Vec6& xx) {
      ++result.iterations;
      return S::residual<kOrder>(*this, nodes_.data(), steps_, h_, xx);
    };
    Vec6 r = F2(x);
    ok = false;
    if (J.allFinite() && J.squaredNorm() > 0)
      ok = S::broyden(F2, x, r, J, options.tolerance, std::max(1, options.max_iterations / 4));
    if (!ok) {
      // Fallback: damped Newton from the better of the current point and the guess.
      if (S::rnorm(F2(x_guess)) < S::rnorm(F2(x))) x = x_guess;
      ok = S::newton(F2, x, options.tolerance, options.max_iterations, r);
    }
    if (!ok && options.continuation) {
      const Vec6 r_before = r;
      const Vec6 x_before = x;
      ok = S::continuation(*this, F2, x, options.tolerance, 20 * options.max_iterations, r);
      if (!ok && S::rnorm(r_before) < S::rnorm(r)) {  // keep the better of the two
        x = x_before;
        r = F2(x);
      }
    }
    result.residual = S::rnorm(r);
    double trunc = 0;
    for (int k = 0; k < steps_; ++k) trunc = std::max(trunc, cubic_detail::truncation(nodes_[k], h_, T));
    result.truncation = trunc;
    result.steps = steps_;
    if (options.steps != 0 || trunc <= options.truncation_tolerance || n >= kMaxSteps ||
        !std::isfinite(result.residual) || !std::isfinite(trunc))
      break;
    // truncation ~ h^K: grow n by the factor that meets the tolerance, with 10% margin
    const double grow = 1.1 * std::pow(trunc / options.truncation_tolerance, 1.0 / kOrder);
    n = std::min(kMaxSteps, std::max(n + 1, int(std::ceil(n * grow))));
    if (!ok) {
      x = x_guess;
      J.setZero();
    }
  }
  if (!std::isfinite(result.residual) || result.residual > 1e-6) {
    result.status = PlanStatus::kNotConverged;
    return result;
  }
  result.status = result.residual <= options.tolerance ? PlanStatus::kOk : PlanStatus::kToleranceNotReached;
  cost_ = 0;
  for (int k = 0; k < steps_; ++k) cost_ += cubic_detail::step_cost(nodes_[k], h_);
  valid_ = true;
  return result;
}

void RiemannianCubic::sample(double t, Quat& q, Vec3& w, Vec3& dw, Vec3& ddw) const {
  t = std::clamp(t, 0.0, T_);
  int k = int(t / h_);
  if (k >= steps_) k = steps_ - 1;
  cubic_detail::evaluate(nodes_[k], t - k * h_, q, w, dw, ddw);
}

Vec3 RiemannianCubic::first_integral() const {
  const auto& n0 = nodes_[0];
  const Vec3 w(n0.w[0][0], n0.w[0][1], n0.w[0][2]), dw(n0.w[1][0], n0.w[1][1], n0.w[1][2]);
  const Vec3 ddw(2 * n0.w[2][0], 2 * n0.w[2][1], 2 * n0.w[2][2]);
  return ddw + w.cross(dw);
}

}  // namespace juggler::planning
