#pragma once
// juggler::nls::LevenbergMarquardt: a header-only nonlinear least-squares solver,
//
//   minimise  cost(x) = 1/2 sum_b rho(|r_b(x)|^2)   over x in R^n, optionally within a box lo <= x <= hi,
//
// r_b the blocks of loss_block_size consecutive residuals and rho the robust loss of
// LmOptions.loss (trivial by default: cost = 1/2 |r(x)|^2), templated on a residual
// functor (the concept is documented in residual_function.h: compile-time sizes
// NUM_PARAMETERS / NUM_RESIDUALS or Eigen::Dynamic with an optional MAX_*, a templated
// `bool operator()(const T* x, T* r) const`, an optional analytic Jacobian
// `bool operator()(const double* x, double* r, double* J) const`). The options, statuses
// and summary are in lm_options.h; losses and covariance are documented in docs/nls.md.
//
//   struct Rosenbrock {
//     static constexpr int NUM_PARAMETERS = 2, NUM_RESIDUALS = 2;
//     template <typename T> bool operator()(const T* x, T* r) const {
//       r[0] = T(10.0) * (x[1] - x[0] * x[0]);
//       r[1] = T(1.0) - x[0];
//       return true;
//     }
//   };
//   juggler::nls::LevenbergMarquardt<Rosenbrock> solver;   // the workspace: keep and reuse
//   Eigen::Vector2d x(-1.2, 1.0);
//   const juggler::nls::LmSummary s = solver.solve(Rosenbrock{}, x);
//   if (juggler::nls::is_ok(s.status)) ...   // converged (s.converged_by: which criterion)
//   Eigen::Matrix2d cov;
//   if (juggler::nls::usable(solver.covariance(cov).status)) ...   // s2 (J^T J)^-1 at x
//
// Method. Each iteration solves the damped linear least-squares problem
//     min_d |J d + r|^2 + lambda |D d|^2
// through a Householder QR of J (computed once per accepted point; never the normal
// equations, so accuracy follows cond(J), not cond(J)^2) and a Givens elimination of
// the damping rows for each lambda (More 1978 / MINPACK's qrsolv, without pivoting).
// D is Marquardt's scaling: the running maximum of the Jacobian column norms, which makes
// the iteration invariant to the units of the parameters. lambda follows Nielsen's rule
// (1999): after a step with gain ratio rho > 0 it is multiplied by
// max(1/3, 1 - (2 rho - 1)^3); after a rejected step by nu (nu = 2, 4, 8, ...).
// With a robust loss, r and J are those of the corrected least-squares model of the
// robust cost (robust_loss.h: Triggs' correction as Ceres applies it), refreshed at each
// accepted point; the gain ratio compares with the robust cost itself.
//
// The iteration (run(), top to bottom), in named steps:
//  1. gauss_newton_trial: after a very successful step (rho >= 0.75) the Gauss-Newton
//     step of the new point (computed there anyway, for the step criterion) is tried
//     first when its scaled length is within twice that of the step just taken (MINPACK's
//     trust-region rule): quadratic convergence without waiting for lambda to decay by 3
//     per step. A rejected Gauss-Newton trial leaves lambda as it was.
//  2. damped_step: otherwise the step at the current lambda.
//  3. geodesic_correction (optional; Transtrum & Sethna 2012): where the linear model
//     has just done poorly (start, after a rejection or a gain ratio below 0.25), one
//     residual evaluation gives the second directional derivative and a second-order
//     correction of the step.
//  4. evaluate_trial: the trial point's residuals (with its Jacobian, in autodiff and
//     analytic modes: needed anyway when the step is accepted, the common case) and the
//     gain ratio.
//  5. accept (new point: loss correction, QR, criteria; lambda decreases) or reject
//     (lambda increases).
// Cost per iteration: one evaluation with the Jacobian at the trial point (the residuals
// come with it and are never re-evaluated), a Householder QR at accepted points only, and
// one Givens factorisation per lambda, shared by the step and its geodesic correction.
// The QR applies its reflectors two at a time (one pass of two dots and one update pass
// per column, for the trailing columns and r together, in column kernels over groups of
// columns; the update pass also yields the norm the next reflector needs) and scales each
// reflector by a reciprocal; a Givens rotation whose cosine rounds to 1 skips its square
// root. The column kernels are detail/column_kernels.h (SIMD packets by default, plain
// Eigen with JUGGLER_NLS_PLAIN_KERNELS; the second template argument selects them).
// Optional: box bounds (projection of each trial point, and variables held at a bound
// whose gradient pushes outwards).
//
// Stopping criteria, evaluated at every accepted point with the QR of J at hand; each is
// a statement about the returned x, so a status never claims more than was reached:
//  - gradient:  max_j |J_j . r| / (|J_j| |r|) <= gradient_tolerance: the cosine between
//               the residual and every (free) Jacobian column, scale invariant;
//  - function:  the largest relative cost reduction the local linear model predicts,
//               (cost - min_d model(d)) / cost, is <= function_tolerance: no step can
//               reduce the cost by more than that fraction (to first order);
//  - step:      the (nearly undamped) Gauss-Newton step d satisfies
//               |d_j| <= step_tolerance * (|x_j| + step_tolerance) for every j: each
//               parameter is that close, relative, to where the model puts the minimum.
// The criteria use the Gauss-Newton step of the current point, never the damped step
// (a heavily damped step is small even far from a minimum).
//
// Covariance: covariance() after a solve gives s2 (J^T J)^-1 at the returned point from
// the QR factor R already at hand (covariance.h), with a status for rank deficiency.
//
// Real-time use: solve() and covariance() never throw and never allocate when the sizes
// are fixed or bounded (MAX_*); with unbounded dynamic sizes they allocate on the first
// solve (or a size change) only. A solver object is the workspace; reuse it across solves.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "juggler/nls/covariance.h"
#include "juggler/nls/detail/column_kernels.h"
#include "juggler/nls/lm_options.h"
#include "juggler/nls/residual_function.h"
#include "juggler/nls/robust_loss.h"

