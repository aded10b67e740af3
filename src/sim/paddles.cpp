// Paddle sources of the simulator (see include/juggler/sim/paddles.h).
#include "juggler/sim/paddles.h"

#include <algorithm>
#include <cmath>

#include "juggler/core/validate.h"

namespace juggler::sim {

// ---- kinematic -----------------------------------------------------------------------
void KinematicPaddles::reset(const juggling::Loop& loop, double) { loop_ = &loop; }

PaddleStepStatus KinematicPaddles::advance(const juggling::Loop& loop, double, double, const ball::BallState&, double,
                                           PaddleStats&, std::string&) {
  loop_ = &loop;
  return PaddleStepStatus::kOk;
}

void KinematicPaddles::pose(int k, double t, Vec3& p, Mat3& R) const {
  loop_->reference(k, t, sample_);
  p = sample_.position;
  R = sample_.rotation;
}

void KinematicPaddles::twist(int k, double t, Vec3& v, Vec3& w) const {
  loop_->reference(k, t, sample_);
  v = sample_.linear_velocity;
  w = sample_.angular_velocity;
}

// ---- robot ---------------------------------------------------------------------------
void RobotPaddleOptions::validate() const {
  const Validator v("RobotPaddleOptions");
  v.require(interpolation == JointInterpolation::kLinear || interpolation == JointInterpolation::kCubic,
            "interpolation", static_cast<int>(interpolation), "linear or cubic");
  v.range("reference_lead", reference_lead, 0.0, 1.0, "a value in [0, 1] (fraction of dt)");
}

struct RobotPaddles::Impl {
  std::unique_ptr<robot::Clik> clik;
  std::shared_ptr<const robot::RobotModel> model;
  mutable robot::KinematicsData kin;
  std::array<int, 2> frame{{-1, -1}};
  std::array<std::vector<int>, 2> chain;
  mutable robot::MatX J;
  // The joint motion over the current tick [t0, t0 + dt]: set points q1 = q(t0),
  // q2 = q(t0 + dt) and (cubic) the node velocities qd1, qd2.
  robot::VecX q1, q2, qd1, qd2;
  mutable robot::VecX q_tmp, qdot_tmp;
  double t0 = 0.0, dt = 1e-3;
  mutable planning::MotionSample sample;
  explicit Impl(const robot::RobotModel& m) : kin(m) {}

