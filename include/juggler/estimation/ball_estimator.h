#pragma once
// The ball-state estimator (docs/estimation.md, "Estimator"): camera frames in, the ball
// state (position, velocity, spin) and its covariance at any time out.
//
//   estimation::EstimatorOptions o;            // the case-study ball, Huber loss, 128-frame window
//   estimation::BallEstimator estimator(o);    // validates (throws std::invalid_argument)
//   // per delivered camera frame (exposure time, position, world covariance):
//   const estimation::EstimatorStatus s = estimator.update(f.t_exposure, f.world_p, f.covariance);
//   // at any time, e.g. now (the frame's delivery) or the planned impact:
//   ball::BallState x;  estimation::Mat9 P;
//   if (estimation::usable(estimator.state_at(t, x, &P))) ...
//   // before an impact, the spin the reset map predicts for the next flight:
//   estimator.set_next_spin_prior({w_plus, Mat3::Identity() * 25.0});
//
// Method. The frames since the last impact (the window: the newest max_frames, within
// max_prediction of the newest) are fitted by one flight of the flight model, with the library's
// Levenberg-Marquardt (nls/levenberg_marquardt.h) on the problem of
// estimation/window_residual.h: 9 parameters (p, v, w at the newest frame), 3 whitened
// residuals per frame under a robust loss per frame (Huber by default: frames beyond
// loss_scale standard deviations lose influence), and 3 residuals of a Gaussian prior on
// the spin. Spin: the prior (set by the caller: the reset map's prediction) holds the
// spin in the directions the data cannot see (early in a flight, and always the spin
// along the velocity, which has no Magnus effect) and the data take over where they can;
// BallEstimate::spin_directions counts the directions the data determine (posterior
// standard deviation below spin_estimated_ratio of the prior's). Each update warm-starts
// from the previous fit, propagated to the new frame: one LM iteration, more only when
// the Gauss-Newton step left exceeds update_tolerance standard errors. The first fit of a
// window must pass a chi-square test of one flight (else its oldest frame is dropped).
// Covariance: the Gauss-Newton normal matrix (J~^T J~)^-1 at the solution (J~ weighted
// by the robust loss as the LM's corrected Jacobian), times the fit's
// variance factor (see CovarianceScaling), propagated to a requested time through the
// flight's state-transition matrix: P(t) = Phi P Phi^T.
// Impacts: a frame whose innovation (its distance to the predicted position, in the
// metric of the predicted covariance plus the frame's own) exceeds `gate` is held as
// suspect and kept out of the fit. A frame within the gate discards the suspects (they
// were outliers: chi-square gating); break_frames consecutive suspects that fit one flight
// among themselves (a constant-acceleration fit, chi-square test at break_probability) are a break in
// the flight, an impact: a new window starts with them, with the next spin prior
// (break_frames suspects that do not fit one flight: the oldest is discarded). Outliers
// the gate lets through (moderate ones, and any among the first frames of a window, when
// the prediction is still wide) are left to the robust loss.
// A frame more than max_prediction after the newest one starts a new window.
// Real time: update(), state_at() and the prior setters never allocate and never throw
// (the buffers are allocated at construction); bad input gets a status and leaves the
// state unchanged; the work of an update is bounded (docs/estimation.md).
#include <memory>

#include <juggler/ball/aerodynamics.h>
#include <juggler/ball/state.h>
#include <juggler/core/status.h>
#include <juggler/core/types.h>
#include <juggler/estimation/window_residual.h>
#include <juggler/nls/lm_options.h>