namespace juggler::nls {

template <typename Functor, typename Kernels = detail::DefaultKernels>
class LevenbergMarquardt {
 public:
  using Traits = ResidualTraits<Functor>;
  static constexpr int kN = Traits::kParameters;
  static constexpr int kM = Traits::kResiduals;
  static constexpr int kMaxN = Traits::kMaxParameters;
  static constexpr int kMaxM = Traits::kMaxResiduals;
  using ParameterVector = Eigen::Matrix<double, kN, 1, 0, kMaxN, 1>;
  using ResidualVector = Eigen::Matrix<double, kM, 1, 0, kMaxM, 1>;
  using JacobianMatrix = Eigen::Matrix<double, kM, kN, Eigen::ColMajor, kMaxM, kMaxN>;
  using SquareMatrix = Eigen::Matrix<double, kN, kN, Eigen::ColMajor, kMaxN, kMaxN>;

  explicit LevenbergMarquardt(const LmOptions& options = LmOptions()) { set_options(options); }

  /// Validates (throws std::invalid_argument) and stores the options.
  void set_options(const LmOptions& options) {
    options.validate();
    if (!Traits::supports(options.jacobian))
      throw std::invalid_argument(std::string("LmOptions.jacobian = ") + to_string(options.jacobian) +
                                  ": the functor does not provide it (analytic needs operator()(x, r, J), "
                                  "autodiff a templated operator() and a compile-time parameter count)");
    options_ = options;
    // The mode resolved once: kAutomatic never reaches the evaluator's dispatch. (With the
    // mode resolved per call, GCC 12.2 at -O2 took the wrong branch of that dispatch in one
    // formulation of start() -- jump threading; -fno-thread-jumps and clang were right.)
    mode_ = Traits::resolve(options.jacobian);
    trial_jacobian_ = mode_ != JacobianMode::kCentralDifference;
    use_loss_ = !options.loss.trivial();
    evaluator_.central_step = options.central_difference_step;
  }
  const LmOptions& options() const { return options_; }

  /// Box bounds lo <= x <= hi (entries may be +-infinity). Throws std::invalid_argument on
  /// NaN or lo > hi. The start point of a solve is projected into the box.
  void set_bounds(const ParameterVector& lower, const ParameterVector& upper) {
    if (lower.size() != upper.size()) throw std::invalid_argument("LevenbergMarquardt::set_bounds: sizes differ");
    for (Eigen::Index j = 0; j < lower.size(); ++j) {
      if (std::isnan(lower[j]) || std::isnan(upper[j]) || lower[j] > upper[j])
        throw std::invalid_argument("LevenbergMarquardt::set_bounds: bound " + std::to_string(j) +
                                    " must satisfy lower <= upper, both not NaN");
    }
    lower_ = lower;
    upper_ = upper;
    has_bounds_ = true;
  }
  void clear_bounds() { has_bounds_ = false; }
  bool has_bounds() const { return has_bounds_; }

  /// Minimises the cost from x; x is overwritten with the result. Never throws.
  LmSummary solve(const Functor& f, ParameterVector& x) {
    const auto t0 = std::chrono::steady_clock::now();
    LmSummary s;
    factor_at_x_ = false;
    s.status = run(f, x, s);
    s.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return s;
  }

  /// Residuals r(x) (before any loss) at the returned point of the last solve (when it
  /// was usable).
  const ResidualVector& residuals() const { return use_loss_ ? r_raw_ : r_; }

  /// Parameter covariance at the point returned by the last solve, from the Jacobian
  /// there (with a robust loss: the corrected one, as Ceres does): s2 (J^T J)^-1 with
  /// s2 = 2 cost / (m - n), or (J^T J)^-1 unscaled (covariance.h, docs/nls.md). cov is
  /// resized to n x n (NaN unless the status is usable). A parameter held at a bound has a
  /// zero Jacobian column: the problem is then rank deficient. Never throws; no
  /// allocation for fixed or bounded sizes.
  CovarianceResult covariance(SquareMatrix& cov, const CovarianceOptions& options = {}) const {
    if (n_ > 0 && (cov.rows() != n_ || cov.cols() != n_)) cov.resize(n_, n_);
    if (!factor_at_x_) {
      cov.setConstant(std::numeric_limits<double>::quiet_NaN());
      return CovarianceResult{};
    }
    return detail::covariance_from_r(R_, n_, m_, cost_, options, cov);
  }

