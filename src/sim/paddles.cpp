// The paddles of the simulated world (see include/juggler/sim/paddles.h).
#include "juggler/sim/paddles.h"

#include <algorithm>
#include <cmath>

#include "juggler/core/validate.h"

namespace juggler::sim {

// ---- kinematic -----------------------------------------------------------------------
void KinematicPaddles::reset(const runtime::Executive& executive, double, double delay) {
  executive_ = &executive;
  delay_ = delay;
}

void KinematicPaddles::pose(int k, double t, Vec3& p, Mat3& R) const {
  executive_->command_reference(k, t - delay_, sample_);
  p = sample_.position;
  R = sample_.rotation;
}

void KinematicPaddles::twist(int k, double t, Vec3& v, Vec3& w) const {
  executive_->command_reference(k, t - delay_, sample_);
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
  /// The joint motion over one tick [t0, t0 + dt]: from (q1, qd1) to the command (q2, qd2).
  struct Segment {
    double t0 = 0.0, dt = 1e-3;
    robot::VecX q1, qd1, q2, qd2;
  };
  std::shared_ptr<const robot::RobotModel> model;
  mutable robot::KinematicsData kin;
  std::array<int, 2> frame{{-1, -1}};
  std::array<std::vector<int>, 2> chain;
  mutable robot::MatX J;
  robot::VecX q0;                 // before the first command: at rest
  std::vector<Segment> ring;      // the newest at head; enough for the delay
  std::size_t head = 0, count = 0;
  double delay = 0.0;
  mutable robot::VecX q_tmp, qdot_tmp;
  explicit Impl(const robot::RobotModel& m) : kin(m) {}

  /// The segment the motion is in at t (after the delay); null before the first command.
  const Segment* at(double t) const {
    const double tau = t - delay;
    for (std::size_t i = 0; i < count; ++i) {
      const Segment& s = ring[(head + ring.size() - i) % ring.size()];
      if (s.t0 <= tau || i + 1 == count) return s.t0 <= tau ? &s : nullptr;
    }
    return nullptr;
  }
  void joint_motion(JointInterpolation mode, double t, robot::VecX& q, robot::VecX* qdot) const {
    const Segment* seg = at(t);
    if (!seg) {
      q = q0;
      if (qdot) qdot->setZero();
      return;
    }
    const double s = std::clamp((t - delay - seg->t0) / seg->dt, 0.0, 1.0), dt = seg->dt;
    if (mode == JointInterpolation::kLinear) {
      q = seg->q1 + s * (seg->q2 - seg->q1);
      if (qdot) *qdot = (seg->q2 - seg->q1) / dt;
      return;
    }
    // C1 cubic Hermite through q1 (t0) and q2 (t0 + dt) with the node velocities qd1, qd2.
    const double s2 = s * s, s3 = s2 * s;
    const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
    q = h00 * seg->q1 + (h10 * dt) * seg->qd1 + h01 * seg->q2 + (h11 * dt) * seg->qd2;
    if (qdot) {
      const double d00 = 6 * s2 - 6 * s, d10 = 3 * s2 - 4 * s + 1, d01 = -d00, d11 = 3 * s2 - 2 * s;
      *qdot = (d00 / dt) * seg->q1 + d10 * seg->qd1 + (d01 / dt) * seg->q2 + d11 * seg->qd2;
    }
  }
};

RobotPaddles::RobotPaddles(std::shared_ptr<const robot::JugglingRobot> robot, const RobotPaddleOptions& options)
    : robot_(std::move(robot)), options_(options) {
  if (!robot_) throw std::invalid_argument("RobotPaddles: no robot given");
  options_.validate();
  impl_ = std::make_unique<Impl>(*robot_->model());
  impl_->model = robot_->model();
  for (int k = 0; k < 2; ++k) {
    impl_->frame[static_cast<std::size_t>(k)] = robot_->paddle_frame(k);
    impl_->chain[static_cast<std::size_t>(k)] = impl_->model->chain_to(robot_->paddle_frame(k));
  }
  impl_->J = robot::MatX::Zero(6, impl_->model->nq());
  impl_->q0 = robot_->rest_configuration();
  impl_->q_tmp = impl_->qdot_tmp = impl_->q0;
}
RobotPaddles::~RobotPaddles() = default;

void RobotPaddles::configure(runtime::ExecutiveOptions& o) const {
  o.interpolation = options_.interpolation;
  o.reference_lead = options_.reference_lead;
  o.gaze = options_.gaze;
}

void RobotPaddles::reset(const runtime::Executive& executive, double t0, double delay) {
  Impl& m = *impl_;
  (void)t0;
  m.q0 = robot_->rest_configuration();
  m.delay = delay;
  const double dt = executive.options().dt;
  const std::size_t n = static_cast<std::size_t>(std::ceil(delay / dt)) + 3;
  if (m.ring.size() != n) {
    m.ring.assign(n, Impl::Segment());
    for (auto& s : m.ring) s.q1 = s.qd1 = s.q2 = s.qd2 = m.q0;
  }
  m.head = 0;
  m.count = 0;
}

void RobotPaddles::apply(const runtime::JointCommand& c, double t0, double dt) {
  Impl& m = *impl_;
  const Impl::Segment* prev = m.count > 0 ? &m.ring[m.head] : nullptr;
  const std::size_t next = m.count > 0 ? (m.head + 1) % m.ring.size() : 0;
  Impl::Segment& s = m.ring[next];
  if (prev) {
    s.q1 = prev->q2;
    s.qd1 = prev->qd2;
  } else {
    s.q1 = m.q0;
    s.qd1.setZero();
  }
  s.q2 = c.q;
  s.qd2 = c.qd;
  s.t0 = t0;
  s.dt = dt;
  m.head = next;
  m.count = std::min(m.count + 1, m.ring.size());
}

bool RobotPaddles::measure(double t, runtime::JointState& out) const {
  impl_->joint_motion(options_.interpolation, t, out.q, &out.qd);
  return true;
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
