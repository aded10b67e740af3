// The feasibility preview (see include/juggler/robot/feasibility.h, docs/timing.md).
#include "juggler/robot/feasibility.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "juggler/core/validate.h"

namespace juggler::robot {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

JointLimits JointLimits::of(const RobotModel& model) {
  JointLimits l;
  l.lower = model.lower_limits();
  l.upper = model.upper_limits();
  l.velocity = model.velocity_limits();
  l.acceleration = VecX::Constant(model.nq(), kInf);
  return l;
}

void LimitOverrides::validate() const {
  const Validator v("LimitOverrides");
  v.require(std::isfinite(velocity_fraction) && velocity_fraction > 0.0 && velocity_fraction <= 10.0,
            "velocity_fraction", velocity_fraction, "a factor in (0, 10] of the URDF velocity limits");
  for (const auto& p : velocity)
    v.require(std::isfinite(p.second) && p.second > 0.0, ("velocity['" + p.first + "']").c_str(), p.second,
              "a velocity limit > 0 (rad/s or m/s)");
  for (const auto& p : position)
    v.require(std::isfinite(p.second.first) && std::isfinite(p.second.second) && p.second.first < p.second.second,
              ("position['" + p.first + "']").c_str(), p.second.first,
              "finite limits [lower, upper] with lower < upper");
  v.require(std::isfinite(acceleration) && acceleration >= 0.0, "acceleration", acceleration,
            "an acceleration limit >= 0 rad/s^2 (0: none)");
  for (const auto& p : joint_acceleration)
    v.require(std::isfinite(p.second) && p.second > 0.0, ("joint_acceleration['" + p.first + "']").c_str(), p.second,
              "an acceleration limit > 0 (rad/s^2 or m/s^2)");
}

JointLimits LimitOverrides::apply(const RobotModel& model) const {
  validate();
  JointLimits l = JointLimits::of(model);
  l.velocity *= velocity_fraction;
  auto joint = [&](const std::string& name, const char* what) {
    const int i = model.joint_index(name);
    if (i < 0) throw std::invalid_argument(std::string("LimitOverrides.") + what + ": no joint '" + name + "' in the robot");
    return i;
  };
  for (const auto& p : velocity) l.velocity[joint(p.first, "velocity")] = p.second;
  for (const auto& p : position) {
    const int i = joint(p.first, "position");
    l.lower[i] = p.second.first;
    l.upper[i] = p.second.second;
  }
  if (acceleration > 0.0) l.acceleration.setConstant(acceleration);
  for (const auto& p : joint_acceleration) l.acceleration[joint(p.first, "joint_acceleration")] = p.second;
  return l;
}

void FeasibilityOptions::validate() const {
  const Validator v("FeasibilityOptions");
  v.require(samples >= 1 && samples <= 64, "samples", samples, "an integer in [1, 64] (samples per window)");
  v.require(iterations >= 1 && iterations <= 10, "iterations", iterations, "an integer in [1, 10]");
  v.require(anchor_iterations >= 1 && anchor_iterations <= 1000, "anchor_iterations", anchor_iterations,
            "an integer in [1, 1000]");
  v.positive("anchor_tolerance", anchor_tolerance, "a tolerance > 0 (m + rad)");
  v.positive("reach_tolerance", reach_tolerance, "a tolerance > 0 (m + rad)");
  v.non_negative("damping", damping, "a damping >= 0");
}

FeasibilityPreview::FeasibilityPreview(std::shared_ptr<const JugglingRobot> robot, const JointLimits& limits,
                                       const FeasibilityOptions& options)
    : robot_(std::move(robot)),
      model_(robot_ ? robot_->model() : throw std::invalid_argument("FeasibilityPreview: no robot given")),
      limits_(limits), options_(options), kin_(*model_) {
  options_.validate();
  const int n = model_->nq();
  const Validator v("FeasibilityPreview");
  for (const VecX* x : {&limits_.lower, &limits_.upper, &limits_.velocity, &limits_.acceleration})
    if (x->size() != n) v.fail("limits", "each limit vector needs one entry per joint (" + std::to_string(n) + ")");
  for (int i = 0; i < n; ++i)
    if (!(limits_.lower[i] <= limits_.upper[i]) || !(limits_.velocity[i] > 0.0) || !(limits_.acceleration[i] > 0.0))
      v.fail("limits", "joint '" + model_->joints()[static_cast<std::size_t>(i)].name +
                           "': expected lower <= upper and velocity, acceleration limits > 0 (inf: none)");
  for (int k = 0; k < 2; ++k) {
    frames_[static_cast<std::size_t>(k)] = robot_->paddle_frame(k);
    chains_[static_cast<std::size_t>(k)] = model_->chain_to(robot_->paddle_frame(k));
  }
  s_ = robot_->make_clik()->weights().cwiseSqrt();
  k0_ = robot_->clik_options().null_space_gain;
  mid_ = VecX::Zero(n);
  inv_range_ = VecX::Zero(n);
  u0_ = VecX::Zero(n);
  const VecX& lo = model_->lower_limits();
  const VecX& hi = model_->upper_limits();
  for (int i = 0; i < n; ++i)
    if (std::isfinite(lo[i]) && std::isfinite(hi[i]) && hi[i] > lo[i] && s_[i] > 0.0) {
      mid_[i] = 0.5 * (lo[i] + hi[i]);
      inv_range_[i] = 1.0 / (hi[i] - lo[i]);
    }
  J_ = MatX::Zero(12, n);
  Jw_ = MatX::Zero(12, n);
  A_ = MatX::Identity(12, 12);
  llt_.compute(A_);  // sizes the factorisation (see robot/clik.cpp on Eigen 3.4's size constructor)
  for (VecX* x : {&q_, &q_anchor_, &q_end_, &q_commit_}) *x = robot_->rest_configuration();
  for (VecX* x : {&qdot_, &qdot_prev_, &qdot_anchor_, &qdot_end_, &qdot_commit_}) *x = VecX::Zero(n);
  have_commit_ = true;  // the rest configuration: the paddles at rest
}

FeasibilityPreview::~FeasibilityPreview() = default;

const char* FeasibilityPreview::joint_name(int i) const {
  if (i < 0 || i >= model_->nq()) return "none";
  return model_->joints()[static_cast<std::size_t>(i)].name.c_str();
}

void FeasibilityPreview::set_configuration(const Eigen::Ref<const VecX>& q) {
  if (q.size() != model_->nq() || !q.allFinite()) return;
  q_commit_ = q;
  qdot_commit_.setZero();
  have_commit_ = true;
}

bool FeasibilityPreview::targets_at(const planning::PaddleTrajectory& right, const planning::PaddleTrajectory& left,
                                    double t) {
  const planning::PaddleTrajectory* traj[2] = {&right, &left};
  for (std::size_t k = 0; k < 2; ++k) {
    const planning::PlanStatus s = traj[k]->sample(t, ref_[k]);
    if (!planning::usable(s) || !ref_[k].position.allFinite() || !ref_[k].rotation.allFinite()) return false;
  }
  return true;
}

double FeasibilityPreview::correct() {
  const RobotModel& m = *model_;
  forward_kinematics(m, kin_, q_);
  J_.setZero();
  for (std::size_t k = 0; k < 2; ++k) {
    const Iso3& T = kin_.world_T_frame[static_cast<std::size_t>(frames_[k])];
    const Vec3 p = T.translation();
    e_.segment<3>(6 * static_cast<int>(k)) = ref_[k].position - p;
    Quat err = ref_[k].orientation.normalized() * Quat(T.linear()).conjugate();
    if (err.w() < 0.0) err.coeffs() = -err.coeffs();
    e_.segment<3>(6 * static_cast<int>(k) + 3) = 2.0 * err.vec();  // the rotation vector, to first order
    tw_.segment<3>(6 * static_cast<int>(k)) = ref_[k].linear_velocity;
    tw_.segment<3>(6 * static_cast<int>(k) + 3) = ref_[k].angular_velocity;
    auto block = J_.middleRows(6 * static_cast<int>(k), 6);
    frame_jacobian(m, kin_, chains_[k], p, block);
  }
  fold_mimic_columns(m, J_);
  Jw_.noalias() = J_ * s_.asDiagonal();
  A_.noalias() = Jw_ * Jw_.transpose();
  A_.diagonal().array() += options_.damping * options_.damping + 1e-12;
  llt_.compute(A_);
  if (llt_.info() != Eigen::Success) return -1.0;
  const double error = e_.norm();
  y_ = llt_.solve(e_);
  qdot_.noalias() = Jw_.transpose() * y_;  // the correction (weighted coordinates)
  q_.array() += s_.array() * qdot_.array();
  y_ = llt_.solve(tw_);
  qdot_.noalias() = Jw_.transpose() * y_;
  if (k0_ > 0.0) {  // CLIK's mid-range gradient in the primary task's null space (robot/clik.cpp)
    u0_ = -k0_ * (s_.array() * (q_ - mid_).array() * inv_range_.array()).matrix();
    z_.noalias() = Jw_ * u0_;
    z_ = llt_.solve(z_);
    u0_.noalias() -= Jw_.transpose() * z_;
    qdot_ += u0_;
  }
  qdot_.array() *= s_.array();
  for (int i = 0; i < m.nq(); ++i) {
    const JointInfo& j = m.joints()[static_cast<std::size_t>(i)];
    if (j.mimic_of >= 0) qdot_[i] = j.mimic_multiplier * qdot_[j.mimic_of];
  }
  m.apply_mimic(q_);
  if (!q_.allFinite() || !qdot_.allFinite()) return -1.0;
  return error;
}

juggling::MotionCheckStatus FeasibilityPreview::begin(double t, const planning::PaddleTrajectory& right,
                                                      const planning::PaddleTrajectory& left) {
  if (!std::isfinite(t) || !targets_at(right, left, t)) return juggling::MotionCheckStatus::kInvalidInput;
  q_ = have_commit_ ? q_commit_ : q_anchor_;
  double error = kInf;
  for (int it = 0; it < options_.anchor_iterations; ++it) {
    error = correct();
    if (error < 0.0) {
      q_ = q_anchor_;
      return juggling::MotionCheckStatus::kFailed;
    }
    if (error < options_.anchor_tolerance) break;
  }
  q_anchor_ = q_;
  qdot_anchor_ = qdot_;
  t_anchor_ = t;
  have_end_ = false;
  return error <= options_.reach_tolerance ? juggling::MotionCheckStatus::kOk : juggling::MotionCheckStatus::kNotReached;
}

juggling::MotionCheckStatus FeasibilityPreview::check(const planning::PaddleTrajectory& right,
                                                      const planning::PaddleTrajectory& left,
                                                      const juggling::MotionWindow* windows, int count,
                                                      juggling::MotionFigures& out) {
  out = juggling::MotionFigures();
  if (windows == nullptr || count < 1) return juggling::MotionCheckStatus::kInvalidInput;
  const RobotModel& m = *model_;
  const int n = m.nq();
  q_ = q_anchor_;
  qdot_prev_ = qdot_anchor_;
  double t_prev = t_anchor_;
  juggling::MotionCheckStatus status = juggling::MotionCheckStatus::kOk;
  for (int w = 0; w < count; ++w) {
    const double t0 = windows[w].t0, t1 = windows[w].t1;
    if (!std::isfinite(t0) || !std::isfinite(t1) || !(t1 > t0) || t0 < t_prev - 1e-9)
      return juggling::MotionCheckStatus::kInvalidInput;
    for (int k = 1; k <= options_.samples; ++k) {
      const double t = t0 + (t1 - t0) * static_cast<double>(k) / options_.samples;
      if (!targets_at(right, left, t)) return juggling::MotionCheckStatus::kInvalidInput;
      const double h = t - t_prev;
      q_ += h * qdot_prev_;  // first-order predictor
      m.apply_mimic(q_);
      double error = 0.0;
      for (int it = 0; it < options_.iterations; ++it) {
        error = correct();
        if (error < 0.0) return juggling::MotionCheckStatus::kFailed;
      }
      out.pose_error = std::max(out.pose_error, error);
      if (error > options_.reach_tolerance) status = juggling::MotionCheckStatus::kNotReached;
      for (int i = 0; i < n; ++i) {
        const double speed = std::abs(qdot_[i]) / limits_.velocity[i];
        if (speed > out.joint_speed_ratio) {
          out.joint_speed_ratio = speed;
          out.speed_joint = i;
        }
        if (h > 0.0) {
          const double accel = std::abs(qdot_[i] - qdot_prev_[i]) / h / limits_.acceleration[i];
          if (accel > out.joint_accel_ratio) {
            out.joint_accel_ratio = accel;
            out.accel_joint = i;
          }
        }
        const double range = limits_.upper[i] - limits_.lower[i];
        if (std::isfinite(range) && range > 0.0 && s_[i] > 0.0) {
          const double margin = std::min(q_[i] - limits_.lower[i], limits_.upper[i] - q_[i]) / range;
          if (margin < out.position_margin) {
            out.position_margin = margin;
            out.margin_joint = i;
          }
        }
      }
      ++out.samples;
      qdot_prev_ = qdot_;
      t_prev = t;
    }
    if (w == 0) {
      q_end_ = q_;
      qdot_end_ = qdot_;
      have_end_ = true;
    }
  }
  return status;
}

void FeasibilityPreview::commit() {
  if (!have_end_) return;
  q_commit_ = q_end_;
  qdot_commit_ = qdot_end_;
  have_commit_ = true;
}

}  // namespace juggler::robot
