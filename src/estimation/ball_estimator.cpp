// The ball-state estimator (include/juggler/estimation/ball_estimator.h, docs/estimation.md).
#include <juggler/estimation/ball_estimator.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <juggler/core/validate.h>
#include <juggler/nls/levenberg_marquardt.h>
#include <juggler/nls/robust_loss.h>

namespace juggler::estimation {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Units of the fit's parameters (window_residual.h): 1 mm, 1 cm/s, 1 rad/s.
ball::BallVector parameter_scale() {
  ball::BallVector s;
  s << Vec3::Constant(1e-3), Vec3::Constant(1e-2), Vec3::Constant(1.0);
  return s;
}

// chi-square CDFs with 3 and 5 degrees of freedom (closed forms for odd dof).
double chi2_cdf3(double x) {
  if (!(x > 0.0)) return 0.0;
  return std::erf(std::sqrt(0.5 * x)) - std::sqrt(2.0 * x / kPi) * std::exp(-0.5 * x);
}
double chi2_cdf5(double x) {
  if (!(x > 0.0)) return 0.0;
  return chi2_cdf3(x) - std::pow(0.5 * x, 1.5) * std::exp(-0.5 * x) / 1.329340388179137;  // Gamma(5/2)
}

// Upper quantile of chi-square with d dof at tail probability p (Wilson-Hilferty: within
// ~1 % of the quantile for d >= 3 at the tails used here); z by bisection on erfc.
double chi2_upper_quantile(int d, double p) {
  double lo = 0.0, hi = 40.0;
  for (int i = 0; i < 200; ++i) {
    const double z = 0.5 * (lo + hi);
    (0.5 * std::erfc(z / std::sqrt(2.0)) > p ? lo : hi) = z;
  }
  const double z = 0.5 * (lo + hi), k = 2.0 / (9.0 * d);
  const double c = 1.0 - k + z * std::sqrt(k);
  return d * c * c * c;
}

bool spd_whitening(const Mat3& cov, Mat3& whitening) {
  if (!cov.allFinite()) return false;
  const double scale = cov.cwiseAbs().maxCoeff();
  if (!(scale > 0.0) || (cov - cov.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) return false;
  const Eigen::LLT<Mat3> llt(cov);
  if (llt.info() != Eigen::Success) return false;
  const Mat3 L = llt.matrixL();
  if (!(L.diagonal().minCoeff() > 0.0)) return false;
  whitening = L.triangularView<Eigen::Lower>().solve(Mat3::Identity());
  return whitening.allFinite();
}

// The flight of constant acceleration a through `count` frames, p(t) = p + v tau +
// a tau^2 / 2, tau = t - t_ref, by weighted linear least squares (a first guess, and the
// short-span consistency test of suspects). Returns false when singular.
bool constant_acceleration_fit(const WindowFrame* frames, int count, double t_ref, const Vec3& a, Vec3& p, Vec3& v,
                               double* chi2) {
  Eigen::Matrix<double, 6, 6> N = Eigen::Matrix<double, 6, 6>::Zero();
  Vec6 b = Vec6::Zero();
  Eigen::Matrix<double, 3, 6> A;
  for (int k = 0; k < count; ++k) {
    const double tau = frames[k].t - t_ref;
    A << frames[k].whitening, tau * frames[k].whitening;
    const Vec3 z = frames[k].world_p - 0.5 * tau * tau * a;
    N.noalias() += A.transpose() * A;
    b.noalias() += A.transpose() * (frames[k].whitening * z);
  }
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(N);
  if (ldlt.info() != Eigen::Success) return false;
  const Vec6 x = ldlt.solve(b);
  if (!x.allFinite()) return false;
  p = x.head<3>();
  v = x.tail<3>();
  if (chi2 != nullptr) {
    double c = 0.0;
    for (int k = 0; k < count; ++k) {
      const double tau = frames[k].t - t_ref;
      c += (frames[k].whitening * (frames[k].world_p - (p + tau * v + 0.5 * tau * tau * a))).squaredNorm();
    }
    *chi2 = c;
  }
  return true;
}

// The window residual that keeps a copy of its last two Jacobian evaluations: the LM's
// solution is always a point where it evaluated the Jacobian (analytic mode evaluates it
// at every trial point), so the covariance there needs no extra flight. (The LM's own
// covariance() gives the same matrix from its QR factor through a 9 x 9 Jacobi SVD,
// which costs about a third of an update here: tests/test_estimation.cpp compares them.)
struct JacobianSlot {
  Vec9 theta = Vec9::Constant(kNaN);
  Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::ColMajor, WindowResidual::MAX_RESIDUALS, 9> J;
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, WindowResidual::MAX_RESIDUALS, 1> r;
};
struct CachedResidual {
  static constexpr int NUM_PARAMETERS = 9;
  static constexpr int NUM_RESIDUALS = Eigen::Dynamic;
  static constexpr int MAX_RESIDUALS = WindowResidual::MAX_RESIDUALS;
  const WindowProblem* problem;
  JacobianSlot* slots;  // two
  int* next;
  int NumParameters() const { return 9; }
  int NumResiduals() const { return 3 * problem->count + 3; }
  bool operator()(const double* theta, double* r, double* J) const {
    const bool ok = WindowResidual(problem)(theta, r, J);
    if (ok && J != nullptr) {
      const int m = NumResiduals();
      JacobianSlot& s = slots[*next];
      *next = 1 - *next;
      s.theta = Eigen::Map<const Vec9>(theta);
      s.J = Eigen::Map<const Eigen::MatrixXd>(J, m, 9);
      s.r = Eigen::Map<const Eigen::VectorXd>(r, m);
    }
    return ok;
  }
};

// The three LM set-ups of fit(): an update's single iteration, the iterations after it
// (in the previous fit's standard errors: a relative step of 1e-2 of the correction), and
// a window's first fit (step_tolerance in the units 1 mm, 1 cm/s, 1 rad/s).
enum class LmUse { kOneStep, kMore, kFirstFit };
nls::LmOptions lm_options(const EstimatorOptions& o, LmUse use) {
  nls::LmOptions l;
  l.max_iterations = use == LmUse::kOneStep ? 1 : o.max_iterations;
  l.jacobian = nls::JacobianMode::kAnalytic;
  l.geodesic_acceleration = false;  // a nearly linear problem from a warm start
  l.initial_damping = 1e-8;         // the first step is (nearly) Gauss-Newton
  l.step_tolerance = use == LmUse::kFirstFit ? o.step_tolerance : 1e-2;
  l.function_tolerance = 1e-10;
  l.gradient_tolerance = 1e-10;
  // the robust loss on each frame's 3-D block (and on the spin prior's block: see docs/estimation.md)
  l.loss.kind = o.loss;
  l.loss.scale = o.loss_scale;
  l.loss_block_size = 3;
  return l;
}
}  // namespace

void SpinPrior::validate(const char* owner) const {
  const Validator v(owner);
  v.require(mean.allFinite(), "mean", mean.transpose(), "a finite spin (rad/s)");
  Mat3 w;
  if (!spd_whitening(covariance, w)) v.fail("covariance", "expected a finite symmetric positive definite matrix");
}

void EstimatorOptions::validate() const {
  const Validator v("EstimatorOptions");
  if (!model.valid()) v.fail("model", "expected a valid flight model (finite gravity >= 0, k_d >= 0, finite k_l)");
  v.require(max_frames >= 3 && max_frames <= kMaxWindowFrames, "max_frames", max_frames,
            "an integer in [3, kMaxWindowFrames = 128]");
  v.require(min_frames >= 3 && min_frames <= max_frames, "min_frames", min_frames, "an integer in [3, max_frames]");
  v.require(std::isfinite(max_step) && max_step > 0.0 && max_step <= 0.05, "max_step", max_step,
            "a step in (0, 0.05] s");
  v.require(loss == nls::LossKind::kTrivial || loss == nls::LossKind::kHuber || loss == nls::LossKind::kCauchy, "loss",
            static_cast<int>(loss), "kTrivial, kHuber or kCauchy");
  v.range("loss_scale", loss_scale, 0.5, 100.0, "a scale in [0.5, 100] standard deviations");
  v.range("gate", gate, 3.0, 1e6, "a chi-square threshold in [3, 1e6]");
  v.require(break_frames >= 2 && break_frames <= kMaxPendingFrames, "break_frames", break_frames,
            "an integer in [2, kMaxPendingFrames = 8]");
  v.range("break_probability", break_probability, 1e-9, 0.5, "a probability in [1e-9, 0.5]");
  default_spin_prior.validate("EstimatorOptions.default_spin_prior");
  const int c = static_cast<int>(covariance_scaling);
  v.require(c >= 0 && c <= 2, "covariance_scaling", c, "kModel, kFit or kFitAtLeastModel");
  v.range("scale_prior_dof", scale_prior_dof, 0.0, 1e6, "a weight in [0, 1e6]");
  v.require(std::isfinite(spin_estimated_ratio) && spin_estimated_ratio > 0.0 && spin_estimated_ratio < 1.0,
            "spin_estimated_ratio", spin_estimated_ratio, "a ratio in (0, 1)");
  v.require(max_iterations >= 1 && max_iterations <= 1000, "max_iterations", max_iterations,
            "an integer in [1, 1000]");
  v.require(std::isfinite(update_tolerance) && update_tolerance > 0.0 && update_tolerance <= 1.0,
            "update_tolerance", update_tolerance, "a distance in (0, 1] standard errors");
  v.require(std::isfinite(step_tolerance) && step_tolerance > 0.0 && step_tolerance <= 0.1, "step_tolerance",
            step_tolerance, "a tolerance in (0, 0.1]");
  v.require(std::isfinite(max_prediction) && max_prediction > 0.0 && max_prediction <= 10.0, "max_prediction",
            max_prediction, "a horizon in (0, 10] s");
}

// ----------------------------------------------------------------------------------------
struct BallEstimator::Impl {
  static constexpr int kCapacity = kMaxWindowFrames + kMaxPendingFrames + 1;
  using Lm = nls::LevenbergMarquardt<CachedResidual>;