 private:
  using Ops = detail::ColumnOps<Kernels>;

  // ---- sizes --------------------------------------------------------------------------
  // The parameter count as a compile-time constant when it is one: every O(n) and O(n^2)
  // loop below then has a fixed trip count and unrolls.
  int np() const {
    if constexpr (kN != Eigen::Dynamic) return kN;
    else return n_;
  }

  void resize(int n, int m) {
    n_ = n;
    m_ = m;
    if (x_new_.size() != n) {
      x_new_.resize(n); d_.resize(n); dg_.resize(n); step_.resize(n); accel_.resize(n);
      qtr_.resize(n); g_.resize(n); D_.resize(n); colnorm_.resize(n); colsq_.resize(n);
      colsq_new_.resize(n); rd_.resize(n); rhs_.resize(n); row_.resize(n); tau_.resize(n);
      active_.resize(n); R_.resize(n, n); S_.resize(n, n); Gc_.resize(n, n); Gs_.resize(n, n);
    }
    if (r_.size() != m) { r_.resize(m); r_new_.resize(m); r_probe_.resize(m); qtr_full_.resize(m); }
    if (use_loss_ && r_raw_.size() != m) { r_raw_.resize(m); loss_scale_.resize(m); loss_alpha_.resize(m); }
    if (J_.rows() != m || J_.cols() != n) { J_.resize(m, n); J_new_.resize(m, n); }
    evaluator_.resize(n, m);
  }

  static bool all_finite(const double* p, int k) {
    for (int i = 0; i < k; ++i)
      if (!std::isfinite(p[i])) return false;
    return true;
  }

  // ---- Jacobian checks -------------------------------------------------------------
  // Squared column norms of an m x n Jacobian into sq; false when an entry is not finite.
  // (A non-finite norm is re-checked entry by entry: a finite Jacobian with entries above
  // 1e154 overflows the squares only.)
  bool jacobian_finite(const JacobianMatrix& J, ParameterVector& sq) const {
    const int n = np();
    double total = 0;
    for (int j = 0; j < n; ++j) {
      sq[j] = J.col(j).squaredNorm();
      total += sq[j];
    }
    if (std::isfinite(total)) return true;
    return all_finite(J.data(), n * m_);
  }
  // ---- robust loss ----------------------------------------------------------------------
  // The cost of the raw residuals r; false when r or the cost is not finite.
  bool cost_of(const ResidualVector& r, double& cost) const {
    if (!use_loss_) {
      cost = 0.5 * r.squaredNorm();
      return std::isfinite(cost);
    }
    double raw = 0;
    cost = detail::robust_cost(options_.loss, r.data(), m_, options_.loss_block_size, &raw);
    return std::isfinite(raw) && std::isfinite(cost);
  }

  // With a loss, at a new point: r_raw_ and J_ hold the raw residuals and Jacobian; r_
  // and J_ become those of the corrected model (robust_loss.h), colsq_ its column norms,
  // and loss_scale_ / loss_alpha_ keep each block's correction (for the geodesic probe).
  bool correct_point() {
    r_ = r_raw_;
    detail::correct(options_.loss, r_.data(), J_.data(), m_, np(), options_.loss_block_size, loss_scale_.data(),
                    loss_alpha_.data());
    return jacobian_finite(J_, colsq_) && all_finite(r_.data(), m_);
  }

