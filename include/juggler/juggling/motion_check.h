#pragma once
// What the follower of the paddle references can do with a planned motion, before the
// motion is committed (docs/timing.md, "The feasibility preview"): the interface the
// juggling loop's interval choice asks, implemented on a robot model by
// robot::FeasibilityPreview (a coarse preview of the joint trajectory through the
// Jacobian). It knows nothing of the robot: the figures are relative to the limits the
// implementation holds.
//
//   check.begin(t_now, right_traj, left_traj);           // the follower's state at t_now
//   check.check(right_candidate, left_candidate, windows, 2, figures);   // per candidate
//   check.commit();                                      // the last candidate is the plan
//
// begin(), check() and commit() neither allocate nor throw. It lives with the loop that asks
// it (juggling/), and speaks of joints only through the figures; robot/ implements it.
#include <limits>
#include <type_traits>

#include <juggler/core/status.h>
#include <juggler/planning/paddle_trajectory.h>

namespace juggler::juggling {

enum class MotionCheckStatus : int {
  kOk = 0,
  kNotReached = 1,     ///< the preview could not reach a pose within its tolerance (figures still computed)
  kInvalidInput = -1,  ///< an unplanned trajectory, a non-finite sample, an empty or bad window
  kFailed = -2,        ///< a numerical failure (factorisation, non-finite joint values)
};
JUGGLER_STATUS_NAMES(MotionCheckStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kNotReached, "not reached: a pose of the motion is beyond the preview's tolerance"),
    JUGGLER_STATUS_ROW(kInvalidInput, "invalid input: unplanned trajectory, non-finite sample or bad window"),
    JUGGLER_STATUS_ROW(kFailed, "failed: numerical failure in the preview"));

/// A time window of the motion [t0, t1] (absolute time, s).
struct MotionWindow {
  double t0 = 0.0, t1 = 0.0;
};

/// What a motion asks of its follower, relative to the follower's limits.
struct MotionFigures {
  double joint_speed_ratio = 0.0;   ///< max over joints and samples of |qdot_i| / qdot_max_i
  int speed_joint = -1;             ///< the joint of that maximum
  double joint_accel_ratio = 0.0;   ///< max |qddot_i| / qddot_max_i (0 without acceleration limits)
  int accel_joint = -1;
  /// min over joints and samples of the distance to the nearer position limit, as a
  /// fraction of the joint's range (0.5 at mid-range, 0 at a limit, < 0 beyond it)
  double position_margin = std::numeric_limits<double>::infinity();
  int margin_joint = -1;
  double pose_error = 0.0;          ///< largest pose error of the preview's inverse kinematics (m + rad)
  int samples = 0;                  ///< samples taken (refinements included)
  int saturated_samples = 0;        ///< samples where the follower ran a joint at a bound (the figures are its bounded motion's)
  /// The implementation's own estimate of its figures' error (speed ratio, fraction of range).
  double accuracy = 0.0;
  /// False when that estimate stays above the implementation's tolerance however it refines
  /// its steps: the figures may be wrong by more than the tolerance (a run counts these plans).
  bool accurate = true;
};

class MotionCheck {
 public:
  virtual ~MotionCheck() = default;
  /// The follower's state at time t, where the two references (right, left) are at t.
  virtual MotionCheckStatus begin(double t, const planning::PaddleTrajectory& right, const planning::PaddleTrajectory& left) = 0;
  /// The figures of the motion (right, left) over `count` windows, from the state of
  /// begin(); the windows follow each other in time.
  virtual MotionCheckStatus check(const planning::PaddleTrajectory& right, const planning::PaddleTrajectory& left,
                                  const MotionWindow* windows, int count, MotionFigures& out) = 0;
  /// The motion of the last check() is the one committed: its state at the end of its
  /// first window starts the next begin().
  virtual void commit() = 0;
  /// Joint names, for messages (index as in MotionFigures).
  virtual const char* joint_name(int i) const = 0;
};

}  // namespace juggler::juggling
