#pragma once
// juggler::nls::LevenbergMarquardt: a header-only nonlinear least-squares solver,
//
//   minimise  cost(x) = 1/2 |r(x)|^2   over x in R^n, optionally within a box lo <= x <= hi,
//
// templated on a residual functor (the concept is documented in residual_function.h:
// compile-time sizes NUM_PARAMETERS / NUM_RESIDUALS or Eigen::Dynamic with an optional
// MAX_*, a templated `bool operator()(const T* x, T* r) const`, an optional analytic
// Jacobian `bool operator()(const double* x, double* r, double* J) const`).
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
//   if (juggler::nls::converged(s.status)) ...
//
// Method. Each iteration solves the damped linear least-squares problem
//     min_d |J d + r|^2 + lambda |D d|^2
// through a Householder QR of J (computed once per accepted point; never the normal
// equations, so accuracy follows cond(J), not cond(J)^2) and a Givens elimination of
// the damping rows for each lambda (Moré 1978 / MINPACK's qrsolv, without pivoting).
// D is Marquardt's scaling: the running maximum of the Jacobian column norms, which makes
// the iteration invariant to the units of the parameters. lambda follows Nielsen's rule
// (1999): after a step with gain ratio rho > 0 it is multiplied by
// max(1/3, 1 - (2 rho - 1)^3); after a rejected step by nu (nu = 2, 4, 8, ...).
// After a very successful step (rho >= 0.75) the Gauss-Newton step of the new point (it
// is computed there anyway, for the step criterion) is tried first when its scaled
// length is within twice that of the step just taken (MINPACK's trust-region rule):
// quadratic convergence without waiting for lambda to decay by 3 per step. A rejected
// Gauss-Newton trial leaves lambda as it was and the damped step follows.
// Cost per iteration: one evaluation with the Jacobian at the trial point (autodiff and
// analytic modes; the residuals come with it and are never re-evaluated), a Householder
// QR at accepted points only, and one Givens factorisation per lambda, shared by the step
// and its geodesic correction. The QR applies its reflectors two at a time (one pass of
// two dots and one update pass per column, for the trailing columns and r together, in
// SIMD kernels over groups of columns; the update pass also yields the norm the next
// reflector needs) and scales each reflector by a reciprocal; a Givens rotation whose
// cosine rounds to 1 skips its square root.
// Optional: geodesic acceleration (Transtrum & Sethna 2012) and box bounds (projection
// of each trial point, and variables held at a bound whose gradient pushes outwards).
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
// Real-time use: solve() never throws and never allocates when the sizes are fixed or
// bounded (MAX_*); with unbounded dynamic sizes it allocates on the first solve (or a
// size change) only. A solver object is the workspace; reuse it across solves.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <Eigen/Householder>

#include "juggler/nls/residual_function.h"

