// The computed-torque servo of include/juggler/mujoco/servo.h (docs/mujoco.md, "The servo").
#include "juggler/mujoco/servo.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace juggler::mujoco {

JointServo::JointServo(const Model& model, const JointMap& map, const robot::RobotModel& robot, const ServoGains& gains)
    : model_(&model), map_(map), gains_(gains) {
  if (!(std::isfinite(gains.kp) && gains.kp > 0.0 && std::isfinite(gains.kd) && gains.kd >= 0.0))
    throw std::invalid_argument("mujoco::JointServo: gains must be finite, kp > 0 and kd >= 0");
  if (static_cast<int>(map.qpos.size()) != robot.nq())
    throw std::invalid_argument("mujoco::JointServo: the joint map is not of this robot");
  const mjModel* m = model.model();
  accel_ = Eigen::VectorXd::Zero(m->nv);
  force_ = Eigen::VectorXd::Zero(m->nv);
  limit_ = Eigen::VectorXd::Constant(robot.nq(), std::numeric_limits<double>::infinity());
  for (int i = 0; i < robot.nq(); ++i) {
    const auto& j = robot.joints()[static_cast<std::size_t>(i)];
    mimic_of_.push_back(j.mimic_of);
    mimic_multiplier_.push_back(j.mimic_multiplier);
    const int a = map.actuator[static_cast<std::size_t>(i)];
    if (a >= 0 && m->actuator_ctrllimited[a]) limit_[i] = m->actuator_ctrlrange[2 * a + 1];
  }
}

void JointServo::read(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qd) const {
  const mjData* d = model_->data();
  for (std::size_t i = 0; i < map_.qpos.size(); ++i) {
    q[static_cast<Eigen::Index>(i)] = d->qpos[map_.qpos[i]];
    qd[static_cast<Eigen::Index>(i)] = d->qvel[map_.dof[i]];
  }
}

ServoStep JointServo::update(const Eigen::Ref<const Eigen::VectorXd>& q_cmd, const Eigen::Ref<const Eigen::VectorXd>& qd_cmd,
                             const Eigen::Ref<const Eigen::VectorXd>& qdd_cmd) {
  const mjModel* m = model_->model();
  mjData* d = model_->data();
  ServoStep out;
  const std::size_t n = map_.qpos.size();
  accel_.setZero();
  for (std::size_t i = 0; i < n; ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    if (mimic_of_[i] >= 0) continue;
    const double e = q_cmd[k] - d->qpos[map_.qpos[i]];
    out.max_error = std::max(out.max_error, std::abs(e));
    accel_[map_.dof[i]] = qdd_cmd[k] + gains_.kp * e + gains_.kd * (qd_cmd[k] - d->qvel[map_.dof[i]]);
  }
  for (std::size_t i = 0; i < n; ++i)  // a mimic joint accelerates with its master
    if (mimic_of_[i] >= 0)
      accel_[map_.dof[i]] = mimic_multiplier_[i] * accel_[map_.dof[static_cast<std::size_t>(mimic_of_[i])]];
  mj_mulM(m, d, force_.data(), accel_.data());
  for (std::size_t i = 0; i < n; ++i) {
    const int a = map_.actuator[i];
    if (a < 0) continue;
    const int v = map_.dof[i];
    double tau = force_[v] + d->qfrc_bias[v] - d->qfrc_passive[v];
    const double lim = limit_[static_cast<Eigen::Index>(i)];
    if (std::abs(tau) > lim) {
      tau = std::clamp(tau, -lim, lim);
      ++out.saturated;
    }
    d->ctrl[a] = tau;
  }
  return out;
}

}  // namespace juggler::mujoco
