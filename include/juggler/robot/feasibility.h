#pragma once
// The feasibility preview (docs/timing.md): before a plan is committed, a preview of the
// joint trajectory that would follow the two paddle references, a few samples per window:
// corrections through the Jacobian within the CLIK's per-step bounds, the joint velocity as
// the robot's CLIK gives it (its saturation and scaling where a bound is near), cubic Hermite
// extremes between samples, steps halved where they miss the accuracy. Held against the
// robot's limits: joint position and velocity limits from the URDF, acceleration limits given
// by the user (a URDF has none), any of them overridden (LimitOverrides). A full 1 kHz CLIK
// run of a candidate would cost ~4 ms; the preview of two windows of 4 samples ~34-40 us of
// CPU time on the case-study robot and Baxter (bench_timing, preview_bench). Its accuracy
// against the CLIK run is in docs/timing.md (tests/test_timing.cpp).
//
//   robot::FeasibilityPreview preview(robot, robot::JointLimits::of(*robot->model()));
//   preview.begin(t_now, right_traj, left_traj);       // the robot's state at t_now
//   preview.check(right_candidate, left_candidate, windows, 2, figures);
//   if (figures.joint_speed_ratio > 1.0) ...           // the robot could not follow
//
// The preview follows the weights of the robot's CLIK (locked joints never move) and its
// null-space motion towards mid-range (docs/model.md section 6), but not its gaze task
// (which moves only joints the paddles do not need, on the robots shipped). The joint
// state at a begin() starts from the committed state of the previous check (commit()),
// or from the robot's rest configuration, and is converged to the references there.
// begin(), check() and commit() neither allocate nor throw.
#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>

#include "juggler/juggling/motion_check.h"
#include "juggler/robot/juggling_robot.h"
#include "juggler/robot/robot_model.h"

namespace juggler::robot {

/// The limits a plan is held to, per joint in q order (inf: none).
struct JointLimits {
  VecX lower, upper;   ///< position limits (rad or m)
  VecX velocity;       ///< |qdot| limits (rad/s or m/s)
  VecX acceleration;   ///< |qddot| limits (rad/s^2 or m/s^2); a URDF gives none
  /// The model's (the URDF's) position and velocity limits, no acceleration limits.
  static JointLimits of(const RobotModel& model);
};

/// A user's changes to the URDF's limits (a scenario's `limits:` block). Names are joint
/// names of the assembled robot (with their part prefixes).
struct LimitOverrides {
  double velocity_fraction = 1.0;  ///< every URDF velocity limit times this, in (0, 10]
  std::vector<std::pair<std::string, double>> velocity;                         ///< joint: rad/s (> 0)
  std::vector<std::pair<std::string, std::pair<double, double>>> position;      ///< joint: [lower, upper]
  double acceleration = 0.0;       ///< every joint's |qddot| limit (rad/s^2); 0: none
  std::vector<std::pair<std::string, double>> joint_acceleration;               ///< joint: rad/s^2 (> 0)
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
  /// The model's limits with these changes; throws std::invalid_argument naming an unknown joint.
  JointLimits apply(const RobotModel& model) const;
};

struct FeasibilityOptions {
  int samples = 4;              ///< samples per window, in [1, 64]
  /// Corrections per sample, in [1, 10]: a sample stops correcting once its pose error is
  /// within converge_tolerance.
  int iterations = 1;
  int anchor_iterations = 30;   ///< corrections of begin() to reach the references, in [1, 1000]
  double anchor_tolerance = 1e-7;  ///< pose error begin() stops at (m + rad), > 0
  /// A sample whose pose error exceeds this is not reached (kNotReached): the robot cannot
  /// take that pose, or the preview's steps are too coarse for the motion (m + rad), > 0.
  double reach_tolerance = 0.02;
  double damping = 1e-3;        ///< lambda of the corrections' damped least squares, >= 0
  /// The figures' tolerance (speed ratio; fraction of the range), in (0, 1]: a step between
  /// samples is halved while its corrections leave a pose error above converge_tolerance, or
  /// while the interpolation between its ends moves a figure by more than half of it.
  double accuracy = 0.05;
  int max_refinements = 4;      ///< halvings of one step, in [0, 10]
  /// A step whose last correction started from a pose error above this is halved (m + rad), > 0.
  double converge_tolerance = 5e-2;
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

class FeasibilityPreview final : public juggling::MotionCheck {
 public:
  /// Setup: the robot's model, paddle frames, CLIK joint weights and rest configuration.
  /// Throws std::invalid_argument for bad options or limits of the wrong size.
  FeasibilityPreview(std::shared_ptr<const JugglingRobot> robot, const JointLimits& limits,
                     const FeasibilityOptions& options = FeasibilityOptions());
  ~FeasibilityPreview() override;

