#pragma once
// The per-impact computation's options, status codes and result (docs/model.md section 3).
#include <cmath>
#include <stdexcept>
#include <string>

#include <juggler/core/types.h>
#include <juggler/nls/lm_options.h>

#include <type_traits>

#include <juggler/core/status.h>

namespace juggler::batting {

/// How the two remaining degrees of freedom of the paddle (its orientation) are fixed
/// once the post-impact velocity is chosen (docs/model.md section 3, "orientation rule").
enum class OrientationRule : int {
  /// The tangential post-impact spin (paddle frame x, y) equals a target (default 0).
  /// Without incoming spin: the closed-form mirror law; with spin: 2x2 least squares.
  kSpinTarget = 0,
  /// The paddle velocity is along its own normal (v_ip = s n): 3x3 least squares.
  kNormalVelocity = 1,
  /// The smallest paddle speed |v_ip| (bounded 2-D minimisation with NLopt).
  kMinimumSpeed = 2,
};

/// Where the paddle surface centre is put at the impact instant.
enum class PaddlePlacement : int {
  kSurfaceContact = 0,  ///< p_imp - r n: the ball sphere touches the surface then (default)
  kBallCentre = 1,      ///< p_imp: the paper's choice (a real contact happens early)
};

/// Stage 1 (the coming impact): least squares through the backward flight, as the paper
/// does, or the fast path, forward integration of the measurement (its exact solution).
enum class PredictionMethod : int { kLeastSquares = 0, kForward = 1 };

/// The simplified flight model behind the initial guesses of stages 1 and 2.
enum class InitialGuess : int {
  kDragFree = 0,    ///< the parabola
  kLinearDrag = 1,  ///< drag linearised at a frozen speed (closed form)
};

/// KDL sign convention: 0 ok, > 0 degraded but usable, < 0 failure (plan not usable).
enum class ImpactStatus : int {
  kOk = 0,
  kNotConverged = 1,          ///< a least-squares stage hit its iteration cap; residuals say how close
  kInvalidMeasurement = -1,   ///< NaN or infinite measured state
  kInvalidInterval = -2,      ///< dt_in or dt_out not finite, <= min_interval or > max_interval
  kInvalidTarget = -3,        ///< NaN or infinite target
  kUnphysicalThrow = -4,      ///< the throw needs a post-impact speed above max_throw_speed
  kNoNormal = -5,             ///< v+ equals v- (|v+ - v-| <= min_velocity_change): no normal
  kOrientationOutOfRange = -6,///< theta, phi or the tilt outside the allowed ranges
  kPaddleTooFast = -7,        ///< the paddle would need a speed above max_paddle_speed
  kNotApproaching = -8,       ///< the ball would not move into the paddle (no impact)
  kPredictionFailed = -9,     ///< stage 1 did not converge to a usable point
  kThrowFailed = -10,         ///< stage 2 did not converge to a usable point
  kOrientationFailed = -11,   ///< the orientation rule's solve failed
  kInvalidOptions = -12,      ///< the solver's options are invalid (see ImpactOptions::check)
  kWorkLimit = -13,           ///< a flight needs more than max_flight_steps mesh steps, or the
                              ///< solve more than max_solve_work (interval too long, speed or
                              ///< spin too high for flight_tolerance)
};

JUGGLER_STATUS_NAMES(ImpactStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kNotConverged, "not converged: a stage hit its iteration cap"),
    JUGGLER_STATUS_ROW(kInvalidMeasurement, "invalid measurement: NaN or infinite ball state"),
    JUGGLER_STATUS_ROW(kInvalidInterval, "invalid interval: dt_in or dt_out not finite or outside (min_interval, max_interval]"),
    JUGGLER_STATUS_ROW(kInvalidTarget, "invalid target: NaN or infinite"),
    JUGGLER_STATUS_ROW(kUnphysicalThrow, "unphysical throw: post-impact speed above max_throw_speed"),
    JUGGLER_STATUS_ROW(kNoNormal, "no normal: post-impact velocity equals the incoming one"),
    JUGGLER_STATUS_ROW(kOrientationOutOfRange, "orientation out of range: theta, phi or tilt outside the allowed ranges"),
    JUGGLER_STATUS_ROW(kPaddleTooFast, "paddle too fast: paddle speed above max_paddle_speed"),
    JUGGLER_STATUS_ROW(kNotApproaching, "not approaching: the ball would not move into the paddle"),
    JUGGLER_STATUS_ROW(kPredictionFailed, "prediction failed: stage 1 did not converge"),
    JUGGLER_STATUS_ROW(kThrowFailed, "throw failed: stage 2 did not converge"),
    JUGGLER_STATUS_ROW(kOrientationFailed, "orientation failed: the orientation rule's solve failed"),
    JUGGLER_STATUS_ROW(kInvalidOptions, "invalid options"),
    JUGGLER_STATUS_ROW(kWorkLimit, "work limit: a flight or the solve needs more Dormand-Prince steps than allowed"));

