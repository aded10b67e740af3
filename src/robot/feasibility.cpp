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
  v.require(std::isfinite(accuracy) && accuracy > 0.0 && accuracy <= 1.0, "accuracy", accuracy,
            "a tolerance in (0, 1] (speed ratio, fraction of the range)");
  v.require(max_refinements >= 0 && max_refinements <= 10, "max_refinements", max_refinements, "an integer in [0, 10]");
  v.positive("converge_tolerance", converge_tolerance, "a tolerance > 0 (m + rad)");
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
  // The robot's own CLIK for the joint velocity, its feedback gains (all but) off: the
  // preview's corrections put q on the references, the CLIK gives the velocity of their twist.
  ClikOptions co = robot_->clik_options();
  co.gain_position = co.gain_orientation = 1e-9;
  // Fixed damping, no eigenvalue decomposition per solve: the adaptive damping is 0 away
  // from a singularity (robot/clik.cpp), where the preview's motions are.
  co.damping_mode = ClikOptions::Damping::kFixed;
  co.damping = 1e-6;
  co.singular_values = false;
  clik_ = robot_->make_clik(co);
  s_ = clik_->weights().cwiseSqrt();
  sc_ = s_;
  k0_ = co.null_space_gain;
  buffer_ = co.limit_buffer;
  mid_ = VecX::Zero(n);
  inv_range_ = VecX::Zero(n);
  u0_ = VecX::Zero(n);
  qfast_ = VecX::Zero(n);
  for (int i = 0; i < n; ++i) {
    const double lo = model_->lower_limits()[i], hi = model_->upper_limits()[i];
    if (std::isfinite(lo) && std::isfinite(hi) && hi > lo && s_[i] > 0.0) {
      mid_[i] = 0.5 * (lo + hi);
      inv_range_[i] = 1.0 / (hi - lo);
    }
  }
  vmax_ = model_->velocity_limits() * co.velocity_limit_fraction;
  lower_ = model_->lower_limits();
  upper_ = model_->upper_limits();
  for (int i = 0; i < n; ++i)
    if (!co.respect_position_limits) lower_[i] = -kInf, upper_[i] = kInf;
  if (!co.respect_velocity_limits) vmax_.setConstant(kInf);
  J_ = MatX::Zero(12, n);
  Jw_ = MatX::Zero(12, n);
  A_ = MatX::Identity(12, 12);
  llt_.compute(A_);  // sizes the factorisation (see robot/clik.cpp on Eigen 3.4's size constructor)
  for (VecX* x : {&q_, &q_anchor_, &q_end_, &q_commit_, &qa_, &q_step_}) *x = robot_->rest_configuration();
  for (VecX* x : {&qdot_, &qdot_prev_, &qdot_anchor_, &qdot_end_, &qdot_commit_, &va_, &accel_}) *x = VecX::Zero(n);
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

double FeasibilityPreview::correct(double h) {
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
  Jw_.noalias() = J_ * sc_.asDiagonal();
  A_.noalias() = Jw_ * Jw_.transpose();
  A_.diagonal().array() += options_.damping * options_.damping + 1e-12;
  llt_.compute(A_);
  if (llt_.info() != Eigen::Success) return -1.0;
  const double error = e_.norm();
  y_ = llt_.solve(e_);
  qdot_.noalias() = Jw_.transpose() * y_;  // the correction (weighted coordinates)
  q_.array() += sc_.array() * qdot_.array();
  // The joint velocity of the reference twist with the CLIK's weights and its mid-range
  // gradient in the null space (robot/clik.cpp), unbounded: velocity() replaces it by the
  // CLIK's own where a bound, a limit's slow-down zone or a singularity is near.
  y_ = llt_.solve(tw_);
  qfast_.noalias() = Jw_.transpose() * y_;
  if (k0_ > 0.0) {
    u0_ = -k0_ * (sc_.array() * (q_ - mid_).array() * inv_range_.array()).matrix();
    z_.noalias() = Jw_ * u0_;
    z_ = llt_.solve(z_);
    u0_.noalias() -= Jw_.transpose() * z_;
    qfast_ += u0_;
  }
  qfast_.array() *= sc_.array();
  for (int i = 0; i < m.nq(); ++i) {
    const JointInfo& j = m.joints()[static_cast<std::size_t>(i)];
    if (j.mimic_of >= 0) qfast_[i] = j.mimic_multiplier * qfast_[j.mimic_of];
  }
  // The CLIK's bounds (robot/clik.h): a joint never faster than its velocity limit over the
  // step, never past a position limit. A joint the correction takes beyond one is held at
  // it and left out of the step's further corrections (the others take its share).
  if (h > 0.0)
    for (int i = 0; i < m.nq(); ++i) {
      if (!(sc_[i] > 0.0)) continue;
      const double lo = std::max(qa_[i] - h * vmax_[i], lower_[i]), hi = std::min(qa_[i] + h * vmax_[i], upper_[i]);
      if (q_[i] < lo || q_[i] > hi) {
        q_[i] = std::clamp(q_[i], std::min(lo, qa_[i]), std::max(hi, qa_[i]));
        sc_[i] = 0.0;
      }
    }
  m.apply_mimic(q_);
  if (!q_.allFinite()) return -1.0;
  return error;
}

