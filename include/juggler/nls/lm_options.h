#pragma once
// The option, status and summary types of juggler::nls::LevenbergMarquardt, on their own:
// a module that only configures a solve or reads its outcome (batting/impact_plan.h)
// includes this header, not the solver. Definitions of the losses and of the covariance:
// docs/nls.md.
#include <cmath>
#include <limits>
#include <type_traits>

#include "juggler/core/status.h"
#include "juggler/core/validate.h"

namespace juggler::nls {

// ---- solve status ---------------------------------------------------------------------------

/// Why a solve stopped. KDL sign convention (core/status.h): kOk converged (the criterion
/// met is LmSummary::converged_by), > 0 degraded but usable (the best point found is
/// returned; no criterion met), < 0 failure (the returned x is the last point where the
/// residual was valid, or the start point untouched for invalid input).
/// nls::usable(s): the returned parameters are a valid (best-so-far) point.
enum class LmStatus : int {
  kOk = 0,                 ///< converged: a criterion was met (LmSummary::converged_by)
  kMaxIterations = 1,      ///< iteration cap reached
  kStalled = 2,            ///< no step reduces the cost (damping overflow), no criterion met
  kResidualFailed = -1,    ///< the residual functor reported failure (and could not be avoided)
  kNonFinite = -2,         ///< a non-finite residual, Jacobian, gradient or step was met
  kInvalidInput = -3,      ///< non-finite start, empty problem, bounds inconsistent, mode
                           ///< unavailable, residual count not a multiple of loss_block_size
};
JUGGLER_STATUS_NAMES(LmStatus,
    JUGGLER_STATUS_ROW(kOk, "converged"),
    JUGGLER_STATUS_ROW(kMaxIterations, "iteration cap reached"),
    JUGGLER_STATUS_ROW(kStalled, "stalled: no cost reduction possible"),
    JUGGLER_STATUS_ROW(kResidualFailed, "residual function failed"),
    JUGGLER_STATUS_ROW(kNonFinite, "non-finite value"),
    JUGGLER_STATUS_ROW(kInvalidInput, "invalid input"));

/// Which convergence criterion a solve met (LmSummary::converged_by): the detail of
/// LmStatus::kOk, not a status.
enum class LmCriterion : int {
  kNone = 0,      ///< none met (the status is not kOk)
  kGradient = 1,  ///< relative gradient <= gradient_tolerance (incl. zero residual)
  kFunction = 2,  ///< predicted relative cost reduction <= function_tolerance
  kStep = 3,      ///< relative Gauss-Newton step <= step_tolerance
};
JUGGLER_ENUM_NAMES(LmCriterion,
    JUGGLER_STATUS_ROW(kNone, "none"),
    JUGGLER_STATUS_ROW(kGradient, "gradient"),
    JUGGLER_STATUS_ROW(kFunction, "function"),
    JUGGLER_STATUS_ROW(kStep, "step"));

// ---- Jacobian, scaling ----------------------------------------------------------------------

/// How the solver obtains the Jacobian.
enum class JacobianMode : int {
  kAutomatic = 0,          ///< analytic if the functor provides it, else autodiff, else central
  kAnalytic = 1,           ///< the functor's operator()(x, r, J)
  kAutoDiff = 2,           ///< forward-mode Jets through the templated operator()
  kCentralDifference = 3,  ///< (r(x + h e_j) - r(x - h e_j)) / 2h, 2n residual evaluations
};

inline const char* to_string(JacobianMode m) {
  switch (m) {
    case JacobianMode::kAutomatic: return "automatic";
    case JacobianMode::kAnalytic: return "analytic";
    case JacobianMode::kAutoDiff: return "autodiff";
    case JacobianMode::kCentralDifference: return "central-difference";
  }
  return "unknown";
}

/// Diagonal scaling D of the damping term lambda |D d|^2.
enum class LmScaling : int {
  kMarquardt = 0,  ///< D_j = running max of |J_j| (MINPACK mode 1): scale invariant
  kJacobi = 1,     ///< D_j = |J_j| at the current point (Ceres' choice), floored at 1e-6 max|J_j|
  kNone = 2,       ///< D = I (Levenberg's original damping)
};

// ---- robust losses ----------------------------------------------------------------------------

/// The robust loss rho applied to the squared norm s of each residual block (docs/nls.md,
/// "Robust losses"). With scale C (SciPy's f_scale) and z = s / C^2:
///   kTrivial  rho = s
///   kHuber    rho = s                      if z <= 1, else C^2 (2 sqrt(z) - 1)
///   kSoftL1   rho = 2 C^2 (sqrt(1 + z) - 1)
///   kCauchy   rho = C^2 log(1 + z)
///   kArctan   rho = C^2 atan(z)
/// and the cost is 1/2 sum_blocks rho(s_b): scipy.optimize.least_squares(loss=..., f_scale=C)
/// exactly. Ceres: HuberLoss(C), SoftLOneLoss(C), CauchyLoss(C), but ArctanLoss(C^2).
enum class LossKind : int { kTrivial = 0, kHuber, kSoftL1, kCauchy, kArctan };

inline const char* to_string(LossKind k) {
  switch (k) {
    case LossKind::kTrivial: return "trivial";
    case LossKind::kHuber: return "huber";
    case LossKind::kSoftL1: return "soft_l1";
    case LossKind::kCauchy: return "cauchy";
    case LossKind::kArctan: return "arctan";
  }
  return "unknown";
}

struct RobustLoss {
  LossKind kind = LossKind::kTrivial;
  double scale = 1.0;  ///< C: SciPy's f_scale, the residual norm where the loss bends (> 0)