namespace juggler::nls {

/// Why a solve stopped. KDL sign convention: 0..2 converged (the criterion named),
/// 3..4 degraded but usable (the best point found is returned; no criterion met),
/// < 0 failure (the returned x is the last point where the residual was valid, or the
/// start point untouched for invalid input).
enum class LmStatus : int {
  kConvergedGradient = 0,  ///< relative gradient <= gradient_tolerance (incl. zero residual)
  kConvergedFunction = 1,  ///< predicted relative cost reduction <= function_tolerance
  kConvergedStep = 2,      ///< relative Gauss-Newton step <= step_tolerance
  kMaxIterations = 3,      ///< iteration cap reached
  kStalled = 4,            ///< no step reduces the cost (damping overflow), no criterion met
  kResidualFailed = -1,    ///< the residual functor reported failure (and could not be avoided)
  kNonFinite = -2,         ///< a non-finite residual, Jacobian, gradient or step was met
  kInvalidInput = -3,      ///< non-finite start, empty problem, bounds inconsistent, mode unavailable
};

inline const char* to_string(LmStatus s) {
  switch (s) {
    case LmStatus::kConvergedGradient: return "converged: gradient";
    case LmStatus::kConvergedFunction: return "converged: function";
    case LmStatus::kConvergedStep: return "converged: step";
    case LmStatus::kMaxIterations: return "iteration cap reached";
    case LmStatus::kStalled: return "stalled: no cost reduction possible";
    case LmStatus::kResidualFailed: return "residual function failed";
    case LmStatus::kNonFinite: return "non-finite value";
    case LmStatus::kInvalidInput: return "invalid input";
  }
  return "unknown";
}
/// One of the three convergence criteria was met.
constexpr bool converged(LmStatus s) { return static_cast<int>(s) >= 0 && static_cast<int>(s) <= 2; }
/// The returned parameters are a valid (best-so-far) point.
constexpr bool usable(LmStatus s) { return static_cast<int>(s) >= 0; }

/// Diagonal scaling D of the damping term lambda |D d|^2.
enum class LmScaling : int {
  kMarquardt = 0,  ///< D_j = running max of |J_j| (MINPACK mode 1): scale invariant
  kJacobi = 1,     ///< D_j = |J_j| at the current point (Ceres' choice), floored at 1e-6 max|J_j|
  kNone = 2,       ///< D = I (Levenberg's original damping)
};

struct LmOptions {
  /// Cap on iterations (each one solves for a step and evaluates the residual once).
  int max_iterations = 200;
  /// See the stopping criteria at the top of this file. Defaults: the
  /// function criterion bounds the distance to the model's minimum at ~1e-10 standard
  /// errors, the step criterion at ~1e-10 relative.
  double function_tolerance = 1e-12;
  double gradient_tolerance = 1e-14;
  double step_tolerance = 1e-10;
  /// Initial lambda, relative to D^2 (with Marquardt scaling: to the squared column norms).
  double initial_damping = 1e-3;
  LmScaling scaling = LmScaling::kMarquardt;
  JacobianMode jacobian = JacobianMode::kAutomatic;
  /// Geodesic acceleration (Transtrum & Sethna 2012): one extra residual evaluation for a
  /// second-order correction a of the step d, in the iterations where the linear model
  /// has just done poorly (start, after a rejected step or a gain ratio below 0.25); the
  /// corrected step d + a/2 is tried when 2|D a| / |D d| <= geodesic_max_ratio.
  bool geodesic_acceleration = true;
  double geodesic_max_ratio = 0.75;
  double geodesic_step = 0.1;  ///< finite-difference step h of the second directional derivative
  /// Relative step of central differences (kCentralDifference).
  double central_difference_step = 6.0554544523933395e-06;

  /// Throws std::invalid_argument naming the bad field and its valid range.
  void validate() const {
    auto bad = [](const char* field, const char* range, double v) {
      throw std::invalid_argument(std::string("LmOptions.") + field + " = " + std::to_string(v) +
                                  ": expected " + range);
    };
    auto finite = [](double v) { return std::isfinite(v); };
    if (max_iterations < 1) bad("max_iterations", ">= 1", max_iterations);
    if (!finite(function_tolerance) || function_tolerance < 0 || function_tolerance >= 1)
      bad("function_tolerance", "in [0, 1)", function_tolerance);
    if (!finite(gradient_tolerance) || gradient_tolerance < 0 || gradient_tolerance >= 1)
      bad("gradient_tolerance", "in [0, 1)", gradient_tolerance);
    if (!finite(step_tolerance) || step_tolerance < 0 || step_tolerance >= 1)
      bad("step_tolerance", "in [0, 1)", step_tolerance);
    if (!finite(initial_damping) || initial_damping <= 0 || initial_damping > 1e16)
      bad("initial_damping", "in (0, 1e16]", initial_damping);
    if (scaling != LmScaling::kMarquardt && scaling != LmScaling::kJacobi && scaling != LmScaling::kNone)
      bad("scaling", "kMarquardt, kJacobi or kNone", static_cast<int>(scaling));
    if (static_cast<int>(jacobian) < 0 || static_cast<int>(jacobian) > 3)
      bad("jacobian", "a JacobianMode", static_cast<int>(jacobian));
    if (!finite(geodesic_max_ratio) || geodesic_max_ratio <= 0)
      bad("geodesic_max_ratio", "> 0", geodesic_max_ratio);
    if (!finite(geodesic_step) || geodesic_step <= 0 || geodesic_step > 1)
      bad("geodesic_step", "in (0, 1]", geodesic_step);
    if (!finite(central_difference_step) || central_difference_step <= 0 || central_difference_step > 0.1)
      bad("central_difference_step", "in (0, 0.1]", central_difference_step);
  }
};

struct LmSummary {
  LmStatus status = LmStatus::kInvalidInput;
  int iterations = 0;            ///< steps computed and tried
  int accepted_steps = 0;        ///< steps that reduced the cost
  int residual_evaluations = 0;  ///< residual-only evaluations (trial points, geodesic probes)
  int jacobian_evaluations = 0;  ///< Jacobian evaluations (each also gives the residuals)
  double initial_cost = std::numeric_limits<double>::quiet_NaN();  ///< 1/2 |r(x0)|^2
  double final_cost = std::numeric_limits<double>::quiet_NaN();    ///< 1/2 |r(x)|^2 at the returned x
  double gradient_max_norm = std::numeric_limits<double>::quiet_NaN();  ///< |J^T r|_inf (free variables)
  double relative_gradient = std::numeric_limits<double>::quiet_NaN();  ///< gradient criterion's figure
  double relative_reduction = std::numeric_limits<double>::quiet_NaN(); ///< function criterion's figure
  double relative_step = std::numeric_limits<double>::quiet_NaN();      ///< step criterion's figure
  double damping = std::numeric_limits<double>::quiet_NaN();            ///< final lambda
  double solve_time_s = 0;       ///< wall time of solve()
};

template <typename Functor>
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