  // ---- linear algebra -----------------------------------------------------------------
  // Householder QR of J_ in place (R in the upper triangle, reflectors below; the same
  // reflectors as Eigen's makeHouseholder), applied to r at the same time:
  // qtr_full_ = Q^T r, qtr_ = its head. Columns of active variables are zeroed before.
  void factorize() {
    const int n = np(), m = m_;
    const int k_end = std::min(n, m);
    qtr_full_ = r_;
    double* A = J_.data();
    auto col = [&](int j, int row) { return A + static_cast<Eigen::Index>(j) * m + row; };
    // Householder vector of column k from row k (tail = its squared norm below row k):
    // tau_k, the essential part scaled in place, beta on the diagonal. False: no reflection.
    auto make_reflector = [&](int k, double tail) {
      double* ck = col(k, k);
      const int len = m - k;
      const double c0 = ck[0];
      if (tail <= (std::numeric_limits<double>::min)()) {
        tau_[k] = 0;  // already triangular in this column: no reflection
        return false;
      }
      double beta = std::sqrt(c0 * c0 + tail);
      if (c0 >= 0) beta = -beta;
      // Scaled by the reciprocal: a multiplication per entry instead of a division (the
      // reflector differs from Eigen's by rounding only).
      Eigen::Map<Eigen::VectorXd>(ck + 1, len - 1) *= 1.0 / (c0 - beta);
      tau_[k] = (beta - c0) / beta;
      ck[0] = beta;
      return true;
    };
    double* cols[Ops::kGroup];
    // Columns first .. n-1 and then r, from row `row`, in groups of `group`: calls
    // apply(pointers, count) per group; returns the first group's result.
    auto for_groups = [&](int first, int row, int group, auto&& apply) {
      const int total = n - first + 1;
      double first_result = -1;
      for (int c = 0; c < total; c += group) {
        const int g = std::min(group, total - c);
        for (int t = 0; t < g; ++t) {
          const int j = first + c + t;
          cols[t] = j < n ? col(j, row) : qtr_full_.data() + row;
        }
        const double res = apply(static_cast<double* const*>(cols), g);
        if (c == 0) first_result = res;
      }
      return first_result;
    };
    double next_tail = -1;  // tail norm of column k below row k from the last pass, if known
    int k = 0;
    while (k < k_end) {
      const int len = m - k;
      const double tail = next_tail >= 0 ? next_tail : Ops::dot(col(k, k + 1), col(k, k + 1), len - 1);
      next_tail = -1;
      if (!make_reflector(k, tail)) {
        ++k;
        continue;
      }
      const double* e1 = col(k, k + 1);
      const double tau1 = tau_[k];
      bool paired = false;
      if (k + 1 < k_end && len >= 3) {
        // Column k+1 alone, then its reflector, then both reflectors on the rest in one pass.
        double* c1 = col(k + 1, k);
        const double t1 = Kernels::template reflect<1>(e1, tau1, &c1, len);
        paired = make_reflector(k + 1, t1);
        if (paired) {
          const double* e2 = col(k + 1, k + 2);
          const double e12 = e1[0] + Ops::dot(e2, e1 + 1, len - 2);
          const double tau2 = tau_[k + 1];
          const double t2 = for_groups(k + 2, k, Ops::kGroup2, [&](double* const* y, int g) {
            return Ops::reflect2_columns(e1, tau1, e2, tau2, e12, y, g, len);
          });
          if (k + 2 < n) next_tail = t2;
          k += 2;
          continue;
        }
        // Column k+1 needs no reflection: H_k alone on the rest (tail of k+2 unknown).
        for_groups(k + 2, k, Ops::kGroup, [&](double* const* y, int g) { return Ops::reflect_columns(e1, tau1, y, g, len); });
        k += 2;
        continue;
      }
      // The last reflector (or m < n): the trailing columns and r in groups, one pass over
      // the reflector per group, which also gives the tail norm of column k + 1.
      const double t0 =
          for_groups(k + 1, k, Ops::kGroup, [&](double* const* y, int g) { return Ops::reflect_columns(e1, tau1, y, g, len); });
      if (k + 1 < n) next_tail = t0;
      ++k;
    }
    R_.setZero();
    for (int j = 0; j < n; ++j)
      for (int i = 0; i <= std::min(j, k_end - 1); ++i) R_(i, j) = J_(i, j);
    qtr_.setZero();
    for (int i = 0; i < k_end; ++i) qtr_[i] = qtr_full_[i];
  }

  // v <- Q^T v for a residual-sized vector v (only its head n is used afterwards).
  void apply_qt(ResidualVector& v) const {
    const int n = np(), m = m_;
    const int k_end = std::min(n, m);
    const double* A = J_.data();
    for (int k = 0; k < k_end; ++k) {
      if (tau_[k] == 0) continue;
      double* col = v.data() + k;
      Kernels::template reflect<1>(A + static_cast<Eigen::Index>(k) * m + k + 1, tau_[k], &col, m - k);
    }
  }

  // Factorises [R; sqrt(lambda) D] = G^T [S; 0] by Givens elimination of the damping rows
  // (MINPACK's qrsolv without pivoting) and stores the rotations, so that the damped
  // solve for several right-hand sides (the step and its geodesic correction) costs one
  // factorisation. Variables with D_j = 0 get no damping row.
  void damped_factor(double lambda) {
    const int n = np();
    S_ = R_;
    const double sl = std::sqrt(lambda);
    factor_sqrt_lambda_ = sl;
    for (int j = 0; j < n; ++j) {
      const double dj = sl * D_[j];
      if (dj == 0) continue;
      for (int i = j + 1; i < n; ++i) row_[i] = 0;
      row_[j] = dj;
      for (int k = j; k < n; ++k) {
        const double rk = row_[k];
        if (rk == 0) {
          Gc_(k, j) = 1;
          Gs_(k, j) = 0;
          continue;
        }
        const double skk = S_(k, k);
        double c, sn;
        if (std::abs(skk) < std::abs(rk)) {
          const double cot = skk / rk;
          sn = 1.0 / std::sqrt(1.0 + cot * cot);
          c = sn * cot;
        } else {
          const double t = rk / skk;
          if (std::abs(t) < 1e-8) {
            // 1 + t^2 rounds to 1: the same c and sn as the formula, without the sqrt (the
            // common case of the nearly undamped Gauss-Newton factorisation).
            c = 1.0;
            sn = t;
          } else {
            c = 1.0 / std::sqrt(1.0 + t * t);
            sn = c * t;
          }
        }
        Gc_(k, j) = c;
        Gs_(k, j) = sn;
        S_(k, k) = c * skk + sn * rk;
        for (int i = k + 1; i < n; ++i) {
          const double ski = S_(k, i), ri = row_[i];
          S_(k, i) = c * ski + sn * ri;
          row_[i] = -sn * ski + c * ri;
        }
      }
    }
  }