struct ImpactOptions {
  PredictionMethod prediction = PredictionMethod::kLeastSquares;
  InitialGuess initial_guess = InitialGuess::kLinearDrag;
  OrientationRule orientation = OrientationRule::kSpinTarget;
  PaddlePlacement placement = PaddlePlacement::kSurfaceContact;
  /// kSpinTarget: the post-impact spin's tangential components in the paddle frame (rad/s).
  double spin_target_x = 0.0;
  double spin_target_y = 0.0;

  /// The flights inside the least-squares stages are Dormand-Prince 5 on a fixed mesh,
  /// graded along the flight of the stage's initial guess (ball::FlightSteps::graded:
  /// finer where the velocity turns fast, at slow apexes) for an estimated position error
  /// of flight_tolerance (m), steps never longer than flight_max_step (s). The estimate
  /// errs on the safe side: with 1e-10 the 3,000 random impacts of tests/test_batting.cpp
  /// land within 2e-11 m.
  double flight_tolerance = 1e-10;
  double flight_max_step = 0.025;

  /// The bound on the work of one solve, counted in Dormand-Prince steps (no wall clock):
  /// a flight whose mesh has more than max_flight_steps steps is never started, and one
  /// solve does at most max_solve_work units of work, a plain step counting 1, a step
  /// with velocity sensitivities 3 (it costs ~2.6x), an orientation least-squares
  /// iteration 3 and counting a mesh's steps 1/6 per step (batting/impact_solver.h,
  /// detail::WorkBudget). Past either the solve stops with kWorkLimit, or with
  /// kNotConverged when the spin loop's last accurate pass is a usable plan. One unit is
  /// ~0.14 us on the reference machine. 400 steps cover the tested envelope with room
  /// (0.8 s backward at 7 m/s and 70 rad/s: 220); a 5 s flight needs ~6,000. The 1,000
  /// random cases per rule of tests/test_batting.cpp take at most ~2,800 units (default
  /// rule), ~4,000 (kNormalVelocity), ~4,500 (kMinimumSpeed). Worst case with the
  /// defaults: docs/bad_input.md (bench_impact's `RESULT impact_worst`).
  int max_flight_steps = 400;
  int max_solve_work = 5000;

  /// Intervals must lie in (min_interval, max_interval] (s).
  double min_interval = 1e-3;
  double max_interval = 5.0;
  /// A throw that needs |v+| above this is refused (m/s).
  double max_throw_speed = 20.0;
  /// A plan whose paddle speed exceeds this is refused (m/s).
  double max_paddle_speed = 10.0;
  /// |v+ - v-| at or below this has no defined normal (m/s).
  double min_velocity_change = 1e-6;
  /// Allowed ranges (docs/model.md section 3: theta in (-pi, pi], phi in [-pi/2, pi/2]) and the largest
  /// angle between the paddle normal and the world z axis (rad).
  double theta_min = -kPi, theta_max = kPi;
  double phi_min = -kPi / 2, phi_max = kPi / 2;
  double max_tilt = 1.35;

