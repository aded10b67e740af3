#pragma once
// The paddles of the simulated world (docs/runtime.md, "The simulator is a plant"): what
// the robot really does with the executive's commands, and the answers the simulator's
// contact detection needs inside a tick (the paddle poses and velocities at any t).
//
//  - KinematicPaddles: the paddles are the executive's commanded references (only the
//    numerics stand between plan and outcome);
//  - RobotPaddles (the paper's setting): the robot as a joint-state integrator driven by
//    the executive's joint commands (q, qdot at each tick's end): between ticks q(t) is
//    linear (constant joint velocity) or the C1 cubic Hermite through the commanded set
//    points and velocities; the paddle poses are the forward kinematics of q(t).
// A world's actuation delay (World::paddle_delay) makes the motion lag the commands.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include <juggler/ball/state.h>
#include <juggler/core/types.h>
#include <juggler/juggling/loop.h>
#include <juggler/robot/juggling_robot.h>
#include <juggler/runtime/executive.h>

namespace juggler::sim {

using JointInterpolation = runtime::JointInterpolation;
using runtime::to_string;

/// How the executive follows the references on a robot (runtime::ExecutiveOptions) and
/// how the simulated robot moves between ticks: the scenario's `robot_paddles:`.
struct RobotPaddleOptions {
  JointInterpolation interpolation = JointInterpolation::kCubic;
  double reference_lead = 0.5;  ///< references sampled at t + lead * dt, lead in [0, 1]
  bool gaze = true;             ///< the gaze task looks at the ball estimate (when the robot has a gaze frame)
  void validate() const;
};

class PaddleSource {
 public:
  virtual ~PaddleSource() = default;
  /// Start of a run at t0 with both paddles at rest; the paddles follow `executive`, late
  /// by `delay` (s, >= 0).
  virtual void reset(const runtime::Executive& executive, double t0, double delay) = 0;
  /// The executive's command for the tick [t0, t0 + dt] (robot sources; no allocation).
  virtual void apply(const runtime::JointCommand& command, double t0, double dt) {
    (void)command, (void)t0, (void)dt;
  }
  /// The robot's joint sensors at t: false when the source has no joints.
  virtual bool measure(double t, runtime::JointState& out) const {
    (void)t, (void)out;
    return false;
  }
  /// The paddle frame k (surface centre p, R with z = normal) at t in the tick.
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
  /// The robot the executive runs CLIK on (null: kinematic paddles).
  virtual std::shared_ptr<const robot::JugglingRobot> robot_ptr() const { return nullptr; }
  /// The executive's following options this source asks for (robot sources).
  virtual void configure(runtime::ExecutiveOptions& options) const { (void)options; }
};

/// The paddles are the commanded references.
class KinematicPaddles final : public PaddleSource {
 public:
  void reset(const runtime::Executive& executive, double t0, double delay) override;
  void pose(int k, double t, Vec3& p, Mat3& R) const override;
  void twist(int k, double t, Vec3& v, Vec3& w) const override;
  const char* name() const override { return "kinematic"; }

 private:
  const runtime::Executive* executive_ = nullptr;
  double delay_ = 0.0;
  mutable planning::MotionSample sample_;
};

/// The robot: joints that follow the executive's commands; the paddles are their forward kinematics.
class RobotPaddles final : public PaddleSource {
 public:
  RobotPaddles(std::shared_ptr<const robot::JugglingRobot> robot, const RobotPaddleOptions& options);
  ~RobotPaddles() override;
  void reset(const runtime::Executive& executive, double t0, double delay) override;
  void apply(const runtime::JointCommand& command, double t0, double dt) override;
  bool measure(double t, runtime::JointState& out) const override;
  void pose(int k, double t, Vec3& p, Mat3& R) const override;
  void twist(int k, double t, Vec3& v, Vec3& w) const override;
  bool joints(double t, Eigen::VectorXd& q) const override;
  std::vector<std::string> joint_names() const override;
  const char* name() const override { return "robot"; }
  std::shared_ptr<const robot::JugglingRobot> robot_ptr() const override { return robot_; }
  void configure(runtime::ExecutiveOptions& options) const override;
  const robot::JugglingRobot& robot() const { return *robot_; }

 private:
  struct Impl;
  std::shared_ptr<const robot::JugglingRobot> robot_;
  RobotPaddleOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace juggler::sim