  EstimatorOptions o;
  double break_threshold[kMaxPendingFrames + 1] = {};  // chi-square of K suspects' own fit (K >= 3)
  double inlier_chi2_mean = 3.0;  // expected |r|^2 of a frame inside the loss's quadratic region
  double first_fit_threshold = 0.0;  // chi-square of a window's first fit (min_frames frames)
  double chi2_total = 0.0;           // of the last fit: frames and prior

  // The window: buf[start, start + count), oldest first. Frames are appended; the oldest
  // beyond max_frames are dropped only after a successful fit (so a failed fit is undone
  // by restoring start and count); the buffer is compacted when its end is reached.
  WindowFrame buf[2 * kCapacity];
  int start = 0, count = 0;
  WindowFrame pending[kMaxPendingFrames];
  int n_pending = 0;
  double newest_t = -std::numeric_limits<double>::infinity();
  bool any_frame = false;

  bool has_fit = false;
  bool window_from_break = false;  // the current (collecting) window was started by a break
  bool new_window = false;         // the last update() detected a break or fitted a window a break started
  BallEstimate est;
  SpinPrior prior, next_prior;
  bool next_prior_set = false;
  Mat3 prior_whitening = Mat3::Identity();
  double break_before = kNaN, break_after = kNaN;
  EstimatorCounters counters;