  void joint_motion(JointInterpolation mode, double t, robot::VecX& q, robot::VecX* qdot) const {
    const double s = std::clamp((t - t0) / dt, 0.0, 1.0);
    if (mode == JointInterpolation::kLinear) {
      q = q1 + s * (q2 - q1);
      if (qdot) *qdot = (q2 - q1) / dt;
      return;
    }
    // C1 cubic Hermite through q1 (t0) and q2 (t0 + dt) with the node velocities qd1, qd2.
    const double s2 = s * s, s3 = s2 * s;
    const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
    q = h00 * q1 + (h10 * dt) * qd1 + h01 * q2 + (h11 * dt) * qd2;
    if (qdot) {
      const double d00 = 6 * s2 - 6 * s, d10 = 3 * s2 - 4 * s + 1, d01 = -d00, d11 = 3 * s2 - 2 * s;
      *qdot = (d00 / dt) * q1 + d10 * qd1 + (d01 / dt) * q2 + d11 * qd2;
    }
  }
};

RobotPaddles::RobotPaddles(std::shared_ptr<const robot::JugglingRobot> robot, const RobotPaddleOptions& options)
    : robot_(std::move(robot)), options_(options) {
  if (!robot_) throw std::invalid_argument("RobotPaddles: no robot given");
  options_.validate();
  impl_ = std::make_unique<Impl>(*robot_->model());
  impl_->model = robot_->model();
  impl_->clik = robot_->make_clik();
  for (int k = 0; k < 2; ++k) {
    impl_->frame[static_cast<std::size_t>(k)] = robot_->paddle_frame(k);
    impl_->chain[static_cast<std::size_t>(k)] = impl_->model->chain_to(robot_->paddle_frame(k));
  }
  impl_->J = robot::MatX::Zero(6, impl_->model->nq());
  for (robot::VecX* v : {&impl_->q1, &impl_->q2, &impl_->qd1, &impl_->qd2, &impl_->q_tmp, &impl_->qdot_tmp})
    *v = robot_->rest_configuration();
}
RobotPaddles::~RobotPaddles() = default;

void RobotPaddles::reset(const juggling::Loop&, double t0) {
  impl_->q1 = robot_->rest_configuration();
  impl_->q2 = impl_->q1;
  impl_->qd1.setZero();
  impl_->qd2.setZero();
  impl_->t0 = t0;
}

PaddleStepStatus RobotPaddles::advance(const juggling::Loop& loop, double t0, double dt, const ball::BallState& ball,
                                       double tracking_bound, PaddleStats& stats, std::string& message) {
  Impl& m = *impl_;
  m.q1 = m.q2;
  m.qd1 = m.qd2;
  m.t0 = t0;
  m.dt = dt;
  // One CLIK step from q = q(t): the pose targets at t, the velocity feed-forward at
  // t + reference_lead * dt (first-order CLIK's joint velocity holds over [t, t + dt]).
  // node: the feed-forward at t itself; the step's joint velocity is then the joint
  // velocity of the motion at t (for the cubic interpolation), not a step of the motion.
  auto step = [&](const robot::VecX& q, double t, robot::VecX& q_next, bool node) {
    std::array<robot::PoseTarget, 2> targets;
    for (int k = 0; k < 2; ++k) {
      loop.reference(k, t, m.sample);
      targets[static_cast<std::size_t>(k)].world_p = m.sample.position;
      targets[static_cast<std::size_t>(k)].world_q = m.sample.orientation;
      loop.reference(k, node ? t : t + options_.reference_lead * dt, m.sample);
      targets[static_cast<std::size_t>(k)].world_v = m.sample.linear_velocity;
      targets[static_cast<std::size_t>(k)].world_w = m.sample.angular_velocity;
    }
    robot::GazeTarget gaze;
    gaze.active = options_.gaze && m.clik->gaze_frame() >= 0;
    gaze.world_p = ball.p;
    gaze.world_v = ball.v;
    return m.clik->step(q, targets, gaze, q_next);
  };
  const robot::ClikResult r = step(m.q1, t0, m.q2, false);
  const int s = static_cast<int>(r.status);
  if (s < 0) {
    message = std::string("CLIK step: ") + robot::to_string(r.status);
    return PaddleStepStatus::kFailed;
  }
  if (s > 0) ++stats.degraded_steps;
  if (s < static_cast<int>(stats.clik_status_counts.size())) ++stats.clik_status_counts[static_cast<std::size_t>(s)];
  if (r.saturated_joints > 0) ++stats.saturated_steps;
  if (r.status == robot::ClikStatus::kVelocityLimited || r.velocity_scale < 1.0) ++stats.limited_steps;
  if (r.max_position_error > tracking_bound) ++stats.tracking_violations;
  stats.min_velocity_scale = std::min(stats.min_velocity_scale, r.velocity_scale);
  stats.max_tracking_error = std::max(stats.max_tracking_error, r.max_position_error);
  if (options_.interpolation == JointInterpolation::kCubic) {
    const robot::ClikResult n = step(m.q2, t0 + dt, m.q_tmp, true);
    if (static_cast<int>(n.status) < 0) {
      message = std::string("CLIK node step: ") + robot::to_string(n.status);
      return PaddleStepStatus::kFailed;
    }
    m.qd2 = m.clik->qdot();
  }
  return PaddleStepStatus::kOk;
}

void RobotPaddles::pose(int k, double t, Vec3& p, Mat3& R) const {
  Impl& m = *impl_;
  m.joint_motion(options_.interpolation, t, m.q_tmp, nullptr);
  robot::forward_kinematics(*m.model, m.kin, m.q_tmp);
  const robot::Iso3& T = m.kin.world_T_frame[static_cast<std::size_t>(m.frame[static_cast<std::size_t>(k)])];
  p = T.translation();
  R = T.linear();
}

void RobotPaddles::twist(int k, double t, Vec3& v, Vec3& w) const {
  Impl& m = *impl_;
  m.joint_motion(options_.interpolation, t, m.q_tmp, &m.qdot_tmp);
  robot::forward_kinematics(*m.model, m.kin, m.q_tmp);
  const std::size_t f = static_cast<std::size_t>(m.frame[static_cast<std::size_t>(k)]);
  m.J.setZero();  // frame_jacobian leaves the columns off the chain untouched
  robot::frame_jacobian(*m.model, m.kin, m.chain[static_cast<std::size_t>(k)], m.kin.world_T_frame[f].translation(),
                        m.J);
  const Eigen::Matrix<double, 6, 1> tw = m.J * m.qdot_tmp;
  v = tw.head<3>();
  w = tw.tail<3>();
}

bool RobotPaddles::joints(double t, Eigen::VectorXd& q) const {
  impl_->joint_motion(options_.interpolation, t, q, nullptr);
  return true;
}

std::vector<std::string> RobotPaddles::joint_names() const {
  std::vector<std::string> names;
  for (const auto& j : impl_->model->joints()) names.push_back(j.name);
  return names;
}

}  // namespace juggler::sim
