#pragma once
// Riemannian cubic on SO(3) with the bi-invariant metric: the rotation R(t) on [0, T]
// that minimises  integral |w'|^2 dt  (w = body angular velocity, R' = R [w]x; |w'| is
// also the norm of the covariant acceleration and of the spatial angular acceleration)
// with R and w given at both ends. Euler-Lagrange equation (body form):
//
//     w''' + w x w'' = 0,      first integral  w'' + w x w' = const  (and R w'' = const).
//
// Solved as a boundary value problem by shooting on the 6 unknowns (w'(0), w''(0)):
//  - integrator: Taylor series of order K on N uniform steps, for both w (recurrence of
//    the Euler-Lagrange equation) and the quaternion (q' = q (0, w) / 2). The Taylor
//    polynomials of every step are kept: they are the dense output, so sampling pose,
//    velocity, acceleration and jerk anywhere is one Horner evaluation (no integration,
//    no allocation) and the sampled curve satisfies the ODE to the truncation error.
//  - solver: two levels. A coarse integrator (order 12, N/2 steps): finite-difference
//    Jacobian at the initial guess (the Lie-algebra cubic R_a exp(xi(t)), which meets
//    all four boundary conditions), Broyden to 1e-6, and a fresh finite-difference
//    Jacobian at the coarse solution. Then the accurate integrator (order 16, N steps)
//    is converged by Broyden updates from that Jacobian (typically 3 to 4 steps). A
//    damped Newton iteration with a finite-difference Jacobian is the fallback when
//    Broyden stalls, and a continuation in the boundary angular velocities (from rest to
//    rest, where the guess is exact) the last resort.
//  - the number of steps N is picked from the boundary data and increased (up to kMaxSteps)
//    while the truncation estimate of the Taylor series is above tolerance.
// Boundary residual: max(|log(R_b^T R(T))|, T |w(T) - w_b|), in rad.
//
// Numerical envelope (tested): rotations up to 3 rad between the ends, |w| up to
// 10 rad/s, T from 0.25 s to 1 s; the benchmark distribution (T = 0.5 s, 2 rad, 5 rad/s)
// takes 4 to 8 steps, ~5 accurate and ~17 coarse residual evaluations (~40 us). The
// boundary value problem can have several solutions: the solver returns the one reached
// from the guess (the closed form when it applies); it does not certify a global minimum.
//
// The solver is compiled (src/planning/riemannian_cubic.cpp); its Taylor integrator is in
// cubic_taylor.h.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <juggler/core/so3.h>
#include <juggler/core/types.h>
#include <juggler/planning/status.h>

namespace juggler {
class Validator;  // core/validate.h
}  // namespace juggler

namespace juggler::planning {

namespace cubic_detail {
/// Taylor polynomials of one step: w(t_k + s) = sum_n w[n] s^n (body angular velocity),
/// q(t_k + s) = sum_n q[n] s^n (quaternion w, x, y, z; normalised when evaluated).
/// The recurrences that fill them are in cubic_taylor.h.
template <int K>
struct TaylorNode {
  double w[K + 1][3];
  double q[K + 1][4];
};
}  // namespace cubic_detail

/// Options of the general (boundary value) rotation solver.
struct CubicBvpOptions {
  /// Boundary residual to reach, max(|log(R_b^T R(T))|, T |w(T) - w_b|) in rad. Range
  /// [1e-15, 1e-6]; default 1e-11 (the pose and twist are then reproduced to ~1e-11;
  /// the round-off floor of the shooting map is ~1e-13).
  double tolerance = 1e-11;
  /// Residual evaluations of the accurate integrator, in [8, 1000]; default 80 (the
  /// usual count is 4 to 6; the rest is the budget of the Newton fallback).
  int max_iterations = 80;
  /// Steps of the accurate integrator; 0 (default) picks them from the boundary data and
  /// refines while the truncation estimate is above truncation_tolerance. Else [1, 64].
  int steps = 0;
  /// Bound on the Taylor truncation estimate of a step (rad), range [1e-16, 1e-3];
  /// default 3e-10. The estimate is the size of the last Taylor term; on the benchmark
  /// cases the Euler-Lagrange residual of the sampled curve is then below ~4e-7 of the
  /// size of its terms, and the first integral drifts by less than ~1e-8 relative.
  double truncation_tolerance = 3e-10;
  /// When shooting from the guess fails, continue in the boundary angular velocities from
  /// the rest-to-rest problem (slow, up to 20 x max_iterations evaluations, but robust).
  bool continuation = true;

