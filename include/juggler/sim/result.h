#pragma once
// The outcome of a simulated run: its status, what happened at every impact (planned
// beside actual), the envelope the run was held to and how often it left it.
//
// Honest outcomes: a run that completes every impact but leaves its envelope has the
// status kOutOfEnvelope (> 0: completed, degraded), and the RESULT line carries the
// status and every count. The envelope (docs/architecture.md, README "Run status"):
//   - tracking:    a CLIK step whose paddle position error exceeds tracking_error (m);
//   - limited:     a CLIK step slowed by joint velocity limits;
//   - timing:      an impact earlier or later than planned by more than timing_error (s);
//   - wrong paddle: an impact taken by the other paddle than planned;
//   - target:      an impact whose error (docs/model.md section 7) exceeds target_error (m);
//   - degraded plans: impact plans or segments that were usable but not converged;
//   - infeasible plans: plans the feasibility preview found beyond the robot's limits
//     (docs/timing.md), kept and reported (a refused one ends the run: kInfeasible).
#include <array>
#include <cstddef>
#include <string>
#include <type_traits>
#include <vector>

#include <juggler/core/status.h>
#include <juggler/core/types.h>
#include <juggler/estimation/identification.h>
#include <juggler/juggling/interval_decision.h>
#include <juggler/sim/error_windows.h>

namespace juggler::sim {

enum class PaddleMode : int { kKinematic = 0, kRobot = 1 };
inline const char* to_string(PaddleMode m) { return m == PaddleMode::kRobot ? "robot" : "kinematic"; }

enum class SimStatus : int {
  kOk = 0,
  kOutOfEnvelope = 1,     ///< completed, but outside the envelope (see SimResult::envelope)
  kDropped = -1,          ///< the ball reached the floor or missed both paddles (see drop)
  kPlanningFailed = -2,   ///< the loop could not plan an impact or a paddle segment
  kRobotFailed = -3,      ///< a CLIK step failed
  kFlightFailed = -4,     ///< the flight integration failed
  kInvalidInput = -5,     ///< non-finite initial state
  kInfeasible = -6,       ///< a plan beyond the robot's limits was refused before execution (docs/timing.md)
  kInternalError = -7,    ///< an exception inside the run (e.g. an allocation failure); message: its text
  kOutputFailed = -8,     ///< the recorder failed (e.g. a file I/O error); message: the exception's text
};
/// The texts are one word each (the RESULT line's status=...); SimResult::message says more.
JUGGLER_STATUS_NAMES(SimStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kOutOfEnvelope, "out_of_envelope"),
    JUGGLER_STATUS_ROW(kDropped, "dropped"),
    JUGGLER_STATUS_ROW(kPlanningFailed, "planning_failed"),
    JUGGLER_STATUS_ROW(kRobotFailed, "robot_failed"),
    JUGGLER_STATUS_ROW(kFlightFailed, "flight_failed"),
    JUGGLER_STATUS_ROW(kInvalidInput, "invalid_input"),
    JUGGLER_STATUS_ROW(kInfeasible, "infeasible"),
    JUGGLER_STATUS_ROW(kInternalError, "internal_error"),
    JUGGLER_STATUS_ROW(kOutputFailed, "output_failed"));

enum class DropReason : int { kNone = 0, kFloor = 1, kMissed = 2 };
inline const char* to_string(DropReason d) {
  return d == DropReason::kFloor ? "floor" : d == DropReason::kMissed ? "missed" : "none";
}