namespace juggler::estimation {

using Mat9 = Eigen::Matrix<double, 9, 9>;
using Vec9 = Eigen::Matrix<double, 9, 1>;

/// Suspects held before a break is declared (capacity of EstimatorOptions::break_frames).
inline constexpr int kMaxPendingFrames = 8;

/// Outcome of an estimator call. Normal outcomes of update() are kOk with the detail in
/// the estimator's state: a frame stored while the window is still shorter than
/// min_frames (collecting: has_estimate() is false, there is no estimate yet, not a worse
/// one), and a break (BallEstimator::new_window(): the estimate, if any, is of the new
/// flight).
enum class EstimatorStatus : int {
  kOk = 0,                   ///< frame taken: fitted (the estimate is updated) or stored while collecting
  /// Frame far from the fitted flight: held (outlier, or the start of a break), the
  /// estimate not updated with it. Degraded: the frame given was not used.
  kSuspect = 1,
  kNotConverged = 2,         ///< fitted, but the LM stopped at its iteration cap (best point kept)
  kNonFiniteInput = -1,      ///< NaN or infinite time, position or covariance
  kInvalidCovariance = -2,   ///< covariance not symmetric positive definite
  kTimeNotIncreasing = -3,   ///< exposure time not after the newest frame's
  kEmptyWindow = -4,         ///< query or refit: no frame since the last start
  kWindowTooShort = -5,      ///< query or refit: fewer than min_frames frames (no fit yet)
  kFitFailed = -6,           ///< the fit failed (non-finite flight): the frame was discarded, the state kept
  kInvalidQuery = -7,        ///< query time non-finite or farther than max_prediction from the estimate
};
JUGGLER_STATUS_NAMES(EstimatorStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kSuspect, "suspect: frame far from the fitted flight, held"),
    JUGGLER_STATUS_ROW(kNotConverged, "not converged: iteration cap reached, best point kept"),
    JUGGLER_STATUS_ROW(kNonFiniteInput, "non-finite input: time, position or covariance"),
    JUGGLER_STATUS_ROW(kInvalidCovariance, "invalid covariance: not symmetric positive definite"),
    JUGGLER_STATUS_ROW(kTimeNotIncreasing, "time not increasing: exposure not after the newest frame"),
    JUGGLER_STATUS_ROW(kEmptyWindow, "empty window: no frame since the last start"),
    JUGGLER_STATUS_ROW(kWindowTooShort, "window too short: fewer than min_frames frames"),
    JUGGLER_STATUS_ROW(kFitFailed, "fit failed: frame discarded, previous estimate kept"),
    JUGGLER_STATUS_ROW(kInvalidQuery, "invalid query: time non-finite or beyond max_prediction"));

/// The robust loss on each frame's whitened 3-D residual r (s = |r|^2, c = loss_scale) is
/// the solver's own nls::LossKind (nls/lm_options.h, as SciPy's least_squares); the
/// estimator takes kTrivial, kHuber or kCauchy. The old name stays as an alias.
using RobustLossKind = nls::LossKind;

/// How the covariance is scaled by the fit.
enum class CovarianceScaling : int {
  kModel = 0,  ///< (J^T J)^-1: the frames' covariances are trusted as given
  kFit = 1,    ///< times the variance factor of the fit (inlier residuals), shrunk towards 1 (scale_prior_dof)
  kFitAtLeastModel = 2,  ///< as kFit, never below 1
};

/// Gaussian prior on the spin, rad/s.
struct SpinPrior {
  Vec3 mean = Vec3::Zero();
  Mat3 covariance = Mat3::Identity() * 900.0;  ///< (rad/s)^2, symmetric positive definite (default sigma 30 rad/s)
  void validate(const char* owner = "SpinPrior") const;  ///< throws std::invalid_argument naming the field
};

struct EstimatorOptions {
  ball::FlightModel<> model = ball::make_flight_model(ball::BallParams());  ///< the estimator's flight model
  int max_frames = kMaxWindowFrames;  ///< in [min_frames, kMaxWindowFrames]: the window keeps the newest
  int min_frames = 3;                 ///< in [3, max_frames]: frames of the first fit of a window
  double max_step = 0.005;            ///< s, in (0, 0.05]: integration step bound (one step per frame at 200 Hz)
  nls::LossKind loss = nls::LossKind::kHuber;  ///< kTrivial, kHuber or kCauchy
  double loss_scale = 3.0;            ///< in [0.5, 100]: in standard deviations of a frame's 3-D residual
  double gate = 16.27;                ///< in [3, 1e6]: innovation chi-square (3 dof) beyond which a frame is suspect (16.27: p = 1e-3)
  int break_frames = 3;               ///< in [2, kMaxPendingFrames]: consecutive suspects that make a break
  double break_probability = 1e-3;    ///< in [1e-9, 0.5]: chi-square test of the suspects' own flight
  SpinPrior default_spin_prior;       ///< prior of a window when the caller set none
  CovarianceScaling covariance_scaling = CovarianceScaling::kFit;
  double scale_prior_dof = 10.0;      ///< in [0, 1e6]: weight (degrees of freedom) of the value 1 in the variance factor
  double spin_estimated_ratio = 0.5;  ///< in (0, 1): a spin direction is estimated when posterior sd < ratio * prior sd
  int max_iterations = 20;            ///< in [1, 1000]: LM iterations per update
  /// In (0, 1]: an update (warm-started) stops after one LM iteration when the
  /// Gauss-Newton step left, |J d| (the distance to the linearised optimum in the fit's
  /// own metric: standard errors), is below this; else it iterates to convergence.
  double update_tolerance = 0.05;
  /// In (0, 0.1]: the LM's relative step criterion of a window's first fit (parameters in
  /// units of 1 mm, 1 cm/s, 1 rad/s).
  double step_tolerance = 1e-6;
  double max_prediction = 2.0;        ///< s, in (0, 10]: |t - t_estimate| of a query