  // Solves min |R d + b|^2 + lambda |D d|^2 with the factorisation of damped_factor.
  // out may alias nothing else. A zero pivot (no curvature, no damping) gives d_k = 0.
  template <typename V>
  void damped_apply(const V& b, ParameterVector& out) {
    const int n = np();
    for (int i = 0; i < n; ++i) rhs_[i] = b[i];
    for (int j = 0; j < n; ++j) {
      if (factor_sqrt_lambda_ * D_[j] == 0) continue;
      double rb = 0;
      for (int k = j; k < n; ++k) {
        const double c = Gc_(k, j), sn = Gs_(k, j);
        const double bk = rhs_[k];
        rhs_[k] = c * bk + sn * rb;
        rb = -sn * bk + c * rb;
      }
    }
    for (int k = n - 1; k >= 0; --k) {
      double sum = -rhs_[k];
      for (int i = k + 1; i < n; ++i) sum -= S_(k, i) * out[i];
      out[k] = S_(k, k) != 0 ? sum / S_(k, k) : 0.0;
    }
  }

  // rd_ = R d (R upper triangular).
  void times_r(const ParameterVector& d) {
    const int n = np();
    for (int i = 0; i < n; ++i) {
      double sum = 0;
      for (int j = i; j < n; ++j) sum += R_(i, j) * d[j];
      rd_[i] = sum;
    }
  }

  // Reduction of the cost predicted by the linear model for step d: -(qtr + Rd/2).(Rd).
  double predicted_reduction(const ParameterVector& d) {
    times_r(d);
    const int n = np();
    double sum = 0;
    for (int i = 0; i < n; ++i) sum += (qtr_[i] + 0.5 * rd_[i]) * rd_[i];
    return -sum;
  }

  // ---- per accepted point ---------------------------------------------------------------
  // Given r_, J_ (fresh, finite; with a loss the corrected ones), cost_ and the squared
  // column norms colsq_ at x: scaling, active set, QR, gradient, the three criteria.
  // Returns the status if a criterion is met, or kNotYet.
  LmStatus prepare(const ParameterVector& x, LmSummary& s) {
    const int n = np();
    const double rnorm = use_loss_ ? r_.norm() : std::sqrt(2.0 * cost_);
    double cmax = 0;
    for (int j = 0; j < n; ++j) {
      colnorm_[j] = std::sqrt(colsq_[j]);
      cmax = std::max(cmax, colnorm_[j]);
    }
    for (int j = 0; j < n; ++j) {
      if (options_.scaling == LmScaling::kNone) D_[j] = 1.0;
      else if (options_.scaling == LmScaling::kJacobi)
        D_[j] = cmax > 0 ? std::max(colnorm_[j], 1e-6 * cmax) : 1.0;
      else if (first_point_) D_[j] = colnorm_[j] > 0 ? colnorm_[j] : 1.0;
      else D_[j] = std::max(D_[j], colnorm_[j]);
    }
    first_point_ = false;
    // Gradient from J before the QR: g = J^T r.
    Ops::dot_columns(r_.data(), J_.data(), m_, n, m_, g_.data());
    // Active set: at a bound with the descent direction -g pointing out of the box.
    for (int j = 0; j < n; ++j) {
      bool act = false;
      if (has_bounds_) act = (x[j] <= lower_[j] && g_[j] > 0) || (x[j] >= upper_[j] && g_[j] < 0);
      active_[j] = act ? 1 : 0;
      if (act) J_.col(j).setZero();
    }
    double gmax = 0, gcos = 0;
    for (int j = 0; j < n; ++j) {
      if (active_[j]) continue;
      gmax = std::max(gmax, std::abs(g_[j]));
      if (colnorm_[j] > 0 && rnorm > 0) gcos = std::max(gcos, std::abs(g_[j]) / (colnorm_[j] * rnorm));
    }
    s.gradient_max_norm = gmax;
    s.relative_gradient = gcos;
    if (!std::isfinite(gmax)) return LmStatus::kNonFinite;
    factorize();
    factor_at_x_ = true;  // R_ is the factor of J at x: covariance() may use it
    // Nearly undamped Gauss-Newton step (a tiny lambda regularises rank deficiency).
    damped_factor(kGaussNewtonDamping);
    damped_apply(qtr_, d_);
    double rel_step = 0;
    for (int j = 0; j < n; ++j)
      rel_step = std::max(rel_step, std::abs(d_[j]) / (std::abs(x[j]) + options_.step_tolerance));
    // The linear model's full gain 1/2 |qtr|^2, and the part of it the regularised step
    // leaves unexplained (a direction the tiny damping suppressed: near rank deficiency,
    // a parameter drifting to a plateau). The step criterion may only be claimed when
    // that part is below the precision of the cost.
    times_r(d_);
    double unexplained = 0, full = 0;
    for (int i = 0; i < n; ++i) {
      unexplained += (qtr_[i] + rd_[i]) * (qtr_[i] + rd_[i]);
      full += qtr_[i] * qtr_[i];
    }
    unexplained *= 0.5;
    const double rel_red = cost_ > 0 ? 0.5 * full / cost_ : 0.0;
    s.relative_step = rel_step;
    s.relative_reduction = rel_red;
    if (!std::isfinite(rel_step) || !std::isfinite(rel_red)) return LmStatus::kNonFinite;
    if (gcos <= options_.gradient_tolerance) return converged_by(s, LmCriterion::kGradient);
    if (rel_step <= options_.step_tolerance && unexplained <= options_.function_tolerance * cost_)
      return converged_by(s, LmCriterion::kStep);
    return kNotYet;
  }