  WindowProblem problem;
  JacobianSlot slots[2];
  int next_slot = 0;
  Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::ColMajor, WindowResidual::MAX_RESIDUALS, 9> jw;  // weighted J
  Lm lm_one, lm_more, lm_first;  // see lm_options()

  explicit Impl(const EstimatorOptions& options) : o(options), lm_one(lm_options(options, LmUse::kOneStep)),
        lm_more(lm_options(options, LmUse::kMore)),
        lm_first(lm_options(options, LmUse::kFirstFit)) {
    for (int k = 3; k <= kMaxPendingFrames; ++k) break_threshold[k] = chi2_upper_quantile(3 * k - 6, o.break_probability);
    first_fit_threshold = chi2_upper_quantile(3 * o.min_frames - 6, o.break_probability);
    if (o.loss != nls::LossKind::kTrivial) {
      const double c2 = o.loss_scale * o.loss_scale;
      inlier_chi2_mean = 3.0 * chi2_cdf5(c2) / chi2_cdf3(c2);
    }
    problem.model = &o.model;
    problem.max_step = o.max_step;
    for (JacobianSlot& sl : slots) {
      sl.J.resize(WindowResidual::MAX_RESIDUALS, 9);
      sl.r.resize(WindowResidual::MAX_RESIDUALS);
    }
    jw.resize(WindowResidual::MAX_RESIDUALS, 9);
    reset();
  }