bool FeasibilityPreview::fast_velocity_holds() const {
  if (!qfast_.allFinite()) return false;
  const int n = model_->nq();
  for (int i = 0; i < n; ++i) {
    if (!(s_[i] > 0.0)) continue;
    if (std::abs(qfast_[i]) > vmax_[i]) return false;  // the CLIK would saturate or scale
    const double range = upper_[i] - lower_[i];
    if (!std::isfinite(range) || !(buffer_ > 0.0)) continue;
    // moving into its slow-down zone (robot/clik.cpp's pass 2)
    const double dist = qfast_[i] < 0.0 ? q_[i] - lower_[i] : qfast_[i] > 0.0 ? upper_[i] - q_[i] : kInf;
    if (dist < buffer_ * range) return false;
  }
  return true;
}

double FeasibilityPreview::velocity(bool& saturated) {
  for (std::size_t k = 0; k < 2; ++k) {
    targets_[k].world_p = ref_[k].position;
    targets_[k].world_q = ref_[k].orientation;
    targets_[k].world_v = ref_[k].linear_velocity;
    targets_[k].world_w = ref_[k].angular_velocity;
  }
  const ClikResult r = clik_->step(q_, targets_, GazeTarget(), q_step_);
  if (static_cast<int>(r.status) < 0) return -1.0;
  qdot_ = clik_->qdot();
  saturated = r.saturated_joints > 0 || r.velocity_scale < 1.0;
  double error = 0.0;
  for (int k = 0; k < 2; ++k)
    error = std::max(error, r.position_error[static_cast<std::size_t>(k)] + r.orientation_error[static_cast<std::size_t>(k)]);
  return error;
}

namespace {
// The cubic Hermite of one joint over a step of length h from (q0, v0) to (q1, v1): its
// velocity is the quadratic a s^2 + b s + c in s = (t - t0) / h.
struct Hermite {
  double q0, q1, v0, v1, h, a, b;
  Hermite(double q0_, double q1_, double v0_, double v1_, double h_) : q0(q0_), q1(q1_), v0(v0_), v1(v1_), h(h_) {
    const double d = (q0 - q1) / h;
    a = 6.0 * d + 3.0 * v0 + 3.0 * v1;
    b = -6.0 * d - 4.0 * v0 - 2.0 * v1;
  }
  double position(double s) const {
    const double s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * q0 + (s3 - 2 * s2 + s) * h * v0 + (-2 * s3 + 3 * s2) * q1 + (s3 - s2) * h * v1;
  }
  /// The largest |velocity| over the step.
  double peak_speed() const {
    double peak = std::max(std::abs(v0), std::abs(v1));
    if (std::abs(a) > 1e-300) {
      const double s = -b / (2.0 * a);
      if (s > 0.0 && s < 1.0) peak = std::max(peak, std::abs(v0 + s * (b + a * s)));
    }
    return peak;
  }
  /// The smallest and largest position over the step (at its ends or where the velocity is 0).
  void range(double& lo, double& hi) const {
    lo = std::min(q0, q1);
    hi = std::max(q0, q1);
    auto at = [&](double s) {
      if (!(s > 0.0 && s < 1.0)) return;
      const double x = position(s);
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    };
    if (std::abs(a) > 1e-300) {
      const double disc = b * b - 4.0 * a * v0;
      if (disc >= 0.0) {
        const double r = std::sqrt(disc);
        at((-b - r) / (2.0 * a));
        at((-b + r) / (2.0 * a));
      }
    } else if (std::abs(b) > 1e-300) {
      at(-v0 / b);
    }
  }
};
}  // namespace

double FeasibilityPreview::add_step(double h, juggling::MotionFigures& out) {
  const int n = model_->nq();
  double change = 0.0;
  for (int i = 0; i < n; ++i) {
    if (!(s_[i] > 0.0)) continue;  // locked: the CLIK never moves it
    const Hermite c(qa_[i], q_[i], va_[i], qdot_[i], h);
    const double ends = std::max(std::abs(va_[i]), std::abs(qdot_[i])) / limits_.velocity[i];
    // never above the CLIK's bound (the interpolation overshoots a joint run at it)
    const double speed = std::min(c.peak_speed(), std::max(vmax_[i], std::max(std::abs(va_[i]), std::abs(qdot_[i])))) /
                         limits_.velocity[i];
    change = std::max(change, speed - ends);
    if (speed > out.joint_speed_ratio) {
      out.joint_speed_ratio = speed;
      out.speed_joint = i;
    }
    if (h > 0.0 && std::isfinite(limits_.acceleration[i])) {
      const double accel = std::abs(qdot_[i] - va_[i]) / h / limits_.acceleration[i];
      if (accel > out.joint_accel_ratio) {
        out.joint_accel_ratio = accel;
        out.accel_joint = i;
      }
    }
    const double range = limits_.upper[i] - limits_.lower[i];
    if (std::isfinite(range) && range > 0.0) {
      double lo = 0.0, hi = 0.0;
      c.range(lo, hi);
      const double margin = std::min(lo - limits_.lower[i], limits_.upper[i] - hi) / range;
      const double end_margin =
          std::min(std::min(qa_[i], q_[i]) - limits_.lower[i], limits_.upper[i] - std::max(qa_[i], q_[i])) / range;
      change = std::max(change, end_margin - margin);
      if (margin < out.position_margin) {
        out.position_margin = margin;
        out.margin_joint = i;
      }
    }
  }
  return change;
}

