#pragma once
// What the loop's timing decided for one impact (docs/timing.md): the outgoing interval,
// whether it was chosen or fixed, and what the feasibility preview found. Kept in
// juggling::ImpactRecord::timing and sim::ImpactOutcome::timing.
#include <limits>
#include <type_traits>

#include <juggler/core/status.h>

namespace juggler::juggling {

enum class IntervalStatus : int {
  kOk = 0,             ///< the plan is within the limits (or was not checked)
  kInfeasible = 1,     ///< beyond the robot's limits themselves (not only the choice's margin): the least violating interval
  kNoPlan = -1,        ///< no interval of the range gives a usable impact plan
  kInvalidRange = -2,  ///< the range is empty or not finite
};
JUGGLER_STATUS_NAMES(IntervalStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kInfeasible, "infeasible: the plan is beyond the robot's limits"),
    JUGGLER_STATUS_ROW(kNoPlan, "no plan: no interval of the range gives a usable impact plan"),
    JUGGLER_STATUS_ROW(kInvalidRange, "invalid range: empty or not finite"));

/// The limit nearest to binding (the largest of the hard constraints of docs/timing.md,
/// "NLopt's role"): the one that makes an infeasible plan infeasible.
enum class BindingLimit : int {
  kNone = 0,               ///< no usable plan (nothing was measured)
  kJointSpeed = 1,         ///< peak |qdot_i| / qdot_max_i (IntervalDecision::speed_joint)
  kJointAcceleration = 2,  ///< peak |qddot_i| / qddot_max_i (accel_joint)
  kPositionMargin = 3,     ///< distance to a position limit (margin_joint)
  kPaddleSpeed = 4,        ///< the planned paddle speed against timing.max_paddle_speed
  kPaddleAcceleration = 5, ///< the planned paddle acceleration against its bound
};
inline const char* to_string(BindingLimit b) {
  switch (b) {
    case BindingLimit::kJointSpeed: return "speed";
    case BindingLimit::kJointAcceleration: return "acceleration";
    case BindingLimit::kPositionMargin: return "position";
    case BindingLimit::kPaddleSpeed: return "paddle_speed";
    case BindingLimit::kPaddleAcceleration: return "paddle_acceleration";
    case BindingLimit::kNone: break;
  }
  return "none";
}

struct IntervalDecision {
  IntervalStatus status = IntervalStatus::kOk;
  bool chosen = false;     ///< the interval was chosen (false: fixed by the schedule)
  bool checked = false;    ///< the plan was previewed against the robot's limits
  bool converged = false;  ///< chosen: NLopt met its tolerance within the budget (else the best seen)
  double interval = 0.0;   ///< the outgoing interval planned (s)
  double desired = std::numeric_limits<double>::quiet_NaN();  ///< the tempo asked for (s; NaN: none)
  double lo = 0.0, hi = 0.0;  ///< the range it was chosen in (s)
  double cost = 0.0;       ///< the cost of the choice (docs/timing.md)
  double violation = 0.0;  ///< largest constraint value, with the choice's margins (<= 0: within them; see kInfeasible)
  // Of the plan, by the preview (checked) and from the planned segments.
  double joint_speed_ratio = 0.0;  ///< peak |qdot_i| / qdot_max_i
  double joint_accel_ratio = 0.0;  ///< peak |qddot_i| / qddot_max_i (0 without acceleration limits)
  double position_margin = std::numeric_limits<double>::infinity();  ///< min distance to a limit / range
  int speed_joint = -1, margin_joint = -1;
  /// The preview's estimate of its own error on these figures (MotionFigures::accuracy), and
  /// false when it could not refine itself within its tolerance (figures possibly wrong by
  /// more: sim::preview_inaccurate_plans counts these impacts; docs/timing.md).
  double preview_accuracy = 0.0;
  bool preview_accurate = true;
  int accel_joint = -1;    ///< the joint of joint_accel_ratio
  BindingLimit binding = BindingLimit::kNone;  ///< the limit nearest to binding (the one broken when kInfeasible)
  int binding_joint = -1;  ///< its joint (speed_joint, accel_joint or margin_joint; -1 for a paddle limit)
  double paddle_speed = 0.0;         ///< peak paddle speed of the planned segments (m/s)
  double paddle_acceleration = 0.0;  ///< peak paddle acceleration (m/s^2)
  int evaluations = 0;     ///< inner evaluations (impact solve, segments, preview)
  double time_us = 0.0;    ///< wall time of the decision
};

}  // namespace juggler::juggling
