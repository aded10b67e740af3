#pragma once
// Where the paddles really are in the simulated world: a paddle source follows the
// loop's references, one tick at a time, and answers the simulator's questions about the
// paddle poses and velocities inside the current tick (contact detection, reset map).
//
//  - KinematicPaddles: the paddles follow the references exactly (only the numerics stand
//    between plan and outcome);
//  - RobotPaddles (the paper's setting): CLIK (robot::Clik, 1 kHz) tracks the two
//    references, with the gaze on the ball; the paddle poses are the forward kinematics
//    of the joint motion q(t). Between ticks q(t) is linear (constant joint velocity
//    over each tick, the raw first-order integration) or the C1 cubic Hermite through
//    the CLIK set points with the node velocities CLIK gives for the velocity
//    feed-forward at the node itself (default: a smooth servo motion).
//    Each CLIK step from q(t) takes the pose targets at t and the velocity feed-forward
//    at t + reference_lead * dt (default 0.5: the half-step lead of first-order CLIK,
//    robot/clik.h).
// The simulator hands them the loop's references as the world's paddle_delay makes them
// late.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include <juggler/ball/state.h>
#include <juggler/core/types.h>
#include <juggler/juggling/loop.h>
#include <juggler/robot/clik.h>
#include <juggler/robot/juggling_robot.h>

namespace juggler::sim {

/// What the paddle source measured over a run (robot: CLIK statistics).
struct PaddleStats {
  /// CLIK steps per status 0..4 (ok, velocity limited, joint limit slowed, near singular,
  /// secondary limited).
  std::array<long, 5> clik_status_counts{};
  long saturated_steps = 0;         ///< CLIK steps with joints saturated at a bound (ClikResult::saturated_joints > 0)
  long degraded_steps = 0;          ///< CLIK statuses > 0
  long limited_steps = 0;           ///< steps whose primary task was slowed by velocity limits
  long tracking_violations = 0;     ///< steps whose position error exceeded the envelope's bound
  double max_tracking_error = 0.0;  ///< m: largest CLIK position error at the step inputs
  double min_velocity_scale = 1.0;  ///< smallest primary-task velocity scale
};

/// Outcome of PaddleSource::advance (status pattern, core/status.h).
enum class PaddleStepStatus : int {
  kOk = 0,
  kFailed = -1,  ///< the paddles could not follow (a CLIK step failed); the message says why
};
JUGGLER_STATUS_NAMES(PaddleStepStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kFailed, "failed: the paddles could not follow their references"));

class PaddleSource {
 public:
  virtual ~PaddleSource() = default;
  /// Start of a run at time t0 with both paddles at rest (the loop has been started).
  virtual void reset(const juggling::Loop& loop, double t0) = 0;
  /// Moves the paddles over the tick [t0, t0 + dt] towards the loop's references, the
  /// gaze on `ball`. A tracking error above `tracking_bound` (m) counts in stats.
  /// On failure `message` says why.
  virtual PaddleStepStatus advance(const juggling::Loop& loop, double t0, double dt, const ball::BallState& ball,
                                   double tracking_bound, PaddleStats& stats, std::string& message) = 0;
  /// The commanded paddle frame k (surface centre p, R with z = normal) at t in the tick.
  virtual void pose(int k, double t, Vec3& p, Mat3& R) const = 0;
  /// Its twist at t: linear velocity of the frame origin and angular velocity (world).
  virtual void twist(int k, double t, Vec3& v, Vec3& w) const = 0;
  /// Joint positions at t (robot sources); false when there are none.
  virtual bool joints(double t, Eigen::VectorXd& q) const {
    (void)t;
    (void)q;
    return false;
  }
  virtual std::vector<std::string> joint_names() const { return {}; }
  virtual const char* name() const = 0;
};

/// The paddles are the references.
class KinematicPaddles final : public PaddleSource {
 public:
  void reset(const juggling::Loop& loop, double t0) override;
  PaddleStepStatus advance(const juggling::Loop& loop, double t0, double dt, const ball::BallState& ball,
                           double tracking_bound, PaddleStats& stats, std::string& message) override;
  void pose(int k, double t, Vec3& p, Mat3& R) const override;
  void twist(int k, double t, Vec3& v, Vec3& w) const override;
  const char* name() const override { return "kinematic"; }

 private:
  const juggling::Loop* loop_ = nullptr;
  mutable planning::MotionSample sample_;
};

enum class JointInterpolation : int { kLinear = 0, kCubic = 1 };
inline const char* to_string(JointInterpolation m) { return m == JointInterpolation::kCubic ? "cubic" : "linear"; }

struct RobotPaddleOptions {
  JointInterpolation interpolation = JointInterpolation::kCubic;
  double reference_lead = 0.5;  ///< references sampled at t + lead * dt, lead in [0, 1]
  bool gaze = true;             ///< the gaze task looks at the ball (when the robot has a gaze frame)
  void validate() const;
};

/// CLIK on a JugglingRobot: the paddle poses are the forward kinematics of q(t).
class RobotPaddles final : public PaddleSource {
 public:
  RobotPaddles(std::shared_ptr<const robot::JugglingRobot> robot, const RobotPaddleOptions& options);
  ~RobotPaddles() override;
  void reset(const juggling::Loop& loop, double t0) override;
  PaddleStepStatus advance(const juggling::Loop& loop, double t0, double dt, const ball::BallState& ball,
                           double tracking_bound, PaddleStats& stats, std::string& message) override;
  void pose(int k, double t, Vec3& p, Mat3& R) const override;
  void twist(int k, double t, Vec3& v, Vec3& w) const override;
  bool joints(double t, Eigen::VectorXd& q) const override;
  std::vector<std::string> joint_names() const override;
  const char* name() const override { return "robot"; }
  const robot::JugglingRobot& robot() const { return *robot_; }

 private:
  struct Impl;
  std::shared_ptr<const robot::JugglingRobot> robot_;
  RobotPaddleOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace juggler::sim