  bool trivial() const { return kind == LossKind::kTrivial; }
  void validate(const Validator& v) const {
    v.require(static_cast<int>(kind) >= 0 && static_cast<int>(kind) <= 4, "kind", static_cast<int>(kind),
              "a LossKind (0 trivial, 1 huber, 2 soft_l1, 3 cauchy, 4 arctan)");
    v.require(std::isfinite(scale) && scale > 0 && scale < 1e150, "scale", scale,
              "a finite scale in (0, 1e150) (the residual norm where the loss bends)");
  }
  void validate() const { validate(Validator("RobustLoss")); }
};

// ---- options, summary -----------------------------------------------------------------------

struct LmOptions {
  /// Cap on iterations (each one solves for a step and evaluates the residual once).
  /// 500: the longest default solve of the NIST suite, MGH17 from start 1, walks a
  /// valley for ~400 iterations (docs/nls.md, "NIST StRD").
  int max_iterations = 500;
  /// See the stopping criteria in levenberg_marquardt.h. Defaults: the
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
  /// Robust loss, applied to the squared norm of each block of loss_block_size
  /// consecutive residuals (a 3-D position measurement: 3). The trivial loss (default)
  /// costs nothing. loss_block_size must divide the residual count (else kInvalidInput).
  RobustLoss loss;
  int loss_block_size = 1;