  /// The post-impact spin enters stage 2's flight; stage 2 and the orientation rule are
  /// iterated until the spin changes by less than spin_tolerance (rad/s).
  /// The loop contracts linearly (by ~0.3 per pass with 50 rad/s of spin) and Broyden's
  /// steps speed it up (<= 8 passes over the 1,000 random cases of tests/test_batting.cpp
  /// with spin up to 70 rad/s); without incoming spin and with the default rule the spin
  /// is zero and one pass suffices.
  int max_spin_iterations = 25;
  double spin_tolerance = 1e-10;

  /// Stages 1 and 2 have exact solutions (zero residual). A stage counts as converged
  /// when its residual norm is at most stage_tolerance (m, m/s) or the solver met one of
  /// its criteria with a residual below stage_failure; above stage_failure it failed.
  double stage_tolerance = 1e-11;
  double stage_failure = 1e-6;

  /// The least-squares solves of stages 1 and 2, and of the orientation rules (whose
  /// spin residual is ~150 rad/s per rad of angle: a tighter step tolerance).
  /// Stage steps: the solves converge quadratically, so when the Gauss-Newton step is
  /// 1e-11 relative the point is already ~1e-13 from the solution.
  nls::LmOptions lm = default_lm(1e-11, 20);
  nls::LmOptions orientation_lm = default_lm(1e-15, 50);

  /// Iteration caps: the stages converge in 2-4 iterations over the tested envelope (the
  /// work budget above bounds them anyway), the orientation rules in up to ~40 (the
  /// normal-velocity rule's hardest first passes).
  static nls::LmOptions default_lm(double step_tolerance, int max_iterations = 20) {
    nls::LmOptions o;
    o.max_iterations = max_iterations;
    o.step_tolerance = step_tolerance;
    o.function_tolerance = 1e-20;
    o.gradient_tolerance = 1e-20;
    o.geodesic_acceleration = false;  // these problems are nearly linear: not worth the probe
    return o;
  }

  /// nullptr when valid, else a message naming the bad field (never throws).
  const char* check() const noexcept {
    auto fin = [](double v) { return std::isfinite(v); };
    if (static_cast<int>(prediction) < 0 || static_cast<int>(prediction) > 1) return "ImpactOptions.prediction: not a PredictionMethod";
    if (static_cast<int>(initial_guess) < 0 || static_cast<int>(initial_guess) > 1) return "ImpactOptions.initial_guess: not an InitialGuess";
    if (static_cast<int>(orientation) < 0 || static_cast<int>(orientation) > 2) return "ImpactOptions.orientation: not an OrientationRule";
    if (static_cast<int>(placement) < 0 || static_cast<int>(placement) > 1) return "ImpactOptions.placement: not a PaddlePlacement";
    if (!fin(spin_target_x) || !fin(spin_target_y)) return "ImpactOptions.spin_target_x/y: expected finite values (rad/s)";
    if (!fin(flight_tolerance) || flight_tolerance <= 0 || flight_tolerance > 1e-3) return "ImpactOptions.flight_tolerance: expected (0, 1e-3] m";
    if (!fin(flight_max_step) || flight_max_step <= 0 || flight_max_step > 0.1) return "ImpactOptions.flight_max_step: expected (0, 0.1] s";
    if (!fin(min_interval) || min_interval < 0) return "ImpactOptions.min_interval: expected a finite value >= 0 (s)";
    if (!fin(max_interval) || max_interval <= min_interval || max_interval > 60) return "ImpactOptions.max_interval: expected (min_interval, 60] s";
    if (!fin(max_throw_speed) || max_throw_speed <= 0) return "ImpactOptions.max_throw_speed: expected a finite value > 0 (m/s)";
    if (!fin(max_paddle_speed) || max_paddle_speed <= 0) return "ImpactOptions.max_paddle_speed: expected a finite value > 0 (m/s)";
    if (!fin(min_velocity_change) || min_velocity_change < 0) return "ImpactOptions.min_velocity_change: expected a finite value >= 0 (m/s)";
    if (!(theta_min >= -kPi - 1e-12 && theta_min < theta_max && theta_max <= kPi + 1e-12)) return "ImpactOptions.theta_min/theta_max: expected -pi <= theta_min < theta_max <= pi";
    if (!(phi_min >= -kPi / 2 - 1e-12 && phi_min < phi_max && phi_max <= kPi / 2 + 1e-12)) return "ImpactOptions.phi_min/phi_max: expected -pi/2 <= phi_min < phi_max <= pi/2";
    if (!(max_tilt > 0 && max_tilt <= kPi)) return "ImpactOptions.max_tilt: expected (0, pi] rad";
    if (!fin(stage_tolerance) || stage_tolerance <= 0 || !fin(stage_failure) || stage_failure < stage_tolerance)
      return "ImpactOptions.stage_tolerance/stage_failure: expected 0 < stage_tolerance <= stage_failure";
    if (max_spin_iterations < 1 || max_spin_iterations > 1000) return "ImpactOptions.max_spin_iterations: expected [1, 1000]";
    if (max_flight_steps < 1 || max_flight_steps > 100000)  // ball::FlightSteps::kMaxSteps
      return "ImpactOptions.max_flight_steps: expected [1, 100000] steps";
    if (max_solve_work < max_flight_steps || max_solve_work > 100000000)
      return "ImpactOptions.max_solve_work: expected [max_flight_steps, 1e8] step units";
    if (!fin(spin_tolerance) || spin_tolerance <= 0) return "ImpactOptions.spin_tolerance: expected a finite value > 0 (rad/s)";
    return nullptr;
  }
  /// Throws std::invalid_argument naming the bad field.
  void validate() const {
    if (const char* msg = check()) throw std::invalid_argument(msg);
    lm.validate();
    orientation_lm.validate();
  }
};