  /// Minimises 1/2 |f(x)|^2 from x; x is overwritten with the result. Never throws.
  LmSummary solve(const Functor& f, ParameterVector& x) {
    const auto t0 = std::chrono::steady_clock::now();
    LmSummary s;
    s.status = run(f, x, s);
    s.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return s;
  }

  /// Residuals at the returned point of the last solve (when it was usable).
  const ResidualVector& residuals() const { return r_; }

 private:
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
    if (J_.rows() != m || J_.cols() != n) { J_.resize(m, n); J_new_.resize(m, n); }
    evaluator_.resize(n, m);
  }

  static bool all_finite(const double* p, int k) {
    for (int i = 0; i < k; ++i)
      if (!std::isfinite(p[i])) return false;
    return true;
  }

  // ---- small dense kernels on raw columns ----------------------------------------------
  // The QR and the gradient work on a few (n <= ~10) long contiguous columns. The kernels
  // below treat up to kGroup columns (given by pointers) per pass over a shared vector v,
  // with Eigen's SIMD packets (scalar where Eigen does not vectorise): v is loaded once
  // per group, and each column has its own accumulator.
  using Packet = typename Eigen::internal::packet_traits<double>::type;
  static constexpr int kPacket = Eigen::internal::packet_traits<double>::size;
  static constexpr int kGroup = 8;

  static double dot(const double* a, const double* b, int k) {
    if (k <= 0) return 0.0;
    return Eigen::Map<const Eigen::VectorXd>(a, k).dot(Eigen::Map<const Eigen::VectorXd>(b, k));
  }

  // out[g] = v . y[g] over len entries.
  template <int G>
  static void group_dot(const double* v, const double* const* y, int len, double* out) {
    using namespace Eigen::internal;
    Packet acc[G];
    for (int g = 0; g < G; ++g) acc[g] = pset1<Packet>(0.0);
    int i = 0;
    for (; i + kPacket <= len; i += kPacket) {
      const Packet vv = ploadu<Packet>(v + i);
      for (int g = 0; g < G; ++g) acc[g] = padd(acc[g], pmul(vv, ploadu<Packet>(y[g] + i)));
    }
    for (int g = 0; g < G; ++g) out[g] = predux(acc[g]);
    for (; i < len; ++i)
      for (int g = 0; g < G; ++g) out[g] += v[i] * y[g][i];
  }
  // y[g] <- (I - tau u u^T) y[g], u = (1, ess[0..len-1)), for G columns of length len.
  // Returns the squared norm of y[0][2..len) after the reflection (the tail that the
  // next Householder step of the QR needs), accumulated in the same pass.
  template <int G>
  static double group_reflect(const double* ess, double tau, double* const* y, int len) {
    using namespace Eigen::internal;
    double w[G];
    const double* yc[G];
    for (int g = 0; g < G; ++g) yc[g] = y[g] + 1;
    group_dot<G>(ess, yc, len - 1, w);
    for (int g = 0; g < G; ++g) {
      w[g] = tau * (w[g] + y[g][0]);
      y[g][0] -= w[g];
    }
    if (len < 2) return 0.0;
    // y[g][1 + i] -= w[g] ess[i], i < len - 1; entry i = 0 first (it is not in the tail).
    for (int g = 0; g < G; ++g) y[g][1] -= w[g] * ess[0];
    Packet wp[G];
    for (int g = 0; g < G; ++g) wp[g] = pset1<Packet>(w[g]);
    Packet sq = pset1<Packet>(0.0);
    const int n1 = len - 1;
    int i = 1;
    for (; i + kPacket <= n1; i += kPacket) {
      const Packet vv = ploadu<Packet>(ess + i);
      for (int g = 0; g < G; ++g) {
        double* p = y[g] + 1 + i;
        const Packet u = psub(ploadu<Packet>(p), pmul(wp[g], vv));
        pstoreu(p, u);
        if (g == 0) sq = padd(sq, pmul(u, u));
      }
    }
    double tail = predux(sq);
    for (; i < n1; ++i) {
      for (int g = 0; g < G; ++g) y[g][1 + i] -= w[g] * ess[i];
      tail += y[0][1 + i] * y[0][1 + i];
    }
    return tail;
  }
  // Two consecutive reflectors in one pass: y[g] <- H2 H1 y[g], H1 = I - tau1 u1 u1^T with
  // u1 = (1, e1[0..len-1)) from y's row 0, H2 = I - tau2 u2 u2^T with u2 = (1, e2[0..len-2))
  // from row 1, and e12 = u2 . u1 (rows 1..). Since H1 y = y - w1 u1 with w1 = tau1 u1.y,
  // u2 . (H1 y) = u2 . y - w1 e12: both dots come from one pass over y, and the update
  // y - w1 u1 - w2 u2 from a second one (half the passes of two single reflections).
  // Returns the squared norm of y[0][3..len) after both (the next step's tail). len >= 3.
  template <int G>
  static double group_reflect2(const double* e1, double tau1, const double* e2, double tau2, double e12,
                               double* const* y, int len) {
    using namespace Eigen::internal;
    // Rows 2 .. len-1 pair e1[1 + i] and e2[i] with y[2 + i], i < len - 2.
    const int nr = len - 2;
    Packet a1[G], a2[G];
    for (int g = 0; g < G; ++g) a1[g] = a2[g] = pset1<Packet>(0.0);
    int i = 0;
    for (; i + kPacket <= nr; i += kPacket) {
      const Packet v1 = ploadu<Packet>(e1 + 1 + i), v2 = ploadu<Packet>(e2 + i);
      for (int g = 0; g < G; ++g) {
        const Packet yy = ploadu<Packet>(y[g] + 2 + i);
        a1[g] = padd(a1[g], pmul(v1, yy));
        a2[g] = padd(a2[g], pmul(v2, yy));
      }
    }
    double w1[G], w2[G];
    for (int g = 0; g < G; ++g) {
      w1[g] = predux(a1[g]);
      w2[g] = predux(a2[g]);
    }
    for (; i < nr; ++i)
      for (int g = 0; g < G; ++g) {
        w1[g] += e1[1 + i] * y[g][2 + i];
        w2[g] += e2[i] * y[g][2 + i];
      }
    for (int g = 0; g < G; ++g) {
      w1[g] = tau1 * (y[g][0] + e1[0] * y[g][1] + w1[g]);
      w2[g] = tau2 * (y[g][1] + w2[g] - w1[g] * e12);
      y[g][0] -= w1[g];
      y[g][1] -= w1[g] * e1[0] + w2[g];
      y[g][2] -= w1[g] * e1[1] + w2[g] * e2[0];  // row 2 first: it is not in the tail
    }
    Packet p1[G], p2[G];
    for (int g = 0; g < G; ++g) {
      p1[g] = pset1<Packet>(w1[g]);
      p2[g] = pset1<Packet>(w2[g]);
    }
    Packet sq = pset1<Packet>(0.0);
    i = 1;
    for (; i + kPacket <= nr; i += kPacket) {
      const Packet v1 = ploadu<Packet>(e1 + 1 + i), v2 = ploadu<Packet>(e2 + i);
      for (int g = 0; g < G; ++g) {
        double* p = y[g] + 2 + i;
        const Packet u = psub(ploadu<Packet>(p), padd(pmul(p1[g], v1), pmul(p2[g], v2)));
        pstoreu(p, u);
        if (g == 0) sq = padd(sq, pmul(u, u));
      }
    }
    double tail = predux(sq);
    for (; i < nr; ++i) {
      for (int g = 0; g < G; ++g) y[g][2 + i] -= w1[g] * e1[1 + i] + w2[g] * e2[i];
      tail += y[0][2 + i] * y[0][2 + i];
    }
    return tail;
  }
  static constexpr int kGroup2 = 4;  // columns per two-reflector pass (2 accumulators each)
  static double reflect2_columns(const double* e1, double tau1, const double* e2, double tau2, double e12,
                                 double* const* y, int count, int len) {
    double tail = 0;
    for (int c = 0; c < count; c += kGroup2) {
      double t = 0;
      switch (std::min(kGroup2, count - c)) {
        case 4: t = group_reflect2<4>(e1, tau1, e2, tau2, e12, y + c, len); break;
        case 3: t = group_reflect2<3>(e1, tau1, e2, tau2, e12, y + c, len); break;
        case 2: t = group_reflect2<2>(e1, tau1, e2, tau2, e12, y + c, len); break;
        case 1: t = group_reflect2<1>(e1, tau1, e2, tau2, e12, y + c, len); break;
        default: break;
      }
      if (c == 0) tail = t;
    }
    return tail;
  }
  // Applies one reflector to `count` columns y[c], kGroup at a time; returns the tail
  // squared norm of y[0] (see group_reflect).
  static double reflect_columns(const double* ess, double tau, double* const* y, int count, int len) {
    double tail = 0;
    for (int c = 0; c < count; c += kGroup) {
      double t = 0;
      switch (std::min(kGroup, count - c)) {
        case 8: t = group_reflect<8>(ess, tau, y + c, len); break;
        case 7: t = group_reflect<7>(ess, tau, y + c, len); break;
        case 6: t = group_reflect<6>(ess, tau, y + c, len); break;
        case 5: t = group_reflect<5>(ess, tau, y + c, len); break;
        case 4: t = group_reflect<4>(ess, tau, y + c, len); break;
        case 3: t = group_reflect<3>(ess, tau, y + c, len); break;
        case 2: t = group_reflect<2>(ess, tau, y + c, len); break;
        case 1: t = group_reflect<1>(ess, tau, y + c, len); break;
        default: break;
      }
      if (c == 0) tail = t;
    }
    return tail;
  }
  // out[c] = v . (y + c * ld) over len entries, for `count` columns.
  static void dot_columns(const double* v, const double* y, Eigen::Index ld, int count, int len, double* out) {
    const double* cols[kGroup];
    for (int c = 0; c < count; c += kGroup) {
      const int g = std::min(kGroup, count - c);
      for (int t = 0; t < g; ++t) cols[t] = y + (c + t) * ld;
      switch (g) {
        case 8: group_dot<8>(v, cols, len, out + c); break;
        case 7: group_dot<7>(v, cols, len, out + c); break;
        case 6: group_dot<6>(v, cols, len, out + c); break;
        case 5: group_dot<5>(v, cols, len, out + c); break;
        case 4: group_dot<4>(v, cols, len, out + c); break;
        case 3: group_dot<3>(v, cols, len, out + c); break;
        case 2: group_dot<2>(v, cols, len, out + c); break;
        case 1: group_dot<1>(v, cols, len, out + c); break;
        default: break;
      }
    }
  }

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
    double* cols[kGroup];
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
      const double tail = next_tail >= 0 ? next_tail : dot(col(k, k + 1), col(k, k + 1), len - 1);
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
        const double t1 = group_reflect<1>(e1, tau1, &c1, len);
        paired = make_reflector(k + 1, t1);
        if (paired) {
          const double* e2 = col(k + 1, k + 2);
          const double e12 = e1[0] + dot(e2, e1 + 1, len - 2);
          const double tau2 = tau_[k + 1];
          const double t2 = for_groups(k + 2, k, kGroup2, [&](double* const* y, int g) {
            return reflect2_columns(e1, tau1, e2, tau2, e12, y, g, len);
          });
          if (k + 2 < n) next_tail = t2;
          k += 2;
          continue;
        }
        // Column k+1 needs no reflection: H_k alone on the rest (tail of k+2 unknown).
        for_groups(k + 2, k, kGroup, [&](double* const* y, int g) { return reflect_columns(e1, tau1, y, g, len); });
        k += 2;
        continue;
      }
      // The last reflector (or m < n): the trailing columns and r in groups, one pass over
      // the reflector per group, which also gives the tail norm of column k + 1.
      const double t0 =
          for_groups(k + 1, k, kGroup, [&](double* const* y, int g) { return reflect_columns(e1, tau1, y, g, len); });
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
      group_reflect<1>(A + static_cast<Eigen::Index>(k) * m + k + 1, tau_[k], &col, m - k);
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
  // Given r_, J_ (fresh, finite), cost_ and the squared column norms colsq_ at x:
  // scaling, active set, QR, gradient, the three criteria.
  // Returns the status if a criterion is met, or kMaxIterations as "not yet".
  LmStatus prepare(const ParameterVector& x, LmSummary& s) {
    const int n = np();
    const double rnorm = std::sqrt(2.0 * cost_);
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
    dot_columns(r_.data(), J_.data(), m_, n, m_, g_.data());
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
    if (gcos <= options_.gradient_tolerance) return LmStatus::kConvergedGradient;
    if (rel_step <= options_.step_tolerance && unexplained <= options_.function_tolerance * cost_)
      return LmStatus::kConvergedStep;
    return LmStatus::kMaxIterations;
  }

  void project(ParameterVector& x) const {
    if (!has_bounds_) return;
    x = x.cwiseMax(lower_).cwiseMin(upper_);
  }

  // ---- the iteration ----------------------------------------------------------------------
  LmStatus run(const Functor& f, ParameterVector& x, LmSummary& s) {
    const int n = Traits::num_parameters(f);
    const int m = Traits::num_residuals(f);
    if (n < 1 || m < 1) return LmStatus::kInvalidInput;
    if (kMaxN != Eigen::Dynamic && n > kMaxN) return LmStatus::kInvalidInput;
    if (kMaxM != Eigen::Dynamic && m > kMaxM) return LmStatus::kInvalidInput;
    if (x.size() != n) return LmStatus::kInvalidInput;
    if (has_bounds_ && lower_.size() != n) return LmStatus::kInvalidInput;
    if (!all_finite(x.data(), n)) return LmStatus::kInvalidInput;
    resize(n, m);
    project(x);
    const JacobianMode mode = options_.jacobian;

    // Start point.
    first_point_ = true;
    ++s.jacobian_evaluations;
    if (!evaluator_.jacobian(f, mode, x.data(), n, m, r_.data(), J_.data())) return LmStatus::kResidualFailed;
    cost_ = 0.5 * r_.squaredNorm();
    s.initial_cost = s.final_cost = cost_;
    if (!std::isfinite(cost_)) return LmStatus::kNonFinite;
    if (!jacobian_finite(J_, colsq_)) return LmStatus::kNonFinite;
    LmStatus st = prepare(x, s);
    if (st != LmStatus::kMaxIterations) return st;

    const bool trial_jacobian = Traits::resolve(mode) != JacobianMode::kCentralDifference;
    double last_rho = 0;
    double lambda = options_.initial_damping;
    double nu = 2.0;
    enum class Trial { kNone, kFailed, kNonFinite, kWorse } last = Trial::kNone;
    const double h = options_.geodesic_step;
    // Trust radius (scaled norm) of the last very successful step, MINPACK's rule: after
    // a step with gain ratio >= 0.75 the next one may be twice as long. When the
    // Gauss-Newton step of the new point lies within it, that step is tried first
    // (lambda = 0: quadratic convergence without waiting for lambda to decay).
    double gn_radius = 0;
    while (s.iterations < options_.max_iterations) {
      ++s.iterations;
      bool gn_trial = false;
      if (gn_radius > 0) {
        double dn = 0;
        for (int j = 0; j < n; ++j) dn += (D_[j] * d_[j]) * (D_[j] * d_[j]);
        gn_trial = std::sqrt(dn) <= gn_radius;
        gn_radius = 0;
      }
      if (gn_trial) {
        step_ = d_;
      } else {
        damped_factor(lambda);
        damped_apply(qtr_, step_);
      }
      if (!all_finite(step_.data(), n)) return LmStatus::kNonFinite;
      for (int j = 0; j < n; ++j)
        if (active_[j]) step_[j] = 0;

      bool geodesic_ok = true;
      // The correction matters where the model is poor: the probe is made after a
      // rejected step, at the start, and after a step whose gain ratio was below 0.25
      // (the linear model predicted less than a quarter well); otherwise skipped.
      if (!gn_trial && options_.geodesic_acceleration && m >= n && last_rho < kGeodesicSkipRatio) {
        // Second directional derivative of r along step_: r'' ~ (2/h)((r(x+h d)-r(x))/h - J d).
        x_new_ = x + h * step_;
        project(x_new_);
        ++s.residual_evaluations;
        if (evaluator_.residuals(f, x_new_.data(), r_probe_.data()) && std::isfinite(r_probe_.squaredNorm())) {
          apply_qt(r_probe_);
          times_r(step_);
          for (int i = 0; i < n; ++i) dg_[i] = (2.0 / h) * ((r_probe_[i] - qtr_full_[i]) / h - rd_[i]);
          damped_apply(dg_, accel_);  // the same lambda: the factorisation of the step
          for (int j = 0; j < n; ++j)
            if (active_[j]) accel_[j] = 0;
          const double vs = (D_.cwiseProduct(step_)).norm();
          const double as = (D_.cwiseProduct(accel_)).norm();
          if (all_finite(accel_.data(), n) && 2.0 * as <= options_.geodesic_max_ratio * vs)
            step_ += 0.5 * accel_;
          else
            geodesic_ok = false;
        }
      }

      x_new_ = x + step_;
      project(x_new_);
      if (!all_finite(x_new_.data(), n)) return LmStatus::kNonFinite;
      step_ = x_new_ - x;  // the step actually taken
      bool accepted = false;
      double rho = -1;
      double cost_new = 0;
      if (!geodesic_ok) {
        last = Trial::kWorse;
      } else if (step_.isZero(0.0)) {
        // The step is below the resolution of x: nothing left to try at any lambda.
        break;
      } else {
        // With autodiff or an analytic Jacobian the trial is evaluated with its Jacobian
        // in one pass (it is needed anyway when the step is accepted, the common case).
        bool ok;
        if (trial_jacobian) {
          ++s.jacobian_evaluations;
          ok = evaluator_.jacobian(f, mode, x_new_.data(), n, m, r_new_.data(), J_new_.data());
        } else {
          ++s.residual_evaluations;
          ok = evaluator_.residuals(f, x_new_.data(), r_new_.data());
        }
        if (!ok) {
          last = Trial::kFailed;
        } else {
          cost_new = 0.5 * r_new_.squaredNorm();
          if (!std::isfinite(cost_new) || (trial_jacobian && !jacobian_finite(J_new_, colsq_new_))) {
            last = Trial::kNonFinite;
          } else {
            const double pred = predicted_reduction(step_);
            // cost - cost_new = 1/2 sum (r - r_new)(r + r_new): no cancellation of the costs.
            const double actual = 0.5 * (r_ - r_new_).dot(r_ + r_new_);
            if (actual > 0) {
              rho = pred > 0 ? actual / pred : 1.0;
              accepted = rho > kMinGainRatio;
              last = accepted ? Trial::kNone : Trial::kWorse;
            } else {
              last = Trial::kWorse;
            }
          }
        }
      }

      if (accepted) {
        if (!trial_jacobian) {
          // Jacobian at the new point; its residuals are those of the trial (not re-evaluated).
          ++s.jacobian_evaluations;
          const bool ok = evaluator_.jacobian(f, mode, x_new_.data(), n, m, r_new_.data(), J_new_.data(),
                                              /*residuals_given=*/true);
          if (!ok || !jacobian_finite(J_new_, colsq_new_)) {
            // Keep the consistent pair at x_new_ from the trial: it is better than x.
            x = x_new_;
            r_.swap(r_new_);
            cost_ = cost_new;
            s.final_cost = cost_;
            ++s.accepted_steps;
            s.damping = lambda;
            return ok ? LmStatus::kNonFinite : LmStatus::kResidualFailed;
          }
        }
        if (rho >= kGoodGainRatio) {
          double sn = 0;
          for (int j = 0; j < n; ++j) sn += (D_[j] * step_[j]) * (D_[j] * step_[j]);
          gn_radius = 2.0 * std::sqrt(sn);
        }
        x = x_new_;
        ++s.accepted_steps;
        r_.swap(r_new_);
        J_.swap(J_new_);
        colsq_.swap(colsq_new_);
        cost_ = cost_new;
        last_rho = rho;
        st = prepare(x, s);
        s.final_cost = cost_;
        s.damping = lambda;
        if (st != LmStatus::kMaxIterations) return st;
        const double t = 2.0 * rho - 1.0;
        lambda *= std::max(1.0 / 3.0, 1.0 - t * t * t);
        lambda = std::max(lambda, kMinDamping);
        nu = 2.0;
      } else {
        // The model says less than function_tolerance of the cost can be gained, and the
        // cost refused to decrease: converged to the precision of the cost.
        if (last == Trial::kWorse && s.relative_reduction <= options_.function_tolerance)
          return LmStatus::kConvergedFunction;
        if (gn_trial) continue;  // the damped step at the current lambda comes next
        lambda *= nu;
        nu *= 2.0;
        last_rho = 0;
        s.damping = lambda;
        if (lambda > kMaxDamping || !std::isfinite(nu)) break;
      }
    }
    s.final_cost = cost_;
    if (s.iterations >= options_.max_iterations && last == Trial::kNone) return LmStatus::kMaxIterations;
    switch (last) {
      case Trial::kFailed: return LmStatus::kResidualFailed;
      case Trial::kNonFinite: return LmStatus::kNonFinite;
      default: break;
    }
    return s.iterations >= options_.max_iterations ? LmStatus::kMaxIterations : LmStatus::kStalled;
  }

  static constexpr double kGaussNewtonDamping = 1e-20;
  static constexpr double kMinDamping = 1e-30;
  static constexpr double kMaxDamping = 1e32;
  static constexpr double kMinGainRatio = 1e-4;
  static constexpr double kGoodGainRatio = 0.75;
  static constexpr double kGeodesicSkipRatio = 0.25;

  LmOptions options_;
  JacobianEvaluator<Functor> evaluator_;
  bool has_bounds_ = false;
  bool first_point_ = true;
  int n_ = 0, m_ = 0;
  double cost_ = 0;
  double factor_sqrt_lambda_ = 0;
  ParameterVector lower_, upper_;
  ParameterVector x_new_, d_, dg_, step_, accel_, qtr_, g_, D_, colnorm_, colsq_, colsq_new_, rd_, rhs_, row_, tau_;
  Eigen::Matrix<int, kN, 1, 0, kMaxN, 1> active_;
  ResidualVector r_, r_new_, r_probe_, qtr_full_;
  JacobianMatrix J_, J_new_;
  SquareMatrix R_, S_, Gc_, Gs_;
};

}  // namespace juggler::nls