  void reset() {
    start = count = n_pending = 0;
    newest_t = -std::numeric_limits<double>::infinity();
    any_frame = false;
    has_fit = false;
    window_from_break = false;
    new_window = false;
    est = BallEstimate();
    set_prior(o.default_spin_prior);
    next_prior_set = false;
    break_before = break_after = kNaN;
    counters = EstimatorCounters();
  }

  void set_prior(const SpinPrior& p) {
    prior = p;
    spd_whitening(p.covariance, prior_whitening);  // validated by the caller
  }

  void append(const WindowFrame& f) {
    if (start + count >= 2 * kCapacity) {
      std::memmove(static_cast<void*>(buf), static_cast<const void*>(buf + start), sizeof(WindowFrame) * count);
      start = 0;
    }
    buf[start + count++] = f;
  }
  const WindowFrame& newest() const { return buf[start + count - 1]; }

  // A new (empty) window after the current one; its prior is the next prior.
  void begin_window(bool from_break) {
    start += count;
    count = 0;
    has_fit = false;
    window_from_break = from_break;
    set_prior(next_prior_set ? next_prior : o.default_spin_prior);
    next_prior_set = false;
    ++est.windows;
  }

  // Fits the newest min(count, max_frames) frames. On failure nothing but the LM's
  // workspace has changed (the caller undoes its appends).
  EstimatorStatus fit(bool warm) {
    // the newest max_frames frames within max_prediction of the newest (bounds the flight
    // integrated per evaluation: at most max_prediction / max_step steps plus one per frame)
    int nuse = std::min(count, o.max_frames);
    const double t_newest = buf[start + count - 1].t;
    while (nuse > 1 && t_newest - buf[start + count - nuse].t > o.max_prediction) --nuse;
    const WindowFrame* frames = buf + start + count - nuse;
    const double t_ref = frames[nuse - 1].t;
    problem.frames = frames;
    problem.count = nuse;
    problem.prior_mean = prior.mean;
    problem.prior_whitening = prior_whitening;
    for (int attempt = 0; attempt < 2; ++attempt) {
      const bool use_warm = warm && has_fit && attempt == 0;
      ball::BallState anchor;
      if (use_warm) {
        if (!propagate(o.model, est.state, t_ref - est.t, o.max_step, anchor)) continue;
      } else {
        if (!constant_acceleration_fit(frames, nuse, t_ref, Vec3(0.0, 0.0, -o.model.gravity), anchor.p, anchor.v,
                                       nullptr))
          return EstimatorStatus::kFitFailed;
        anchor.w = prior.mean;
      }
      problem.anchor = anchor.vector();
      // Units of the parameters: the previous fit's standard errors for an update (the
      // warm start is about one away from the new optimum, so the relative step criterion
      // is in standard errors), fixed units for a first fit.
      if (use_warm) {
        problem.scale = est.covariance.diagonal().cwiseMax(0.0).cwiseSqrt().cwiseMax(1e-9).cwiseMin(1e3);
      } else {
        problem.scale = parameter_scale();
      }
      Vec9 theta = Vec9::Zero();
      slots[0].theta.setConstant(kNaN);
      slots[1].theta.setConstant(kNaN);
      const CachedResidual fn{&problem, slots, &next_slot};
      // An update (warm start about one standard error from the new optimum): one
      // iteration, accepted when the Gauss-Newton step left there, |J d| (the distance
      // to the linear model's minimum in the metric of the fit: standard errors), is
      // below update_tolerance; else iterations to convergence from there.
      nls::LmSummary s;
      if (use_warm) {
        s = lm_one.solve(fn, theta);
        const double left = std::sqrt(std::max(0.0, 2.0 * s.relative_reduction * s.final_cost));
        if (s.status == nls::LmStatus::kMaxIterations && !(left <= o.update_tolerance)) {
          const int first = s.iterations;
          s = lm_more.solve(fn, theta);
          s.iterations += first;
        } else if (s.status == nls::LmStatus::kMaxIterations) {
          s.status = nls::LmStatus::kOk;  // the update's own criterion (update_tolerance)
          s.converged_by = nls::LmCriterion::kFunction;
        }
      } else {
        s = lm_first.solve(fn, theta);
      }
      if (!nls::usable(s.status)) continue;
      if (!finish(theta, s)) continue;
      return s.status == nls::LmStatus::kMaxIterations ? EstimatorStatus::kNotConverged : EstimatorStatus::kOk;
    }
    return EstimatorStatus::kFitFailed;
  }