  void project(ParameterVector& x) const {
    if (!has_bounds_) return;
    x = x.cwiseMax(lower_).cwiseMin(upper_);
  }

  // A criterion was met: kOk, the criterion in the summary.
  static LmStatus converged_by(LmSummary& s, LmCriterion c) {
    s.converged_by = c;
    return LmStatus::kOk;
  }

  // ---- the iteration ----------------------------------------------------------------------
  // "Not yet": no criterion met, no failure (prepare, accept and reject return it to go on).
  static constexpr LmStatus kNotYet = LmStatus::kMaxIterations;

  enum class Trial { kNone, kFailed, kNonFinite, kWorse };  // outcome of the last trial
  struct Iteration {
    double lambda = 0;
    double nu = 2.0;
    double last_rho = 0;   // gain ratio of the last accepted step (0 after a rejection)
    double gn_radius = 0;  // > 0: a Gauss-Newton trial comes next if within it
    Trial last = Trial::kNone;
    bool gn_trial = false;  // this iteration's step is the Gauss-Newton step
    double rho = -1;        // this iteration's gain ratio
    double cost_new = 0;    // cost at this iteration's trial point
  };

  LmStatus run(const Functor& f, ParameterVector& x, LmSummary& s) {
    LmStatus st = start(f, x, s);
    if (st != kNotYet) return st;
    const int n = np();
    Iteration it;
    it.lambda = options_.initial_damping;
    while (s.iterations < options_.max_iterations) {
      ++s.iterations;
      // 1-2. The step: the Gauss-Newton trial, or the damped step at lambda.
      it.gn_trial = gauss_newton_trial(it);
      if (!it.gn_trial) damped_step(it.lambda);
      if (!all_finite(step_.data(), n)) return LmStatus::kNonFinite;
      for (int j = 0; j < n; ++j)
        if (active_[j]) step_[j] = 0;
      // 3. Its geodesic correction, where the linear model has just done poorly.
      bool geodesic_ok = true;
      if (!it.gn_trial && options_.geodesic_acceleration && m_ >= n && it.last_rho < kGeodesicSkipRatio)
        geodesic_ok = geodesic_correction(f, x, s);
      // 4. The trial point and its gain ratio.
      x_new_ = x + step_;
      project(x_new_);
      if (!all_finite(x_new_.data(), n)) return LmStatus::kNonFinite;
      step_ = x_new_ - x;  // the step actually taken
      bool accepted = false;
      it.rho = -1;
      if (!geodesic_ok) it.last = Trial::kWorse;
      else if (step_.isZero(0.0)) break;  // below the resolution of x: nothing left to try
      else accepted = evaluate_trial(f, s, it);
      // 5. Acceptance: the new point, or more damping.
      st = accepted ? accept(f, x, s, it) : reject(s, it);
      if (st == LmStatus::kStalled) break;
      if (st != kNotYet) return st;
    }
    return final_status(s, it);
  }

  // Checks the input, evaluates the start point and prepares it.
  LmStatus start(const Functor& f, ParameterVector& x, LmSummary& s) {
    const int n = Traits::num_parameters(f);
    const int m = Traits::num_residuals(f);
    if (n < 1 || m < 1) return LmStatus::kInvalidInput;
    if (kMaxN != Eigen::Dynamic && n > kMaxN) return LmStatus::kInvalidInput;
    if (kMaxM != Eigen::Dynamic && m > kMaxM) return LmStatus::kInvalidInput;
    if (x.size() != n) return LmStatus::kInvalidInput;
    if (has_bounds_ && lower_.size() != n) return LmStatus::kInvalidInput;
    if (m % options_.loss_block_size != 0) return LmStatus::kInvalidInput;
    if (!all_finite(x.data(), n)) return LmStatus::kInvalidInput;
    resize(n, m);
    project(x);
    first_point_ = true;
    ++s.jacobian_evaluations;
    if (!evaluator_.jacobian(f, mode_, x.data(), n, m, r_.data(), J_.data())) return LmStatus::kResidualFailed;
    if (use_loss_) r_raw_ = r_;
    const bool finite = cost_of(r_, cost_);  // r_ is still the raw residual here
    s.initial_cost = s.final_cost = cost_;
    if (!finite) return LmStatus::kNonFinite;
    if (!jacobian_finite(J_, colsq_)) return LmStatus::kNonFinite;
    if (use_loss_ && !correct_point()) return LmStatus::kNonFinite;
    return prepare(x, s);
  }

