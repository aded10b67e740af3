#pragma once
// A joint-space servo for the generated model (docs/mujoco.md, "The servo"): computed
// torque with PD feedback,
//
//   tau = M(q) (qdd_cmd + kp (q_cmd - q) + kd (qd_cmd - qd)) + c(q, qd) - f_passive(q, qd),
//
// M from MuJoCo's mass matrix (mj_mulM, no dense matrix), c = qfrc_bias (gravity,
// Coriolis and centrifugal forces), f_passive = qfrc_passive (the URDF's joint damping),
// each joint's torque clipped to its effort limit (the motor's ctrlrange). The servo writes
// the motors' controls; a plant holds them for its control period (zero-order hold, the
// physics running at a finer timestep). Call update() after mj_step1 (or mj_forward) of
// the current state: it reads qM, qfrc_bias and qfrc_passive. Mimic joints follow their
// equality constraint and have no motor. No allocation after construction.
#include <Eigen/Core>

#include <juggler/mujoco/model.h>
#include <juggler/robot/robot_model.h>

namespace juggler::mujoco {

struct ServoGains {
  double kp = 3600.0;  ///< 1/s^2 (natural frequency 60 rad/s), > 0
  double kd = 120.0;   ///< 1/s (critically damped with kp), >= 0
};

struct ServoStep {
  int saturated = 0;             ///< joints whose torque was clipped this update
  double max_error = 0.0;        ///< max |q_cmd - q| over the joints (rad or m)
};

class JointServo {
 public:
  /// Throws std::invalid_argument on bad gains or a map of another size than the robot.
  JointServo(const Model& model, const JointMap& map, const robot::RobotModel& robot, const ServoGains& gains = {});
  /// Commands (library joint order, nq entries each); writes the motors' controls.
  ServoStep update(const Eigen::Ref<const Eigen::VectorXd>& q_cmd, const Eigen::Ref<const Eigen::VectorXd>& qd_cmd,
                   const Eigen::Ref<const Eigen::VectorXd>& qdd_cmd);
  /// The joint vector and its rate in library order, read from the model's data.
  void read(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qd) const;

 private:
  const Model* model_;
  JointMap map_;
  std::vector<int> mimic_of_;
  std::vector<double> mimic_multiplier_;
  ServoGains gains_;
  Eigen::VectorXd accel_, force_, limit_;
};

}  // namespace juggler::mujoco