  // The estimate and its covariance at the solution theta.
  bool finish(const Vec9& theta, const nls::LmSummary& s) {
    const int n = problem.count, m = 3 * n + 3;
    // the Jacobian at the solution (kept by CachedResidual; evaluated if not)
    JacobianSlot* sl = nullptr;
    for (JacobianSlot& c : slots)
      if (c.theta == theta && c.J.rows() == m) sl = &c;
    if (sl == nullptr) {
      sl = &slots[0];
      sl->J.resize(m, 9);  // bounded storage: no allocation
      sl->r.resize(m);
      if (!WindowResidual(&problem)(theta.data(), sl->r.data(), sl->J.data())) return false;
      sl->theta = theta;
    }
    // (J~^T J~)^-1, J~ the Jacobian with each block weighted by sqrt(rho') (the LM's
    // corrected Jacobian), unscaled: the variance factor below is ours.
    double chi2 = 0.0, chi2_in = 0.0, chi2_all = 0.0;
    int outliers = 0;
    const double c2 = o.loss_scale * o.loss_scale;
    const nls::RobustLoss loss{o.loss, o.loss_scale};
    jw.resize(m, 9);
    for (int k = 0; k <= n; ++k) {  // frame blocks, then the prior block
      const double s2 = sl->r.segment<3>(3 * k).squaredNorm();
      const bool inlier = o.loss == nls::LossKind::kTrivial || s2 <= c2;
      if (k < n) {
        chi2 += s2;
        outliers += inlier ? 0 : 1;
      }
      if (inlier) chi2_in += s2;
      chi2_all += s2;
      // the block's weight rho'(s) in the Gauss-Newton normal matrix (the LM's Triggs
      // correction of a concave loss is this reweighting: nls/robust_loss.h)
      jw.middleRows<3>(3 * k) = std::sqrt(nls::evaluate(loss, s2).d1) * sl->J.middleRows<3>(3 * k);
    }
    Mat9 N;
    N.noalias() = jw.transpose() * jw;
    const Eigen::LLT<Mat9> llt(N);
    if (llt.info() != Eigen::Success) return false;
    Mat9 P = llt.solve(Mat9::Identity());
    // The variance factor of the fit: inlier residuals against their expected sum.
    const int n_in = n - outliers;
    double vf = 1.0;
    if (o.covariance_scaling != CovarianceScaling::kModel) {
      const double dof = std::max(0.0, 3.0 * n_in - 6.0);
      const double expected = (inlier_chi2_mean / 3.0) * (3.0 * n_in + 3.0 - 9.0);
      const double raw = expected > 0.0 ? chi2_in / expected : 1.0;
      const double nu0 = o.scale_prior_dof;
      vf = (nu0 + dof) > 0.0 ? (nu0 + dof * raw) / (nu0 + dof) : 1.0;
      if (o.covariance_scaling == CovarianceScaling::kFitAtLeastModel) vf = std::max(vf, 1.0);
    }
    P *= vf;
    const ball::BallVector x = problem.anchor + problem.scale.cwiseProduct(theta);
    const Mat9 Px = problem.scale.asDiagonal() * P * problem.scale.asDiagonal();
    if (!x.allFinite() || !Px.allFinite()) return false;
    // Spin directions the data determine: eigenvalues of S^-1/2 P_w S^-1/2 (S the prior
    // covariance) below ratio^2.
    const Mat3 Wp = prior_whitening;
    const Mat3 G = Wp * Px.block<3, 3>(6, 6) * Wp.transpose();
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(0.5 * (G + G.transpose()), Eigen::EigenvaluesOnly);
    int dirs = 0;
    const double r2 = o.spin_estimated_ratio * o.spin_estimated_ratio;
    for (int i = 0; i < 3; ++i) dirs += eig.eigenvalues()[i] < r2 ? 1 : 0;

    est.t = problem.frames[n - 1].t;
    est.state = ball::BallState::from_vector(x);
    est.covariance = 0.5 * (Px + Px.transpose());
    est.frames = n;
    est.window_start = problem.frames[0].t;
    est.outliers = outliers;
    est.spin_directions = dirs;
    est.variance_factor = vf;
    est.chi2 = chi2;
    chi2_total = chi2_all;
    est.iterations = s.iterations;
    has_fit = true;
    // drop the frames beyond max_frames now that the fit holds
    if (count > n) {  // the frames the fit left out (beyond max_frames or max_prediction)
      start += count - n;
      count = n;
    }
    ++counters.fitted;
    return true;
  }