  juggling::MotionCheckStatus begin(double t, const planning::PaddleTrajectory& right,
                                    const planning::PaddleTrajectory& left) override;
  juggling::MotionCheckStatus check(const planning::PaddleTrajectory& right, const planning::PaddleTrajectory& left,
                                    const juggling::MotionWindow* windows, int count,
                                    juggling::MotionFigures& out) override;
  void commit() override;
  const char* joint_name(int i) const override;

  /// The robot's measured configuration at the next begin() (a real robot's q): begin()
  /// then starts from it.
  void set_configuration(const Eigen::Ref<const VecX>& q);
  /// The configuration begin() reached (the state the checks start from).
  const VecX& configuration() const { return q_anchor_; }
  const JointLimits& limits() const { return limits_; }
  const FeasibilityOptions& options() const { return options_; }
  const RobotModel& model() const { return *model_; }

 private:
  bool targets_at(const planning::PaddleTrajectory& right, const planning::PaddleTrajectory& left, double t);
  // One damped-least-squares correction at q_ towards the targets, within the CLIK's
  // bounds over a step of h from qa_ (h = 0: unbounded). Returns the pose error before the
  // correction, or a negative value on failure.
  double correct(double h);
  // The CLIK's joint velocity at q_ for the targets' twist (its weights, null-space motion,
  // limit slow-down, saturation and scaling: robot/clik.h), into qdot_. Returns the pose
  // error at q_, or a negative value on failure; `saturated`: a joint ran at a bound.
  double velocity(bool& saturated);
  // The unbounded velocity of correct() is the CLIK's: no joint beyond its velocity bound
  // or inside a limit's slow-down zone.
  bool fast_velocity_holds() const;
  // The figures of the step from (qa_, va_) at t - h to (q_, qdot_) at t, the joints
  // interpolated by cubic Hermite; returns the largest change the interpolation made to a
  // figure (the samples' own error, to first order).
  double add_step(double h, juggling::MotionFigures& out);

  std::shared_ptr<const JugglingRobot> robot_;
  std::shared_ptr<const RobotModel> model_;
  JointLimits limits_;
  FeasibilityOptions options_;
  std::array<int, 2> frames_{{-1, -1}};
  std::array<std::vector<int>, 2> chains_;
  std::unique_ptr<Clik> clik_;  // the robot's CLIK without feedback (the velocity solve)
  std::array<PoseTarget, 2> targets_;
  VecX s_, sc_;  // square roots of the CLIK joint weights; of this step's corrections
  VecX vmax_, lower_, upper_;  // the CLIK's bounds
  VecX mid_, inv_range_, u0_, qfast_;  // the CLIK's mid-range gradient (null_space_gain k0)
  double k0_ = 0.0, buffer_ = 0.0;
  Eigen::Matrix<double, 12, 1> z_, tw_;
  KinematicsData kin_;
  MatX J_, Jw_, A_;
  Eigen::LLT<MatX> llt_;
  Eigen::Matrix<double, 12, 1> e_, y_;
  std::array<planning::MotionSample, 2> ref_;
  VecX q_, qdot_, qdot_prev_, qa_, va_, q_step_, accel_, q_anchor_, qdot_anchor_, q_end_, qdot_end_, q_commit_, qdot_commit_;
  double t_anchor_ = 0.0;
  bool have_end_ = false, have_commit_ = false;
};

}  // namespace juggler::robot