/// The bounds a run is held to (see the file comment). Defaults: 1 mm, 5 ms, 10 mm.
struct Envelope {
  double tracking_error = 1e-3;  ///< m, > 0
  double timing_error = 5e-3;    ///< s, > 0
  double target_error = 1e-2;    ///< m, > 0
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// How often a run left its envelope.
struct EnvelopeCounts {
  long tracking_steps = 0;   ///< CLIK steps above the tracking bound
  long limited_steps = 0;    ///< CLIK steps slowed by joint velocity limits
  int timing_impacts = 0;    ///< impacts off their planned time by more than the bound
  int wrong_paddle = 0;      ///< impacts taken by the other paddle
  int target_impacts = 0;    ///< impacts with an error above the bound
  int degraded_plans = 0;    ///< usable but degraded plans
  int infeasible_plans = 0;  ///< plans beyond the robot's limits (feasibility preview), kept
  long total() const {
    return tracking_steps + limited_steps + timing_impacts + wrong_paddle + target_impacts + degraded_plans +
           infeasible_plans;
  }
};

/// What happened at one impact (1-based index), planned beside actual.
struct ImpactOutcome {
  int index = 0;
  int planned_paddle = 0;        ///< juggling::kRight / kLeft
  int paddle = 0;                ///< the paddle that really hit
  double planned_time = 0.0;     ///< s
  double time = 0.0;             ///< s, the contact instant
  Vec3 planned_point = Vec3::Zero();  ///< planned ball centre at the impact (stage 1)
  Vec3 point = Vec3::Zero();          ///< actual ball centre at the contact
  Vec3 expected = Vec3::Zero();       ///< docs/model.md section 7: p_expected_j
  Vec3 target = Vec3::Zero();         ///< p_des of this impact's throw
  double error = 0.0;            ///< |point - expected| (m), docs/model.md section 7
  double plan_error = 0.0;       ///< |point - planned_point| (m)
  double planned_paddle_speed = 0.0;  ///< |planned paddle velocity| (m/s)
  double paddle_speed = 0.0;          ///< |actual surface velocity at the contact point| (m/s)
  double paddle_position_error = 0.0;    ///< |actual - planned surface centre| at the contact (m)
  double paddle_orientation_error = 0.0; ///< angle between actual and planned normal (rad)
  double paddle_velocity_error = 0.0;    ///< |actual - planned paddle velocity| (m/s)
  double contact_offset = 0.0;   ///< distance of the contact point from the disk centre (m)
  double dt_out = 0.0;           ///< interval stage 2 planned this throw with (s)
  double next_interval = 0.0;    ///< interval of the flight that really follows (s)
  int replans = 0;               ///< re-plans of this impact during its flight
  Vec3 v_minus = Vec3::Zero(), v_plus = Vec3::Zero();
  /// Previous throw's aim: how early this impact came, in time (dt_out of impact j-1
  /// minus the real interval; > 0 in the paper's case-3 timing) and in space (the
  /// distance the ball still had to fly to its p_des, = error for j > 1).
  double early_by_time = 0.0;
  double early_by_distance = 0.0;
  juggling::IntervalDecision timing;  ///< the interval's decision and the preview's figures (docs/timing.md)
  // Perception (docs/perception.md): the sensor's estimate this impact's last
  // plan was made from, against the sensor's truth label (NaN errors without a label).
  double estimate_time = 0.0;            ///< s, t_state of that estimate
  double estimate_position_error = 0.0;  ///< m, |p - p_true| at estimate_time
  double estimate_velocity_error = 0.0;  ///< m/s
  double estimate_position_sd = 0.0;     ///< m, sqrt(trace) of the reported position covariance
  double estimate_velocity_sd = 0.0;     ///< m/s, the same for the velocity
  double estimate_nees = 0.0;            ///< (p, v) NEES with the reported covariance (NaN: singular)
  double first_estimate_position_error = 0.0;  ///< m: the estimate of the flight's first plan
  double first_estimate_velocity_error = 0.0;  ///< m/s
  double accel_jump = 0.0;               ///< m/s^2: largest reference acceleration jump at this impact's re-plans
  // Online identification (docs/identification.md): the estimates and the
  // planner's model at this impact (identifying: the sensor identifies).
  bool identifying = false;
  estimation::ModelEstimate identification;
};

struct SimResult {
  SimStatus status = SimStatus::kInvalidInput;
  PaddleMode mode = PaddleMode::kRobot;  ///< how the paddles moved
  DropReason drop = DropReason::kNone;
  std::string message;          ///< what ended the run, in words
  int scheduled_impacts = 0;
  int impact_count = 0;         ///< impacts that happened
  int drops = 0;                ///< 0 or 1 (a drop ends the run)
  /// The outcomes of the last impacts (all of them unless SimOptions::keep_impacts
  /// limits the count), oldest first.
  std::vector<ImpactOutcome> impacts;
  /// m, per impact, oldest first: the same impacts as `impacts` (all of them, or the last
  /// SimOptions::keep_impacts). error_windows has every impact's.
  std::vector<double> errors;
  double mean_error = 0.0;      ///< m, over every impact (error_windows)
  double max_error = 0.0;       ///< m, over every impact
  // ---- Long runs (docs/soak.md) ---------------------------------------------
  /// Every impact's error, streamed (bounded memory however long the run): exact mean and
  /// max, median / 95th percentile / max per window of 100 impacts, whole-run quantiles.
  /// A drop ends a run, so impact_count is the number of impacts before the first drop.
  ErrorWindows error_windows;
  // --------------------------------------------------------------------------------------
  double sim_time = 0.0;        ///< s simulated
  double wall_time = 0.0;       ///< s of wall clock
  long ticks = 0;
  int ignored_crossings = 0;    ///< plane crossings outside a disk (the ball passed beside)
  Envelope envelope;            ///< the bounds of the run
  EnvelopeCounts counts;        ///< how often it left them
  // Robot runs: the CLIK statistics.
  std::array<long, 5> clik_status_counts{};  ///< ok, velocity limited, joint limit slowed, near singular, secondary limited
  long saturated_steps = 0;     ///< CLIK steps with joints saturated at a bound (the task met by the others)
  double max_tracking_error = 0.0;  ///< m
  double min_velocity_scale = 1.0;
  int replans = 0;              ///< re-plans during flights, in all
  // Perception (docs/perception.md): the jump of a paddle reference's
  // acceleration at the instant the loop changes its plan (the segments fix pose and
  // twist at their ends, not the acceleration).
  double max_accel_jump = 0.0;          ///< m/s^2, linear, at a re-plan during a flight (kEstimate)
  double max_angular_accel_jump = 0.0;  ///< rad/s^2, angular, at a re-plan during a flight
  double max_plan_accel_jump = 0.0;     ///< m/s^2, linear, at the first plan of a flight (kAfterImpact)
  // Online identification (docs/identification.md): the estimates at the end of
  // the run, and how often the planner's model changed (refused: the loop's solver has
  // another model type).
  bool identifying = false;
  estimation::ModelEstimate identification;
  int model_updates = 0;
  int model_updates_refused = 0;