  // Innovation chi-square of a frame against the fit's prediction.
  double innovation(double t, const Vec3& z, const Mat3& R) const {
    ball::BallState x;
    Mat9 phi;
    if (!(std::abs(t - est.t) <= o.max_prediction) || !propagate(o.model, est.state, t - est.t, o.max_step, x, &phi))
      return std::numeric_limits<double>::infinity();
    const Eigen::Matrix<double, 3, 9> H = phi.topRows<3>();
    const Mat3 S = H * est.covariance * H.transpose() + R;
    const Eigen::LLT<Mat3> llt(S);
    if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
    const Vec3 e = z - x.p;
    return e.dot(llt.solve(e));
  }

  // The suspects fit one flight: a flight of constant acceleration (gravity, then the
  // model's acceleration at the fitted velocity: drag and Magnus over the short span),
  // chi-square test at break_probability.
  bool suspects_consistent() const {
    if (n_pending < 3) return true;  // two frames always fit
    const double t_ref = pending[n_pending - 1].t;
    double chi2 = 0.0;
    Vec3 p, v;
    if (!constant_acceleration_fit(pending, n_pending, t_ref, Vec3(0.0, 0.0, -o.model.gravity), p, v, nullptr))
      return false;
    const Vec3 a = o.model.acceleration<double>(v, prior.mean);
    if (!constant_acceleration_fit(pending, n_pending, t_ref, a, p, v, &chi2)) return false;
    return chi2 <= break_threshold[n_pending];
  }

