// Minimum-acceleration SE(3) segment: planning (closed form or Riemannian cubic) and
// sampling (see min_accel_segment.h).
#include <juggler/planning/min_accel_segment.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include <juggler/core/so3.h>
#include <juggler/core/validate.h>

namespace juggler::planning {

const char* to_string(SegmentKind k) {
  switch (k) {
    case SegmentKind::kNone: return "none";
    case SegmentKind::kClosedForm: return "closed form";
    case SegmentKind::kGeneral: return "general (boundary value problem)";
  }
  return "unknown SegmentKind";
}

void SegmentOptions::validate() const {
  const Validator v("SegmentOptions");
  v.range("orthonormal_tolerance", orthonormal_tolerance, 0.0, 1e-3, "a value in [0, 1e-3]");
  v.range("collinear_tolerance", collinear_tolerance, 0.0, 1e-6, "a value in [0, 1e-6]");
  bvp.validate(v.nested("bvp"));
}

SegmentResult MinAccelSegment::plan(const MotionState& a, const MotionState& b, double T,
                                    const SegmentOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  SegmentResult result;
  kind_ = SegmentKind::kNone;
  result.status = check(a, b, T, options);
  if (result.status != PlanStatus::kOk) return result;
  start_ = a;
  end_ = b;
  T_ = T;
  translation_ = CubicHermite<Vec3>::fit(a.position, a.linear_velocity, b.position, b.linear_velocity, T);
  const Quat q_a = Quat(a.rotation).normalized();
  const Quat q_b = Quat(b.rotation).normalized();
  const Vec3 wa = a.rotation.transpose() * a.angular_velocity;  // body
  const Vec3 wb = b.rotation.transpose() * b.angular_velocity;
  const Vec3 phi = so3_log_quat<double>(q_a.conjugate() * q_b);

  if (!options.force_general && closed_form(phi, wa, wb, options.collinear_tolerance)) {
    q_a_ = q_a;
    world_axis_ = a.rotation * axis_;
    kind_ = SegmentKind::kClosedForm;
    rotation_cost_ = angle_.cost(T);
  } else {
    const CubicBvpResult r = cubic_.solve(q_a, wa, q_b, wb, T, options.bvp);
    result.iterations = r.iterations;
    result.coarse_iterations = r.coarse_iterations;
    result.steps = r.steps;
    result.residual = r.residual;
    result.status = r.status;
    if (!usable(r.status)) return result;
    kind_ = SegmentKind::kGeneral;
    rotation_cost_ = cubic_.cost();
  }
  translation_cost_ = translation_.cost(T);
  result.kind = kind_;
  result.cost = cost();
  result.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

PlanStatus MinAccelSegment::sample(double t, MotionSample& out) const {
  if (kind_ == SegmentKind::kNone) return PlanStatus::kNotPlanned;
  if (!std::isfinite(t)) return PlanStatus::kNonFiniteInput;
  PlanStatus status = PlanStatus::kOk;
  if (t < 0 || t > T_) {
    t = t < 0 ? 0.0 : T_;
    status = PlanStatus::kTimeClamped;
  }
  out.position = translation_.position(t);
  out.linear_velocity = translation_.velocity(t);
  out.linear_acceleration = translation_.acceleration(t);
  if (kind_ == SegmentKind::kClosedForm) {
    const double th = angle_.position(t), dth = angle_.velocity(t), ddth = angle_.acceleration(t);
    const double c = std::cos(0.5 * th), s = std::sin(0.5 * th);
    out.orientation = q_a_ * Quat(c, s * axis_.x(), s * axis_.y(), s * axis_.z());
    out.rotation = out.orientation.toRotationMatrix();
    out.angular_velocity = dth * world_axis_;
    out.angular_acceleration = ddth * world_axis_;
    out.body_angular_velocity = dth * axis_;
    out.body_angular_acceleration = ddth * axis_;
    out.body_angular_jerk = angle_.jerk() * axis_;
  } else {
    cubic_.sample(t, out.orientation, out.body_angular_velocity, out.body_angular_acceleration,
                  out.body_angular_jerk);
    out.rotation = out.orientation.toRotationMatrix();
    out.angular_velocity.noalias() = out.rotation * out.body_angular_velocity;
    out.angular_acceleration.noalias() = out.rotation * out.body_angular_acceleration;
  }
  return status;
}

Vec3 MinAccelSegment::first_integral() const {
  if (kind_ == SegmentKind::kGeneral) return cubic_.first_integral();
  return angle_.jerk() * axis_;  // w x w' = 0 about a fixed axis
}

PlanStatus MinAccelSegment::check(const MotionState& a, const MotionState& b, double T, const SegmentOptions& o) {
  if (std::isnan(T)) return PlanStatus::kNonFiniteInput;
  if (!(T > 0) || !std::isfinite(T)) return PlanStatus::kInvalidDuration;
  for (const MotionState* s : {&a, &b}) {
    if (!s->position.allFinite() || !s->rotation.allFinite() || !s->linear_velocity.allFinite() ||
        !s->angular_velocity.allFinite())
      return PlanStatus::kNonFiniteInput;
    if (!is_rotation<double>(s->rotation, o.orthonormal_tolerance)) return PlanStatus::kNotRotation;
  }
  return PlanStatus::kOk;
}

bool MinAccelSegment::closed_form(const Vec3& phi, const Vec3& wa, const Vec3& wb, double tol) {
  const double th = phi.norm();
  Vec3 u;
  if (th > 1e-12) {
    u = phi / th;
  } else {
    // R_a = R_b: any axis shared by both velocities.
    const Vec3& big = wa.squaredNorm() >= wb.squaredNorm() ? wa : wb;
    const double n = big.norm();
    u = n > 0 ? Vec3(big / n) : Vec3::UnitX();
  }
  auto along = [&](const Vec3& w) { return w.cross(u).norm() <= tol * std::max(1.0, w.norm()); };
  if (!along(wa) || !along(wb)) return false;
  const double thf = phi.dot(u);
  const double va = wa.dot(u), vb = wb.dot(u);
  axis_ = u;
  angle_ = CubicHermite<double>::fit(0.0, va, thf, vb, T_);
  if (kPi - th < 1e-12) {  // exactly pi: the rotation by th - 2 pi about u is the same one
    const CubicHermite<double> other = CubicHermite<double>::fit(0.0, va, thf - 2 * kPi, vb, T_);
    if (other.cost(T_) < angle_.cost(T_)) angle_ = other;
  }
  return true;
}

}  // namespace juggler::planning