  // 1. After a very successful step (gain ratio >= 0.75) the next step may be twice as
  // long (MINPACK's trust-region rule): when the Gauss-Newton step d_ of the new point
  // (from prepare) lies within that radius, it is tried first (lambda = 0). Once.
  bool gauss_newton_trial(Iteration& it) {
    if (it.gn_radius <= 0) return false;
    const int n = np();
    double dn = 0;
    for (int j = 0; j < n; ++j) dn += (D_[j] * d_[j]) * (D_[j] * d_[j]);
    const bool trial = std::sqrt(dn) <= it.gn_radius;
    it.gn_radius = 0;
    if (trial) step_ = d_;
    return trial;
  }

  // 2. The damped step at lambda (its factorisation stays for the geodesic correction).
  void damped_step(double lambda) {
    damped_factor(lambda);
    damped_apply(qtr_, step_);
  }

  // 3. Second directional derivative of r along the step from one probe,
  //     r'' ~ (2/h) ((r(x + h d) - r(x)) / h - J d),
  // and the correction a solving the damped problem for it (the same factorisation);
  // the step becomes d + a/2 when 2 |D a| <= geodesic_max_ratio |D d|. False: the
  // correction is too large to trust (the step counts as rejected). A failed probe
  // leaves the step as it is.
  bool geodesic_correction(const Functor& f, const ParameterVector& x, LmSummary& s) {
    const int n = np();
    const double h = options_.geodesic_step;
    x_new_ = x + h * step_;
    project(x_new_);
    ++s.residual_evaluations;
    if (!evaluator_.residuals(f, x_new_.data(), r_probe_.data()) || !std::isfinite(r_probe_.squaredNorm()))
      return true;
    times_r(step_);
    if (use_loss_) {
      // The change of the corrected residual: the Jacobian's correction of r(x + h d) - r(x).
      r_probe_ -= r_raw_;
      detail::correct_vector(r_raw_.data(), loss_scale_.data(), loss_alpha_.data(), m_, options_.loss_block_size,
                             r_probe_.data());
      apply_qt(r_probe_);
      for (int i = 0; i < n; ++i) dg_[i] = (2.0 / h) * (r_probe_[i] / h - rd_[i]);
    } else {
      apply_qt(r_probe_);
      for (int i = 0; i < n; ++i) dg_[i] = (2.0 / h) * ((r_probe_[i] - qtr_full_[i]) / h - rd_[i]);
    }
    damped_apply(dg_, accel_);
    for (int j = 0; j < n; ++j)
      if (active_[j]) accel_[j] = 0;
    const double vs = (D_.cwiseProduct(step_)).norm();
    const double as = (D_.cwiseProduct(accel_)).norm();
    if (!all_finite(accel_.data(), n) || 2.0 * as > options_.geodesic_max_ratio * vs) return false;
    step_ += 0.5 * accel_;
    return true;
  }

  // 4. Residuals at the trial point x_new_ (with its Jacobian in autodiff and analytic
  // modes, in one pass: it is needed anyway when the step is accepted, the common case),
  // the cost there and the gain ratio. True: accepted.
  bool evaluate_trial(const Functor& f, LmSummary& s, Iteration& it) {
    const int n = np();
    bool ok;
    if (trial_jacobian_) {
      ++s.jacobian_evaluations;
      ok = evaluator_.jacobian(f, mode_, x_new_.data(), n, m_, r_new_.data(), J_new_.data());
    } else {
      ++s.residual_evaluations;
      ok = evaluator_.residuals(f, x_new_.data(), r_new_.data());
    }
    if (!ok) {
      it.last = Trial::kFailed;
      return false;
    }
    if (!cost_of(r_new_, it.cost_new) || (trial_jacobian_ && !jacobian_finite(J_new_, colsq_new_))) {
      it.last = Trial::kNonFinite;
      return false;
    }
    const double pred = predicted_reduction(step_);
    // Trivial loss: cost - cost_new = 1/2 sum (r - r_new)(r + r_new), no cancellation of the costs.
    const double actual = use_loss_ ? cost_ - it.cost_new : 0.5 * (r_ - r_new_).dot(r_ + r_new_);
    if (!(actual > 0)) {
      it.last = Trial::kWorse;
      return false;
    }
    it.rho = pred > 0 ? actual / pred : 1.0;
    const bool accepted = it.rho > kMinGainRatio;
    it.last = accepted ? Trial::kNone : Trial::kWorse;
    return accepted;
  }

