#pragma once
// Minimum-acceleration motion in SE(3) (Zefran, Kumar, Croke 1998; docs/model.md
// section 5): the trajectory on [0, T] between two poses with given twists that
// minimises the integral of the squared covariant acceleration for the product metric
// (Euclidean on R^3, bi-invariant on SO(3)):
//
//     cost = integral |p''|^2 dt + integral |w'|^2 dt
//
// (m^2/s^3 + rad^2/s^3, unit weights). The two parts decouple:
//  - translation: the cubic Hermite curve (p'''' = 0);
//  - rotation: a Riemannian cubic. When both boundary angular velocities are along the
//    axis u of log(R_a^T R_b) (zero included, and any common axis when R_a = R_b), the
//    rotation is R_a exp(theta(t) u) with theta a cubic Hermite (closed form, the fast
//    path; rest-to-rest cost 12 theta^2/T^3). Otherwise RiemannianCubic solves the
//    boundary value problem (riemannian_cubic.h).
//
// Frames and conventions (MotionState, MotionSample):
//   position           world_p_paddle (m)
//   rotation           world_R_paddle
//   linear_velocity    d/dt world_p_paddle (m/s), world frame
//   angular_velocity   world (spatial) angular velocity: d/dt R = [w]x R  (rad/s)
//   body angular velocity  R^T w (R' = R [w_body]x), offered by MotionSample.
//   angular_acceleration   d/dt of the world angular velocity = R d/dt(w_body); its norm
//                          is the covariant acceleration.
// Plan (setup, may allocate the node buffer of a general segment once) and sample (hot
// path: no allocation, no exception, a status). Compiled in src/planning/.
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include <juggler/core/so3.h>
#include <juggler/core/types.h>
#include <juggler/planning/hermite.h>
#include <juggler/planning/riemannian_cubic.h>
#include <juggler/planning/status.h>

namespace juggler::planning {

/// Pose and twist of a paddle at a segment end (world frame, see the file comment).
struct MotionState {
  Vec3 position = Vec3::Zero();
  Mat3 rotation = Mat3::Identity();
  Vec3 linear_velocity = Vec3::Zero();
  Vec3 angular_velocity = Vec3::Zero();  ///< spatial (world frame)
};

/// Everything a consumer (CLIK at 1 kHz) reads at one time.
struct MotionSample {
  Vec3 position = Vec3::Zero();
  Mat3 rotation = Mat3::Identity();
  Quat orientation = Quat::Identity();       ///< same rotation as a unit quaternion
  Vec3 linear_velocity = Vec3::Zero();
  Vec3 angular_velocity = Vec3::Zero();      ///< spatial (world)
  Vec3 linear_acceleration = Vec3::Zero();
  Vec3 angular_acceleration = Vec3::Zero();  ///< d/dt spatial angular velocity
  Vec3 body_angular_velocity = Vec3::Zero();      ///< R^T angular_velocity
  Vec3 body_angular_acceleration = Vec3::Zero();  ///< d/dt body angular velocity
  Vec3 body_angular_jerk = Vec3::Zero();          ///< second derivative of the body velocity
};

enum class SegmentKind : int { kNone = 0, kClosedForm = 1, kGeneral = 2 };

const char* to_string(SegmentKind k);

struct SegmentOptions {
  /// Largest entry of |R^T R - I| accepted for a boundary rotation (and |det R - 1| <=
  /// 3x this). Range [0, 1e-3]; default 1e-9. The boundary rotations are reproduced
  /// exactly up to their distance from SO(3).
  double orthonormal_tolerance = 1e-9;
  /// The closed form is used when |w x u| <= collinear_tolerance * max(1, |w|) for both
  /// body angular velocities (u = axis of log(R_a^T R_b)). Range [0, 1e-6]; default 1e-12.
  double collinear_tolerance = 1e-12;
  /// Solve the boundary value problem even when the closed form applies (for checks).
  bool force_general = false;
  CubicBvpOptions bvp;

  /// Throws std::invalid_argument "SegmentOptions.<field> = <value>: expected ...".
  void validate() const;
};

/// Outcome of MinAccelSegment::plan.
struct SegmentResult {
  PlanStatus status = PlanStatus::kNotPlanned;
  SegmentKind kind = SegmentKind::kNone;
  int iterations = 0;         ///< accurate-integrator residual evaluations (0: closed form)
  int coarse_iterations = 0;  ///< coarse-integrator residual evaluations
  int steps = 0;              ///< integrator steps (0: closed form)
  double residual = 0;        ///< boundary residual of the rotation (rad); 0 for closed form
  double cost = 0;            ///< translation + rotation cost
  double solve_time_s = 0;    ///< wall time of plan()
};

class MinAccelSegment {
 public:
  /// Plan from state a (t = 0) to state b (t = T). Never throws on bad data: a status
  /// (kInvalidDuration, kNonFiniteInput, kNotRotation, kNotConverged). Options are
  /// assumed valid (call options.validate() once at setup).
  SegmentResult plan(const MotionState& a, const MotionState& b, double T,
                     const SegmentOptions& options = SegmentOptions());

  /// Sample at t in [0, T] (segment time). Outside: clamped, status kTimeClamped. NaN t:
  /// kNonFiniteInput; unplanned segment: kNotPlanned (out untouched). No allocation.
  PlanStatus sample(double t, MotionSample& out) const;

  bool valid() const { return kind_ != SegmentKind::kNone; }
  SegmentKind kind() const { return kind_; }
  double duration() const { return T_; }
  double cost() const { return translation_cost_ + rotation_cost_; }
  double translation_cost() const { return translation_cost_; }
  /// Integral of |w'|^2 over the segment (rad^2/s^3).
  double rotation_cost() const { return rotation_cost_; }
  const MotionState& start() const { return start_; }
  const MotionState& end() const { return end_; }
  /// Body first integral w'' + w x w' (constant along the rotation).
  Vec3 first_integral() const;
  const CubicHermite<Vec3>& translation() const { return translation_; }

 private:
  static PlanStatus check(const MotionState& a, const MotionState& b, double T, const SegmentOptions& o);
  // Sets axis_ and angle_ when the closed form applies.
  bool closed_form(const Vec3& phi, const Vec3& wa, const Vec3& wb, double tol);

  SegmentKind kind_ = SegmentKind::kNone;
  MotionState start_, end_;
  double T_ = 0, translation_cost_ = 0, rotation_cost_ = 0;
  CubicHermite<Vec3> translation_{};
  // closed form
  Quat q_a_ = Quat::Identity();
  Vec3 axis_ = Vec3::UnitX(), world_axis_ = Vec3::UnitX();
  CubicHermite<double> angle_{};
  // general
  RiemannianCubic cubic_;
};

}  // namespace juggler::planning