  /// Throws std::invalid_argument "EstimatorOptions.<field> = <value>: expected ...".
  void validate() const;
};

/// The fitted state at the newest frame of the window.
struct BallEstimate {
  double t = 0.0;              ///< time of the state: the newest frame's exposure, s
  ball::BallState state;       ///< p, v, w at t
  Mat9 covariance = Mat9::Zero();  ///< of [p; v; w] at t
  int frames = 0;              ///< frames in the fitted window
  double window_start = 0.0;   ///< exposure time of its oldest frame, s
  int outliers = 0;            ///< frames beyond loss_scale at the solution (down-weighted)
  int spin_directions = 0;     ///< 0..3: spin directions the data determine (see the file comment)
  double variance_factor = 1.0;  ///< the scale applied to (J^T J)^-1
  double chi2 = 0.0;           ///< sum of squared whitened frame residuals (all frames)
  int iterations = 0;          ///< LM iterations of the last fit
  int windows = 0;             ///< windows started since construction/reset (1 + breaks)
};

/// Counts since construction or reset().
struct EstimatorCounters {
  long updates = 0;      ///< update() calls
  long fitted = 0;       ///< successful fits
  long suspects = 0;     ///< frames held as suspects
  long gated = 0;        ///< suspects discarded as outliers (a later frame fitted, or they fitted no flight)
  long breaks = 0;       ///< breaks detected (impacts)
  long rejected = 0;     ///< bad input (non-finite, bad covariance, time not increasing)
  long failed_fits = 0;  ///< fits that failed (frame discarded)
};

class BallEstimator {
 public:
  /// Validates the options (throws std::invalid_argument naming the field) and allocates
  /// every buffer.
  explicit BallEstimator(const EstimatorOptions& options = EstimatorOptions());
  ~BallEstimator();
  BallEstimator(const BallEstimator& other);
  BallEstimator& operator=(const BallEstimator& other);
  BallEstimator(BallEstimator&&) noexcept;
  BallEstimator& operator=(BallEstimator&&) noexcept;

  /// One camera frame: exposure time t (s), measured position (world, m) and its
  /// covariance (world, m^2). No allocation, no throw; a failure status leaves the state
  /// unchanged.
  EstimatorStatus update(double t, const Vec3& world_p, const Mat3& covariance);

  /// The state at time t (either side of the estimate, within max_prediction) and, when
  /// covariance is not null, its covariance. kEmptyWindow / kWindowTooShort without a fit.
  EstimatorStatus state_at(double t, ball::BallState& x, Mat9* covariance = nullptr) const;

  /// The last fit (valid when has_estimate()).
  const BallEstimate& estimate() const;
  /// A window has been fitted (false while collecting its first min_frames frames).
  bool has_estimate() const;
  /// The last update() detected a break (an impact: the suspects started a new window),
  /// or gave the first fit of a window a break started; its status is then that of the
  /// fit (kOk, kNotConverged), or kOk with no estimate yet (has_estimate() false).
  bool new_window() const;

  /// The flight model of the fits from the next one on (online identification,
  /// estimation/identification.h). kNonFiniteInput for a model that is not valid (nothing
  /// changes); no allocation, no throw.
  EstimatorStatus set_model(const ball::FlightModel<>& model);
  /// The spin prior of the current window (used from the next fit; refit() to apply now).
  /// kNonFiniteInput / kInvalidCovariance for a bad prior (nothing changes); no throw.
  EstimatorStatus set_spin_prior(const SpinPrior& prior);
  /// The spin prior of the window that the next break (or start_window()) starts; used
  /// once, then default_spin_prior again. Statuses as set_spin_prior.
  EstimatorStatus set_next_spin_prior(const SpinPrior& prior);
  /// Ends the current window (an impact known to the caller): the next frames start a
  /// new one, with the next spin prior.
  void start_window();
  /// Fits the current window again (after set_spin_prior). kEmptyWindow / kWindowTooShort.
  EstimatorStatus refit();
  /// Forgets everything (window, suspects, estimate, priors, counters).
  void reset();

  int window_frames() const;   ///< frames in the window (fitted or collecting)
  int pending_frames() const;  ///< suspects held
  /// Exposure times of the last frame before and the first frame after the last break
  /// (NaN before any break): the impact lies between them.
  double last_break_before() const;
  double last_break_after() const;
  const EstimatorCounters& counters() const;
  const EstimatorOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace juggler::estimation