juggling::MotionCheckStatus FeasibilityPreview::begin(double t, const planning::PaddleTrajectory& right,
                                                      const planning::PaddleTrajectory& left) {
  if (!std::isfinite(t) || !targets_at(right, left, t)) return juggling::MotionCheckStatus::kInvalidInput;
  q_ = have_commit_ ? q_commit_ : q_anchor_;
  sc_ = s_;
  double error = kInf;
  for (int it = 0; it < options_.anchor_iterations; ++it) {
    error = correct(0.0);
    if (error < 0.0) {
      q_ = q_anchor_;
      return juggling::MotionCheckStatus::kFailed;
    }
    if (error < options_.anchor_tolerance) break;
  }
  bool saturated = false;
  if (velocity(saturated) < 0.0) {
    q_ = q_anchor_;
    return juggling::MotionCheckStatus::kFailed;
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
  q_ = q_anchor_;
  qdot_prev_ = qdot_anchor_;
  accel_.setZero();
  double t_prev = t_anchor_;
  juggling::MotionCheckStatus status = juggling::MotionCheckStatus::kOk;
  for (int w = 0; w < count; ++w) {
    const double t0 = windows[w].t0, t1 = windows[w].t1;
    if (!std::isfinite(t0) || !std::isfinite(t1) || !(t1 > t0) || t0 < t_prev - 1e-9)
      return juggling::MotionCheckStatus::kInvalidInput;
    // Each sample is reached in steps from the previous one: a second-order predictor, up
    // to `iterations` corrections, the CLIK's velocity there; a step whose corrections do
    // not converge, or whose interpolation moves a figure by more than half the accuracy,
    // is halved (up to max_refinements times) and tried again.
    for (int k = 1; k <= options_.samples; ++k) {
      const double t_sample = t0 + (t1 - t0) * static_cast<double>(k) / options_.samples;
      int depth = 0;
      double h_step = t_sample - t_prev;
      while (t_prev < t_sample - 1e-12) {
        const bool last = h_step >= t_sample - t_prev - 1e-12;
        const double h = last ? t_sample - t_prev : h_step;
        const double t = last ? t_sample : t_prev + h;
        if (!targets_at(right, left, t)) return juggling::MotionCheckStatus::kInvalidInput;
        qa_ = q_;
        va_ = qdot_prev_;
        sc_ = s_;
        q_ += h * qdot_prev_ + (0.5 * h * h) * accel_;  // second-order predictor
        m.apply_mimic(q_);
        double error = 0.0;
        bool saturated = false;
        for (int it = 0; it < options_.iterations; ++it) {
          error = correct(h);  // the pose error before this correction
          if (error < 0.0) return juggling::MotionCheckStatus::kFailed;
          if (error <= options_.converge_tolerance) break;
        }
        if (error > options_.converge_tolerance && depth < options_.max_refinements) {  // too coarse: halve
          q_ = qa_;
          ++depth;
          h_step = 0.5 * h;
          continue;
        }
        if (fast_velocity_holds()) {
          qdot_ = qfast_;
        } else if (velocity(saturated) < 0.0) {
          return juggling::MotionCheckStatus::kFailed;
        }
        juggling::MotionFigures trial = out;
        const double change = add_step(h, trial);
        const bool coarse = error > options_.converge_tolerance || change > options_.accuracy;
        if (coarse && depth < options_.max_refinements) {  // halve the step and try again
          q_ = qa_;
          ++depth;
          h_step = 0.5 * h;
          continue;
        }
        if (coarse) trial.accurate = false;
        trial.accuracy = std::max(trial.accuracy, std::max(change, error > options_.converge_tolerance ? options_.accuracy : 0.0));
        out = trial;
        out.pose_error = std::max(out.pose_error, error);
        if (error > options_.reach_tolerance) status = juggling::MotionCheckStatus::kNotReached;
        if (saturated) ++out.saturated_samples;
        ++out.samples;
        accel_ = (qdot_ - qdot_prev_) / h;
        qdot_prev_ = qdot_;
        t_prev = t;  // the rest of the way to the sample in steps of the same length
      }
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