/// Everything the per-impact computation decides, world frame, SI units.
struct ImpactPlan {
  ImpactStatus status = ImpactStatus::kInvalidOptions;
  // Stage 1: the coming impact.
  Vec3 p_imp = Vec3::Zero();     ///< ball centre at the impact instant
  Vec3 v_minus = Vec3::Zero();   ///< incoming velocity
  Vec3 w_minus = Vec3::Zero();   ///< incoming spin (constant in flight)
  // Stage 2: the throw.
  Vec3 v_plus = Vec3::Zero();    ///< post-impact velocity that reaches the target in dt_out
  Vec3 w_plus = Vec3::Zero();    ///< post-impact spin the orientation rule predicts
  // The paddle at the impact instant (eq. 4).
  double theta = 0.0, phi = 0.0;               ///< R = R_Y(theta) R_X(phi)
  Mat3 world_R_paddle = Mat3::Identity();
  Vec3 normal = Vec3::UnitZ();                 ///< n = R e3
  Vec3 world_p_paddle = Vec3::Zero();          ///< surface centre (see PaddlePlacement)
  Vec3 world_v_paddle = Vec3::Zero();          ///< linear velocity (corrected eq. 4a)
  Vec3 world_w_paddle = Vec3::Zero();          ///< angular velocity (0, eq. 4)
  // Diagnostics.
  double stage1_residual = 0.0;       ///< |backward flight from (p_imp, v-) - measurement| (m, m/s)
  double stage2_residual = 0.0;       ///< |forward flight from (p_imp, v+) - target| (m)
  double orientation_residual = 0.0;  ///< residual of the orientation rule's conditions
  int stage1_iterations = 0, stage2_iterations = 0, orientation_iterations = 0;
  int spin_iterations = 0;            ///< stage-2 / orientation passes for the spin
  int flight_work = 0;                ///< flight work done, in step units (<= max_solve_work)
  nls::LmStatus stage1_status = nls::LmStatus::kInvalidInput;
  nls::LmStatus stage2_status = nls::LmStatus::kInvalidInput;
  double solve_time_us = 0.0;
};

}  // namespace juggler::batting