  /// Throws std::invalid_argument "CubicBvpOptions.<field> = <value>: expected ...".
  void validate() const;
  /// The same checks, reported under v's owner (e.g. "SegmentOptions.bvp").
  void validate(const Validator& v) const;
};

/// Outcome of RiemannianCubic::solve.
struct CubicBvpResult {
  PlanStatus status = PlanStatus::kNotPlanned;
  int iterations = 0;         ///< residual evaluations of the accurate integrator
  int coarse_iterations = 0;  ///< residual evaluations of the coarse integrator
  int steps = 0;              ///< steps of the accurate integrator
  double residual = std::numeric_limits<double>::infinity();  ///< boundary residual (rad)
  double truncation = 0;      ///< largest per-step truncation estimate (rad)
};

/// The general rotation part of a minimum-acceleration segment (see the file comment).
/// Angular velocities here are body-frame (R' = R [w]x). Plan once (may allocate the
/// node buffer the first time), then sample any number of times without allocation.
class RiemannianCubic {
 public:
  static constexpr int kOrder = 16;       ///< Taylor order of the accurate integrator
  static constexpr int kCoarseOrder = 12; ///< Taylor order of the coarse integrator
  static constexpr int kMaxSteps = 64;

  /// Scaled shooting unknowns (w'(0) T^2, w''(0) T^3) of the initial guess: the
  /// Lie-algebra cubic R(t) = R_a exp(xi(t)), xi cubic with xi(0) = 0, xi'(0) = w_a,
  /// xi(T) = phi = log(R_a^T R_b), xi'(T) = J_r(phi)^-1 w_b. It meets all four boundary
  /// conditions and is exact in the closed-form case. From w = J_r(xi) xi':
  /// w'(0) = xi''(0), w''(0) = xi'''(0) - xi'(0) x xi''(0) / 2.
  static Vec6 initial_guess(const Quat& q_a, const Vec3& w_a, const Quat& q_b, const Vec3& w_b,
                            double T);

  /// Solve for R(0) = q_a, w(0) = w_a, R(T) = q_b, w(T) = w_b (unit quaternions,
  /// body angular velocities, T > 0; inputs are assumed validated by the caller).
  CubicBvpResult solve(const Quat& q_a, const Vec3& w_a, const Quat& q_b, const Vec3& w_b,
                       double T, const CubicBvpOptions& options = CubicBvpOptions());

  /// Quaternion world_q_body, body angular velocity w, its derivative w' and w'' at
  /// t in [0, T] (clamped). Requires a successful solve. No allocation.
  void sample(double t, Quat& q, Vec3& w, Vec3& dw, Vec3& ddw) const;

  bool valid() const { return valid_; }
  double duration() const { return T_; }
  /// Integral over [0, T] of |w'|^2 (rad^2/s^3).
  double cost() const { return cost_; }
  int steps() const { return steps_; }
  /// Body first integral w'' + w x w' at t = 0 (constant along the exact solution).
  Vec3 first_integral() const;

 private:
  struct Shooting;  // the shooting solvers (src/planning/riemannian_cubic.cpp)

  Quat q_a_ = Quat::Identity(), q_b_ = Quat::Identity();
  Vec3 w_a_ = Vec3::Zero(), w_b_ = Vec3::Zero();
  double T_ = 0, h_ = 0, cost_ = 0;
  int steps_ = 0;
  bool valid_ = false;
  std::vector<cubic_detail::TaylorNode<kOrder>> nodes_;
};

}  // namespace juggler::planning
