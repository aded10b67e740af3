// Piecewise minimum-acceleration paddle trajectory (see paddle_trajectory.h).
#include <juggler/planning/paddle_trajectory.h>

#include <algorithm>
#include <cmath>

#include <juggler/core/so3.h>

namespace juggler::planning {

PlanStatus PaddleTrajectory::reset(double start_time, const MotionState& state, double orthonormal_tolerance) {
  segments_.clear();
  end_times_.clear();
  has_start_ = false;
  if (!std::isfinite(start_time) || !state.position.allFinite() || !state.rotation.allFinite() ||
      !state.linear_velocity.allFinite() || !state.angular_velocity.allFinite())
    return PlanStatus::kNonFiniteInput;
  if (!is_rotation<double>(state.rotation, orthonormal_tolerance)) return PlanStatus::kNotRotation;
  start_time_ = start_time;
  start_state_ = state;
  has_start_ = true;
  return PlanStatus::kOk;
}

void PaddleTrajectory::reserve(std::size_t n) {
  segments_.reserve(n);
  end_times_.reserve(n);
}

SegmentResult PaddleTrajectory::append(const MotionState& goal, double duration, const SegmentOptions& options) {
  SegmentResult r;
  if (!has_start_) {
    r.status = PlanStatus::kNotPlanned;
    return r;
  }
  const MotionState from = end_state();  // copy: emplace_back changes end_state()
  const double t0 = end_time();
  segments_.emplace_back();
  r = segments_.back().plan(from, goal, duration, options);
  if (!usable(r.status)) {
    segments_.pop_back();
    return r;
  }
  end_times_.push_back(t0 + duration);
  return r;
}

PlanStatus PaddleTrajectory::sample(double t, MotionSample& out) const {
  if (!has_start_) return PlanStatus::kNotPlanned;
  if (!std::isfinite(t)) return PlanStatus::kNonFiniteInput;
  if (segments_.empty()) {
    hold(start_state_, out);
    return t == start_time_ ? PlanStatus::kOk : PlanStatus::kTimeClamped;
  }
  if (t < start_time_) {
    segments_.front().sample(0.0, out);
    return PlanStatus::kTimeClamped;
  }
  const std::size_t i = segment_index(t);
  const double t0 = i == 0 ? start_time_ : end_times_[i - 1];
  const PlanStatus s = segments_[i].sample(t - t0, out);
  return t > end_times_.back() ? PlanStatus::kTimeClamped : s;
}

std::size_t PaddleTrajectory::segment_index(double t) const {
  const auto it = std::lower_bound(end_times_.begin(), end_times_.end(), t);
  return it == end_times_.end() ? end_times_.size() - 1 : std::size_t(it - end_times_.begin());
}

double PaddleTrajectory::cost() const {
  double c = 0;
  for (const auto& s : segments_) c += s.cost();
  return c;
}

void PaddleTrajectory::hold(const MotionState& s, MotionSample& out) {
  out.position = s.position;
  out.rotation = s.rotation;
  out.orientation = Quat(s.rotation).normalized();
  out.linear_velocity = s.linear_velocity;
  out.angular_velocity = s.angular_velocity;
  out.linear_acceleration.setZero();
  out.angular_acceleration.setZero();
  out.body_angular_velocity = s.rotation.transpose() * s.angular_velocity;
  out.body_angular_acceleration.setZero();
  out.body_angular_jerk.setZero();
}

}  // namespace juggler::planning