  EstimatorStatus update(double t, const Vec3& z, const Mat3& R) {
    ++counters.updates;
    new_window = false;
    if (!std::isfinite(t) || !z.allFinite() || !R.allFinite()) {
      ++counters.rejected;
      return EstimatorStatus::kNonFiniteInput;
    }
    WindowFrame f;
    if (!spd_whitening(R, f.whitening)) {
      ++counters.rejected;
      return EstimatorStatus::kInvalidCovariance;
    }
    if (any_frame && !(t > newest_t)) {
      ++counters.rejected;
      return EstimatorStatus::kTimeNotIncreasing;
    }
    f.t = t;
    f.world_p = z;
    if (any_frame && t - newest_t > o.max_prediction && (count > 0 || n_pending > 0)) {
      // longer than a flight without a frame: the ball was lost; a new window (and flight)
      n_pending = 0;
      begin_window(false);
    }

    if (!has_fit) {  // collecting: every frame joins the window
      if (count == 0 && !window_from_break && est.windows == 0) est.windows = 1;
      append(f);
      accept_time(t);
      if (count < o.min_frames) return EstimatorStatus::kOk;  // collecting: no estimate yet (has_fit false)
      const EstimatorStatus st = fit(false);
      if (is_failure(st)) {
        --count;
        ++counters.failed_fits;
        restore_time();
        return st;
      }
      if (count == o.min_frames && chi2_total > first_fit_threshold) {
        // the first frames do not fit one flight (an outlier among them): drop the oldest
        // and collect on
        has_fit = false;
        ++start;
        --count;
        ++counters.gated;
        return EstimatorStatus::kOk;  // collecting on
      }
      new_window = window_from_break;  // the first fit of a window a break started
      window_from_break = false;
      return st;
    }

    const double d2 = innovation(t, z, R);
    if (d2 <= o.gate) {  // within the gate: the suspects were outliers (discarded); the frame joins
      const int saved_count = count;
      append(f);
      const EstimatorStatus st = fit(true);
      if (is_failure(st)) {
        undo_appends(saved_count);
        ++counters.failed_fits;
        return st;
      }
      counters.gated += n_pending;
      n_pending = 0;
      accept_time(t);
      return st;
    }

    // a suspect
    if (n_pending >= kMaxPendingFrames) drop_oldest_pending();
    pending[n_pending++] = f;
    ++counters.suspects;
    accept_time(t);
    if (n_pending < o.break_frames) return EstimatorStatus::kSuspect;
    if (!suspects_consistent()) {  // not one flight: the oldest suspect was an outlier
      drop_oldest_pending();
      return EstimatorStatus::kSuspect;
    }
    // a break: the suspects start a new window
    if (start + count + n_pending > 2 * kCapacity) {  // room after the old window (kept for an undo)
      std::memmove(static_cast<void*>(buf), static_cast<const void*>(buf + start), sizeof(WindowFrame) * count);
      start = 0;
    }
    const int saved_start = start, saved_count = count;
    const BallEstimate saved_est = est;
    const SpinPrior saved_prior = prior, saved_next = next_prior;
    const bool saved_next_set = next_prior_set;
    const double before = newest().t;
    begin_window(true);
    for (int i = 0; i < n_pending; ++i) append(pending[i]);
    EstimatorStatus st = EstimatorStatus::kOk;  // no fit yet when min_frames > break_frames
    if (count >= o.min_frames) {
      st = fit(false);
      if (is_failure(st)) {  // keep the old window and the suspects
        start = saved_start;
        count = saved_count;
        est = saved_est;
        has_fit = true;
        window_from_break = false;
        set_prior(saved_prior);
        next_prior = saved_next;
        next_prior_set = saved_next_set;
        ++counters.failed_fits;
        return EstimatorStatus::kSuspect;
      }
      window_from_break = false;
    }
    break_before = before;
    break_after = pending[0].t;
    n_pending = 0;
    ++counters.breaks;
    new_window = true;
    return st;
  }

  // Appends only add frames after the window, and a compaction moves the whole window
  // (old frames first) to the buffer's start: the old window is always the first
  // saved_count frames from `start`.
  void undo_appends(int saved_count) { count = saved_count; }

  void drop_oldest_pending() {
    for (int i = 1; i < n_pending; ++i) pending[i - 1] = pending[i];
    --n_pending;
    ++counters.gated;
  }

  double prev_newest_t = -std::numeric_limits<double>::infinity();
  bool prev_any = false;
  void accept_time(double t) {
    prev_newest_t = newest_t;
    prev_any = any_frame;
    newest_t = t;
    any_frame = true;
  }
  void restore_time() {
    newest_t = prev_newest_t;
    any_frame = prev_any;
  }