  bool completed() const { return usable(status); }
};

/// Impacts of r.impacts whose plan's feasibility preview could not refine itself within its
/// accuracy (juggling::IntervalDecision::preview_accurate false; docs/timing.md): its
/// figures may be wrong by more than the tolerance.
int preview_inaccurate_plans(const SimResult& r);
/// The figures a user reads from a run without code (run_scenario's second RESULT line,
/// Python's SimResult.detail()): the 95th percentile error, the identified model, the
/// timing decisions summarised and the joint that binds in each infeasible plan.
struct TimingSummary {
  int decisions = 0;    ///< kept impacts with a timing decision
  int chosen = 0;       ///< intervals chosen in a range (docs/timing.md)
  int fixed = 0;        ///< intervals fixed by the schedule
  int checked = 0;      ///< plans previewed against the robot's limits
  int unconverged = 0;  ///< chosen without meeting NLopt's tolerance (the best seen)
  int infeasible = 0;   ///< plans beyond the robot's limits (IntervalStatus::kInfeasible), kept
  double interval_min = 0.0, interval_max = 0.0;  ///< s, the planned outgoing intervals (0 without decisions)
  double tempo_deviation_max = 0.0;  ///< s, max |interval - desired| where a tempo was asked for
  double joint_speed_ratio_max = 0.0;  ///< peak joint speed / its limit, over the checked plans
  double time_us_mean = 0.0;         ///< mean wall time of a decision
};
/// One infeasible plan: its impact and the limit and joint that bind.
struct BindingJoint {
  int impact = 0;  ///< 1-based impact index
  juggling::BindingLimit limit = juggling::BindingLimit::kNone;
  int joint = -1;  ///< index in the robot's joints (-1: a paddle limit)
  double ratio = 0.0;  ///< the preview's figure of that limit: speed or acceleration ratio, or position margin
};
struct ResultDetail {
  /// m, 95th percentile of the impact errors: exact (type 7, numpy's default) when
  /// SimResult::errors holds every impact, else the whole-run histogram's (docs/soak.md).
  double p95_error = 0.0;
  bool p95_exact = true;
  bool identifying = false;  ///< the run identified its model (docs/identification.md)
  estimation::ModelEstimate identification;  ///< = SimResult::identification
  TimingSummary timing;      ///< over SimResult::impacts (the kept impacts)
  std::vector<BindingJoint> binding;  ///< every kept infeasible plan, in impact order
};
ResultDetail result_detail(const SimResult& r);

/// Infeasible plans listed by result_detail_line (the rest are counted).
inline constexpr std::size_t kDetailBindingShown = 8;

/// "RESULT <name>_detail p95_error_mm=.. identification=on kd=.. kd_sd=.. kl=.. kl_sd=..
///  e=.. e_sd=.. kp=.. kp_sd=.. identified=kd,e model_updates=.. intervals=.. chosen=..
///  fixed=.. checked=.. unconverged=.. interval_min_s=.. interval_max_s=.. tempo_dev_max_ms=..
///  joint_speed_ratio_max=.. timing_infeasible=.. binding_joints=<impact>:<joint>:<limit>,..".
/// Without identification: identification=off and no coefficients; binding_joints=none
/// without infeasible plans; after kDetailBindingShown of them, ",+<n>_more" (all of them
/// are in result_detail(r).binding). `joint_names` (the robot's, Simulator::paddles().joint_names())
/// names the joints; without them, or for an index beyond them, the index is printed.
std::string result_detail_line(const std::string& name, const SimResult& r,
                               const std::vector<std::string>& joint_names = {});

/// "RESULT <name> impacts=<k> mean_error_mm=<x> max_error_mm=<y> drops=<d> status=<s>
///  tracking_steps=.. limited_steps=.. timing_impacts=.. wrong_paddle=.. target_impacts=..
///  degraded_plans=.. max_tracking_mm=.. infeasible_plans=..".
std::string result_line(const std::string& name, const SimResult& r);

}  // namespace juggler::sim