  /// Throws std::invalid_argument "LmOptions.<field> = <value>: expected ...".
  void validate() const {
    const Validator v("LmOptions");
    v.require(max_iterations >= 1, "max_iterations", max_iterations, ">= 1");
    v.require(std::isfinite(function_tolerance) && function_tolerance >= 0 && function_tolerance < 1,
              "function_tolerance", function_tolerance, "in [0, 1)");
    v.require(std::isfinite(gradient_tolerance) && gradient_tolerance >= 0 && gradient_tolerance < 1,
              "gradient_tolerance", gradient_tolerance, "in [0, 1)");
    v.require(std::isfinite(step_tolerance) && step_tolerance >= 0 && step_tolerance < 1, "step_tolerance",
              step_tolerance, "in [0, 1)");
    v.require(std::isfinite(initial_damping) && initial_damping > 0 && initial_damping <= 1e16,
              "initial_damping", initial_damping, "in (0, 1e16]");
    v.require(scaling == LmScaling::kMarquardt || scaling == LmScaling::kJacobi || scaling == LmScaling::kNone,
              "scaling", static_cast<int>(scaling), "kMarquardt, kJacobi or kNone");
    v.require(static_cast<int>(jacobian) >= 0 && static_cast<int>(jacobian) <= 3, "jacobian",
              static_cast<int>(jacobian), "a JacobianMode");
    v.positive("geodesic_max_ratio", geodesic_max_ratio, "> 0");
    v.require(std::isfinite(geodesic_step) && geodesic_step > 0 && geodesic_step <= 1, "geodesic_step",
              geodesic_step, "in (0, 1]");
    v.require(std::isfinite(central_difference_step) && central_difference_step > 0 &&
                  central_difference_step <= 0.1,
              "central_difference_step", central_difference_step, "in (0, 0.1]");
    loss.validate(v.nested("loss"));
    v.require(loss_block_size >= 1, "loss_block_size", loss_block_size,
              ">= 1 (residuals per loss block, dividing the residual count)");
  }
};

struct LmSummary {
  LmStatus status = LmStatus::kInvalidInput;
  LmCriterion converged_by = LmCriterion::kNone;  ///< with kOk: the criterion met
  int iterations = 0;            ///< steps computed and tried
  int accepted_steps = 0;        ///< steps that reduced the cost
  int residual_evaluations = 0;  ///< residual-only evaluations (trial points, geodesic probes)
  int jacobian_evaluations = 0;  ///< Jacobian evaluations (each also gives the residuals)
  /// 1/2 sum rho(|r_b(x0)|^2) (= 1/2 |r(x0)|^2 with the trivial loss).
  double initial_cost = std::numeric_limits<double>::quiet_NaN();
  double final_cost = std::numeric_limits<double>::quiet_NaN();  ///< the same at the returned x
  double gradient_max_norm = std::numeric_limits<double>::quiet_NaN();  ///< |grad cost|_inf (free variables)
  double relative_gradient = std::numeric_limits<double>::quiet_NaN();  ///< gradient criterion's figure
  double relative_reduction = std::numeric_limits<double>::quiet_NaN(); ///< function criterion's figure
  double relative_step = std::numeric_limits<double>::quiet_NaN();      ///< step criterion's figure
  double damping = std::numeric_limits<double>::quiet_NaN();            ///< final lambda
  double solve_time_s = 0;       ///< wall time of solve()
};

// ---- parameter covariance ---------------------------------------------------------------------

/// Outcome of LevenbergMarquardt::covariance (KDL sign convention).
enum class CovarianceStatus : int {
  kOk = 0,                ///< full rank: cov = s2 (J^T J)^-1
  kPseudoInverse = 1,     ///< rank deficient, the pseudo-inverse on request (rank reported)
  kRankDeficient = -1,    ///< rank deficient and no pseudo-inverse asked for: cov is NaN
  kNotSolved = -2,        ///< no Jacobian at the returned point (no solve, or it failed there)
  kNonFinite = -3,        ///< a non-finite Jacobian factor or covariance entry
  kTooFewResiduals = -4,  ///< m <= n: no residual variance to scale by
  kInvalidOptions = -5,   ///< CovarianceOptions.rank_tolerance not in (0, 1)
};

JUGGLER_STATUS_NAMES(CovarianceStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kPseudoInverse, "rank deficient: pseudo-inverse"),
    JUGGLER_STATUS_ROW(kRankDeficient, "rank deficient"),
    JUGGLER_STATUS_ROW(kNotSolved, "no Jacobian at the returned point"),
    JUGGLER_STATUS_ROW(kNonFinite, "non-finite value"),
    JUGGLER_STATUS_ROW(kTooFewResiduals, "too few residuals (m <= n)"),
    JUGGLER_STATUS_ROW(kInvalidOptions, "invalid options"));

struct CovarianceOptions {
  /// Multiply (J^T J)^-1 by the residual variance s2 = 2 cost / (m - n) (needs m > n);
  /// false: the unscaled (J^T J)^-1 (measurement errors of known unit variance).
  bool scale_by_residual_variance = true;
  /// On rank deficiency, return the pseudo-inverse (status kPseudoInverse) instead of
  /// kRankDeficient and a NaN matrix.
  bool allow_pseudo_inverse = false;
  /// Singular values of the column-equilibrated Jacobian below rank_tolerance times the
  /// largest count as zero: 1e-10 admits cond(J) up to 1e10 (cond(J^T J) up to 1e20), far
  /// beyond the NIST suite (docs/nls.md, "Covariance"), well above the rounding of an
  /// autodiff or analytic Jacobian (~1e-16) and of central differences (~1e-10 relative:
  /// raise it to ~1e-6 there).
  double rank_tolerance = 1e-10;

  void validate() const {
    const Validator v("CovarianceOptions");
    v.require(std::isfinite(rank_tolerance) && rank_tolerance > 0 && rank_tolerance < 1, "rank_tolerance",
              rank_tolerance, "in (0, 1)");
  }
};

struct CovarianceResult {
  CovarianceStatus status = CovarianceStatus::kNotSolved;
  int rank = 0;  ///< numerical rank of J (of its free columns) at the returned point
  /// s2 = 2 cost / (m - n) (the factor applied when scaling), NaN when m <= n.
  double residual_variance = std::numeric_limits<double>::quiet_NaN();
  /// sigma_min / sigma_max of the column-equilibrated Jacobian from its SVD, or (when the
  /// triangular inverse proved full rank without one) its lower bound
  /// 1 / (|Rs|_F |Rs^-1|_F); compared with rank_tolerance. NaN when not computed.
  double reciprocal_condition = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace juggler::nls