  EstimatorStatus state_at(double t, ball::BallState& x, Mat9* cov) const {
    if (!has_fit) return count == 0 && n_pending == 0 ? EstimatorStatus::kEmptyWindow : EstimatorStatus::kWindowTooShort;
    if (!std::isfinite(t) || std::abs(t - est.t) > o.max_prediction) return EstimatorStatus::kInvalidQuery;
    Mat9 phi;
    if (!propagate(o.model, est.state, t - est.t, o.max_step, x, cov != nullptr ? &phi : nullptr))
      return EstimatorStatus::kInvalidQuery;
    if (cov != nullptr) {
      *cov = phi * est.covariance * phi.transpose();
      *cov = 0.5 * (*cov + cov->transpose());
    }
    return EstimatorStatus::kOk;
  }

  EstimatorStatus refit() {
    if (count == 0) return EstimatorStatus::kEmptyWindow;
    if (count < o.min_frames) return EstimatorStatus::kWindowTooShort;
    const EstimatorStatus st = fit(has_fit);
    if (is_failure(st)) ++counters.failed_fits;
    return st;
  }
};

// ----------------------------------------------------------------------------------------
BallEstimator::BallEstimator(const EstimatorOptions& options) {
  options.validate();
  impl_ = std::make_unique<Impl>(options);
}
BallEstimator::~BallEstimator() = default;
BallEstimator::BallEstimator(const BallEstimator& other) : impl_(std::make_unique<Impl>(*other.impl_)) {
  impl_->problem.model = &impl_->o.model;
}
BallEstimator& BallEstimator::operator=(const BallEstimator& other) {
  if (this != &other) {
    *impl_ = *other.impl_;
    impl_->problem.model = &impl_->o.model;
  }
  return *this;
}
BallEstimator::BallEstimator(BallEstimator&&) noexcept = default;
BallEstimator& BallEstimator::operator=(BallEstimator&&) noexcept = default;

EstimatorStatus BallEstimator::update(double t, const Vec3& world_p, const Mat3& covariance) {
  return impl_->update(t, world_p, covariance);
}
EstimatorStatus BallEstimator::state_at(double t, ball::BallState& x, Mat9* covariance) const {
  return impl_->state_at(t, x, covariance);
}
const BallEstimate& BallEstimator::estimate() const { return impl_->est; }
bool BallEstimator::has_estimate() const { return impl_->has_fit; }
bool BallEstimator::new_window() const { return impl_->new_window; }
namespace {
EstimatorStatus check_prior(const SpinPrior& prior) {
  if (!prior.mean.allFinite() || !prior.covariance.allFinite()) return EstimatorStatus::kNonFiniteInput;
  Mat3 w;
  return spd_whitening(prior.covariance, w) ? EstimatorStatus::kOk : EstimatorStatus::kInvalidCovariance;
}
}  // namespace

EstimatorStatus BallEstimator::set_model(const ball::FlightModel<>& model) {
  if (!model.valid()) return EstimatorStatus::kNonFiniteInput;
  impl_->o.model = model;  // problem.model points at it: the next fit uses it
  return EstimatorStatus::kOk;
}
EstimatorStatus BallEstimator::set_spin_prior(const SpinPrior& prior) {
  const EstimatorStatus st = check_prior(prior);
  if (is_ok(st)) impl_->set_prior(prior);
  return st;
}
EstimatorStatus BallEstimator::set_next_spin_prior(const SpinPrior& prior) {
  const EstimatorStatus st = check_prior(prior);
  if (is_ok(st)) {
    impl_->next_prior = prior;
    impl_->next_prior_set = true;
  }
  return st;
}
void BallEstimator::start_window() {
  Impl& m = *impl_;
  m.begin_window(false);
  for (int i = 0; i < m.n_pending; ++i) m.append(m.pending[i]);
  m.n_pending = 0;
}
EstimatorStatus BallEstimator::refit() { return impl_->refit(); }
void BallEstimator::reset() { impl_->reset(); }
int BallEstimator::window_frames() const { return impl_->count; }
int BallEstimator::pending_frames() const { return impl_->n_pending; }
double BallEstimator::last_break_before() const { return impl_->break_before; }
double BallEstimator::last_break_after() const { return impl_->break_after; }
const EstimatorCounters& BallEstimator::counters() const { return impl_->counters; }
const EstimatorOptions& BallEstimator::options() const { return impl_->o; }

}  // namespace juggler::estimation