  // 5a. The trial point becomes the current point: its Jacobian (central differences),
  // loss correction, QR and criteria; lambda decreases by Nielsen's rule.
  LmStatus accept(const Functor& f, ParameterVector& x, LmSummary& s, Iteration& it) {
    const int n = np();
    if (!trial_jacobian_) {
      // Jacobian at the new point; its residuals are those of the trial (not re-evaluated).
      ++s.jacobian_evaluations;
      const bool ok = evaluator_.jacobian(f, mode_, x_new_.data(), n, m_, r_new_.data(), J_new_.data(),
                                          /*residuals_given=*/true);
      if (!ok || !jacobian_finite(J_new_, colsq_new_)) {
        // Keep the consistent pair at x_new_ from the trial: it is better than x.
        x = x_new_;
        if (use_loss_) r_raw_.swap(r_new_);
        else r_.swap(r_new_);
        cost_ = it.cost_new;
        factor_at_x_ = false;
        s.final_cost = cost_;
        ++s.accepted_steps;
        s.damping = it.lambda;
        return ok ? LmStatus::kNonFinite : LmStatus::kResidualFailed;
      }
    }
    if (it.rho >= kGoodGainRatio) {
      double sn = 0;
      for (int j = 0; j < n; ++j) sn += (D_[j] * step_[j]) * (D_[j] * step_[j]);
      it.gn_radius = 2.0 * std::sqrt(sn);
    }
    x = x_new_;
    ++s.accepted_steps;
    J_.swap(J_new_);
    cost_ = it.cost_new;
    if (use_loss_) {
      r_raw_.swap(r_new_);
      if (!correct_point()) {
        factor_at_x_ = false;
        s.final_cost = cost_;
        return LmStatus::kNonFinite;
      }
    } else {
      r_.swap(r_new_);
      colsq_.swap(colsq_new_);
    }
    it.last_rho = it.rho;
    const LmStatus st = prepare(x, s);
    s.final_cost = cost_;
    s.damping = it.lambda;
    if (st != kNotYet) return st;
    const double t = 2.0 * it.rho - 1.0;
    it.lambda *= std::max(1.0 / 3.0, 1.0 - t * t * t);
    it.lambda = std::max(it.lambda, kMinDamping);
    it.nu = 2.0;
    return kNotYet;
  }

  // 5b. The trial point is rejected: converged when the model cannot gain more than
  // function_tolerance and the cost refused to decrease; after a Gauss-Newton trial the
  // damped step at the same lambda comes next; else lambda grows by nu. kStalled: the
  // damping overflowed.
  LmStatus reject(LmSummary& s, Iteration& it) {
    if (it.last == Trial::kWorse && s.relative_reduction <= options_.function_tolerance)
      return converged_by(s, LmCriterion::kFunction);
    if (it.gn_trial) return kNotYet;
    it.lambda *= it.nu;
    it.nu *= 2.0;
    it.last_rho = 0;
    s.damping = it.lambda;
    if (it.lambda > kMaxDamping || !std::isfinite(it.nu)) return LmStatus::kStalled;
    return kNotYet;
  }

  // After the loop: the iteration cap, the last trial's failure, or a stall.
  LmStatus final_status(LmSummary& s, const Iteration& it) const {
    s.final_cost = cost_;
    const bool capped = s.iterations >= options_.max_iterations;
    if (capped && it.last == Trial::kNone) return LmStatus::kMaxIterations;
    switch (it.last) {
      case Trial::kFailed: return LmStatus::kResidualFailed;
      case Trial::kNonFinite: return LmStatus::kNonFinite;
      default: break;
    }
    return capped ? LmStatus::kMaxIterations : LmStatus::kStalled;
  }

  static constexpr double kGaussNewtonDamping = 1e-20;
  static constexpr double kMinDamping = 1e-30;
  static constexpr double kMaxDamping = 1e32;
  static constexpr double kMinGainRatio = 1e-4;
  static constexpr double kGoodGainRatio = 0.75;
  static constexpr double kGeodesicSkipRatio = 0.25;

  LmOptions options_;
  JacobianMode mode_ = JacobianMode::kAutomatic;
  JacobianEvaluator<Functor> evaluator_;
  bool use_loss_ = false;
  bool has_bounds_ = false;
  bool first_point_ = true;
  bool trial_jacobian_ = true;
  bool factor_at_x_ = false;  // R_ is the factor of the Jacobian at the returned point
  int n_ = 0, m_ = 0;
  double cost_ = 0;
  double factor_sqrt_lambda_ = 0;
  ParameterVector lower_, upper_;
  ParameterVector x_new_, d_, dg_, step_, accel_, qtr_, g_, D_, colnorm_, colsq_, colsq_new_, rd_, rhs_, row_, tau_;
  Eigen::Matrix<int, kN, 1, 0, kMaxN, 1> active_;
  ResidualVector r_, r_new_, r_probe_, qtr_full_;
  ResidualVector r_raw_, loss_scale_, loss_alpha_;  // with a loss: raw residuals, block corrections
  JacobianMatrix J_, J_new_;
  SquareMatrix R_, S_, Gc_, Gs_;
};

}  // namespace juggler::nls
