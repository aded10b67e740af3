#pragma once
// Fixed-step Dormand-Prince flight with its exact derivative with respect to the initial
// velocity, for the least-squares stages of the impact solver (paper eqs. 2-3).
//
// The flight does not depend on the position (translation invariance), so
//   d p(T) / d p(0) = I,  d v(T) / d p(0) = 0,
// and only P = d p(T) / d v(0) and V = d v(T) / d v(0) are integrated, alongside the
// state, by the same Runge-Kutta stages (P' = V, V' = (d a / d v) V). Integrating the
// variational equations with the same explicit Runge-Kutta steps gives exactly the
// derivative of the discrete flight map, so a Gauss-Newton/LM solve through it sees a
// consistent Jacobian. Spin is held constant (it is, in flight). No allocation, no throw.
//
// Why Dormand-Prince and not RK4 here: over the flights of the case studies the fifth-
// order solution with 20 ms steps is more accurate (~1e-11 m over 0.5 s) than RK4 with
// 5 ms steps, at 6 evaluations per step instead of 4: about 3x fewer evaluations.
#include <algorithm>
#include <cmath>
#include <limits>

#include <juggler/ball/aerodynamics.h>
#include <juggler/ball/dopri5.h>
#include <juggler/ball/state.h>
#include <juggler/ball/status.h>

namespace juggler::ball {

/// The step sizes of a fixed-mesh flight over `duration` (either sign). A mesh fixed in
/// advance makes the flight a smooth function of its initial velocity (a least-squares
/// residual through it is differentiable); an adaptive integrator's step choice is not.
///
///  - FlightSteps::equal(duration, n): n equal steps.
///  - FlightSteps::graded(duration, v_ref, w, g, k_d, k_l, tolerance, h_max): steps
///    graded along the flight of a reference start v_ref (an initial guess: the mesh stays
///    fixed while a solve moves the start), each the smallest of three bounds, every one
///    sized for an estimated Dormand-Prince position error `tolerance` (m) over the flight:
///      aerodynamic  h_a = (tol / (kAeroConstant s T))^(1/5) / lambda,
///                   lambda = k_d s + k_l |w|, s the reference speed bound: one step
///                   length for the whole flight (the rule of a plain drag flight);
///      turning      h_t(t) = alpha |v_ref(t)| / g,
///                   alpha = (tol / (kTurnConstant k_d v_h g T^3))^(1/5): |v| has complex
///                   singularities at distance |v(t)| / g from t (where v.v = 0), so the
///                   drag term |v| v turns fastest at a slow apex; the reference speed
///                   profile is sqrt(v_h^2 + (g (t_apex - t))^2), the apex time that of
///                   quadratic drag for the vertical component (exact for a vertical throw);
///      kink floor   h_min = (tol / (kKinkConstant k_d g^2))^(1/4): no step is shorter,
///                   and a step over (nearly) v = 0, where |v| v is only once
///                   differentiable, is no longer.
///    Backward flights (duration < 0) gain energy from drag: their speed bound is raised
///    by (1 + k_d s T) and the error budget shrunk by exp(2 k_d s T). The constants were
///    fitted on 3,000 random flights (|v| up to 7 m/s, T 0.2-0.8 s both ways, spin up to
///    70 rad/s, a quarter near-vertical and some exactly vertical) against a 1e-14
///    adaptive reference: at tolerance 1e-11 the worst error stayed below the tolerance
///    off the exactly vertical throws (0.73x on the seed of tests/test_flight.cpp,
///    FlightMesh*), and below 6x on them.
struct FlightSteps {
  static constexpr int kMaxSteps = 100000;
  /// See above.
  static constexpr double kTurnConstant = 1e-4;
  static constexpr double kAeroConstant = 0.2;
  static constexpr double kKinkConstant = 20.0;

  double duration = 0.0;
  int equal_steps = 0;  ///< > 0: that many equal steps; 0: graded
  /// for_each fails (and a flight on this mesh fails) past this many steps: a caller's
  /// bound on the work of one flight (batting::ImpactOptions::max_flight_steps).
  int max_steps = kMaxSteps;
  double gravity = 0.0, alpha = 0.0, h_aero = 0.0, h_min = 0.0;
  double v_h = 0.0, t_apex = 0.0;  ///< the reference speed profile (see speed_at)

  static FlightSteps equal(double duration, int n) {
    FlightSteps s;
    s.duration = duration;
    s.equal_steps = n;
    return s;
  }

  /// Graded steps for a flight of `duration` from velocity v_ref with spin w under gravity
  /// g and constant-equivalent coefficients kd, kl, for an estimated error `tolerance` (m).
  static FlightSteps graded(double duration, const Vec3& v_ref, const Vec3& w, double g, double kd, double kl,
                            double tolerance, double h_max) {
    FlightSteps s;
    s.duration = duration;
    s.gravity = g;
    const double T = std::abs(duration);
    Vec3 v_end = v_ref;
    v_end.z() -= g * duration;
    double speed = std::max(v_ref.norm(), v_end.norm());
    // Backward in time drag feeds energy in: the speed grows beyond the parabola's, and
    // errors grow like exp(2 k_d s T) (the linearised drag), where forward they decay.
    double growth = 1.0;
    if (duration < 0.0) {
      const double lam = std::abs(kd) * speed * T;
      speed *= 1.0 + lam;
      growth = std::exp(std::min(2.0 * lam, 50.0));
    }
    const double vh2 = v_ref.head<2>().squaredNorm();
    s.v_h = std::sqrt(vh2);
    // The apex time of the reference start under drag: exact for a vertical throw
    // (quadratic drag), the parabola's v_z / g without drag. A near-vertical throw has
    // its sharp turn there.
    s.t_apex = g > 0.0 ? v_ref.z() / g : std::numeric_limits<double>::infinity();
    if (g > 0.0 && kd > 0.0) {
      const double q = std::sqrt(kd / g), r = std::sqrt(kd * g);
      s.t_apex = v_ref.z() >= 0.0 ? std::atan(v_ref.z() * q) / r : -std::atanh(std::min(-v_ref.z() * q, 0.999)) / r;
    }
    const double akd = std::abs(kd), lam = akd * speed + std::abs(kl) * w.norm();
    // The aerodynamic bound: E_a = kAeroConstant s T (lambda h)^5.
    s.h_aero = h_max;
    if (lam > 0.0 && T > 0.0)
      s.h_aero = std::min(h_max, std::pow(tolerance / (kAeroConstant * growth * speed * T), 0.2) / lam);
    // The turning bound: E_t = kTurnConstant k_d v_h g T^3 alpha^5 with h = alpha |v| / g.
    s.alpha = std::numeric_limits<double>::infinity();
    if (akd * vh2 > 0.0 && T > 0.0 && g > 0.0)
      s.alpha = std::pow(tolerance / (kTurnConstant * growth * akd * s.v_h * g * T * T * T), 0.2);
    // The kink floor: a step over v = 0 errs by ~kKinkConstant k_d g^2 h^4.
    s.h_min = s.h_aero;
    if (akd * g > 0.0)
      s.h_min = std::clamp(std::pow(tolerance / (kKinkConstant * growth * akd * g * g), 0.25), 1e-7, s.h_aero);
    return s;
  }

  /// Calls f(h) for each signed step in order; returns false if the count would exceed
  /// max_steps (at most kMaxSteps) or a step is not finite (nothing is then guaranteed
  /// about the calls made; at most max_steps of them).
  template <typename F>
  bool for_each(F&& f) const {
    if (!std::isfinite(duration)) return false;
    if (equal_steps > 0) {
      if (equal_steps > std::min(max_steps, kMaxSteps)) return false;
      const double h = duration / equal_steps;
      for (int i = 0; i < equal_steps; ++i) f(h);
      return true;
    }
    const double T = std::abs(duration), sign = duration < 0 ? -1.0 : 1.0;
    if (!(h_aero > 0.0) || !(alpha > 0.0)) return false;
    double t = 0.0;  // elapsed |time|
    for (int i = 0, n = std::min(max_steps, kMaxSteps); i < n; ++i) {
      const double rest = T - t;
      if (rest <= 1e-15 * T) return true;
      // The turning bound at the slowest reference speed over the candidate step (the
      // apex may lie inside), the aerodynamic bound, and the kink floor.
      double h = std::min(h_aero, turn(speed_at(sign * t)));
      const double s_min = min_speed(sign * t, sign * (t + std::min(std::max(h, h_min), rest)));
      h = std::max(h_min, std::min(h, turn(s_min)));
      // A step over (nearly) v = 0, where |v| v has a kink: no longer than the floor.
      if (s_min < gravity * h) h = std::min(h, h_min);
      // End exactly at T without a sliver: split the rest evenly when it is within 1.5 steps.
      if (rest <= 1.5 * h) h = rest <= h ? rest : 0.5 * rest;
      if (!std::isfinite(h) || h <= 0.0) return false;
      f(sign * h);
      t += h;
      if (h == rest) return true;
    }
    return false;
  }

 private:
  // The turning bound alpha |v| / g (none without drag across, or without gravity).
  double turn(double speed) const {
    if (!std::isfinite(alpha) || !(gravity > 0.0)) return std::numeric_limits<double>::infinity();
    return alpha * speed / gravity;
  }
  // The reference speed profile: horizontal speed v_h, vertical g (t_apex - t).
  double speed_at(double t) const {
    const double vz = gravity * (t_apex - t);
    return std::sqrt(v_h * v_h + vz * vz);
  }
  // min over t in [a, b] (either order): v_h if the apex lies inside.
  double min_speed(double a, double b) const {
    const double lo = std::min(a, b), hi = std::max(a, b);
    if (t_apex > lo && t_apex < hi) return v_h;
    return std::min(speed_at(lo), speed_at(hi));
  }
};

/// x1 = Dormand-Prince flight of x0 over the mesh's duration (any sign) on its fixed steps.
/// With want_jacobian, also dp_dv0 = d p(T) / d v(0) and dv_dv0 = d v(T) / d v(0).
/// Status as integrate_rk4.
template <typename Coeffs>
FlightStatus integrate_dopri5_fixed_dv(const FlightModel<Coeffs>& model, const BallState& x0, const FlightSteps& mesh,
                                       BallState& x1, Mat3* dp_dv0 = nullptr, Mat3* dv_dv0 = nullptr) {
  using T = detail::Dopri5Tableau;
  x1 = x0;
  const double duration = mesh.duration;
  if (!model.valid()) return FlightStatus::kInvalidModel;
  if (mesh.equal_steps < 0) return FlightStatus::kInvalidOptions;
  if (!std::isfinite(duration)) return FlightStatus::kInvalidDuration;
  if (!x0.is_finite()) return FlightStatus::kInvalidState;
  const bool jac = dp_dv0 != nullptr && dv_dv0 != nullptr;
  Mat3 P = Mat3::Zero(), V = Mat3::Identity();
  if (duration == 0.0) {
    if (jac) {
      *dp_dv0 = P;
      *dv_dv0 = V;
    }
    return FlightStatus::kOk;  // the state unchanged
  }
  const Vec3 w = x0.w;
  Vec3 p = x0.p, v = x0.v;
  Vec3 v2, v3, v4, v5, v6, a1, a2, a3, a4, a5, a6;
  Mat3 V2, V3, V4, V5, V6, A1, A2, A3, A4, A5, A6, J, Jw;
  auto eval = [&](const Vec3& vs, const Mat3& Vs, Vec3& a, Mat3& A) {
    a = model.template acceleration<double>(vs, w);
    if (jac) {
      model.acceleration_jacobian(vs, w, J, Jw);
      A.noalias() = J * Vs;
    }
  };
  const bool ok = mesh.for_each([&](const double h) {
    eval(v, V, a1, A1);
    v2 = v + (h * T::a21) * a1;
    if (jac) V2 = V + (h * T::a21) * A1;
    eval(v2, V2, a2, A2);
    v3 = v + h * (T::a31 * a1 + T::a32 * a2);
    if (jac) V3 = V + h * (T::a31 * A1 + T::a32 * A2);
    eval(v3, V3, a3, A3);
    v4 = v + h * (T::a41 * a1 + T::a42 * a2 + T::a43 * a3);
    if (jac) V4 = V + h * (T::a41 * A1 + T::a42 * A2 + T::a43 * A3);
    eval(v4, V4, a4, A4);
    v5 = v + h * (T::a51 * a1 + T::a52 * a2 + T::a53 * a3 + T::a54 * a4);
    if (jac) V5 = V + h * (T::a51 * A1 + T::a52 * A2 + T::a53 * A3 + T::a54 * A4);
    eval(v5, V5, a5, A5);
    v6 = v + h * (T::a61 * a1 + T::a62 * a2 + T::a63 * a3 + T::a64 * a4 + T::a65 * a5);
    if (jac) V6 = V + h * (T::a61 * A1 + T::a62 * A2 + T::a63 * A3 + T::a64 * A4 + T::a65 * A5);
    eval(v6, V6, a6, A6);
    // p' = v: the position stages are the velocity stages (b2 = 0).
    p += h * (T::b1 * v + T::b3 * v3 + T::b4 * v4 + T::b5 * v5 + T::b6 * v6);
    v += h * (T::b1 * a1 + T::b3 * a3 + T::b4 * a4 + T::b5 * a5 + T::b6 * a6);
    if (jac) {
      P += h * (T::b1 * V + T::b3 * V3 + T::b4 * V4 + T::b5 * V5 + T::b6 * V6);
      V += h * (T::b1 * A1 + T::b3 * A3 + T::b4 * A4 + T::b5 * A5 + T::b6 * A6);
    }
  });
  if (!ok) return FlightStatus::kInvalidOptions;
  x1.p = p;
  x1.v = v;
  if (jac) {
    *dp_dv0 = P;
    *dv_dv0 = V;
    if (!P.allFinite() || !V.allFinite()) return FlightStatus::kNonFinite;
  }
  return x1.is_finite() ? FlightStatus::kOk : FlightStatus::kNonFinite;
}

/// x1 = `steps` (>= 1) equal Dormand-Prince steps of x0 over `duration`; see above.
template <typename Coeffs>
FlightStatus integrate_dopri5_fixed_dv(const FlightModel<Coeffs>& model, const BallState& x0, double duration,
                                       int steps, BallState& x1, Mat3* dp_dv0 = nullptr, Mat3* dv_dv0 = nullptr) {
  if (steps < 1) {
    x1 = x0;
    return FlightStatus::kInvalidOptions;
  }
  return integrate_dopri5_fixed_dv(model, x0, FlightSteps::equal(duration, steps), x1, dp_dv0, dv_dv0);
}

/// The state-only flight on the same mesh for any scalar S the flight model accepts
/// (double, juggler::Jet, or another forward-mode AD type with value member `a`,
/// e.g. ceres::Jet): p1, v1 after the Dormand-Prince steps of `mesh` from (p0, v0) with
/// spin w. Returns false if the mesh is invalid. No allocation.
template <typename S, typename Coeffs>
bool integrate_dopri5_mesh(const FlightModel<Coeffs>& model, const Vec3T<S>& p0, const Vec3T<S>& v0,
                           const Vec3T<S>& w, const FlightSteps& mesh, Vec3T<S>& p1, Vec3T<S>& v1) {
  using T = detail::Dopri5Tableau;
  Vec3T<S> p = p0, v = v0;
  const bool ok = mesh.for_each([&](const double hd) {
    const S h(hd);
    const Vec3T<S> a1 = model.template acceleration<S>(v, w);
    const Vec3T<S> v2 = v + (h * S(T::a21)) * a1;
    const Vec3T<S> a2 = model.template acceleration<S>(v2, w);
    const Vec3T<S> v3 = v + h * (S(T::a31) * a1 + S(T::a32) * a2);
    const Vec3T<S> a3 = model.template acceleration<S>(v3, w);
    const Vec3T<S> v4 = v + h * (S(T::a41) * a1 + S(T::a42) * a2 + S(T::a43) * a3);
    const Vec3T<S> a4 = model.template acceleration<S>(v4, w);
    const Vec3T<S> v5 = v + h * (S(T::a51) * a1 + S(T::a52) * a2 + S(T::a53) * a3 + S(T::a54) * a4);
    const Vec3T<S> a5 = model.template acceleration<S>(v5, w);
    const Vec3T<S> v6 = v + h * (S(T::a61) * a1 + S(T::a62) * a2 + S(T::a63) * a3 + S(T::a64) * a4 + S(T::a65) * a5);
    const Vec3T<S> a6 = model.template acceleration<S>(v6, w);
    p += h * (S(T::b1) * v + S(T::b3) * v3 + S(T::b4) * v4 + S(T::b5) * v5 + S(T::b6) * v6);
    v += h * (S(T::b1) * a1 + S(T::b3) * a3 + S(T::b4) * a4 + S(T::b5) * a5 + S(T::b6) * a6);
  });
  p1 = p;
  v1 = v;
  return ok;
}

// The default flight model's fixed-mesh flights in double are compiled once, in
// src/ball/velocity_sensitivity.cpp; other models and scalars (Jets) instantiate from the
// templates above.
extern template FlightStatus integrate_dopri5_fixed_dv<ConstantCoefficients>(const FlightModel<ConstantCoefficients>&,
                                                                             const BallState&, const FlightSteps&,
                                                                             BallState&, Mat3*, Mat3*);
extern template FlightStatus integrate_dopri5_fixed_dv<ConstantCoefficients>(const FlightModel<ConstantCoefficients>&,
                                                                             const BallState&, double, int, BallState&,
                                                                             Mat3*, Mat3*);
extern template bool integrate_dopri5_mesh<double, ConstantCoefficients>(const FlightModel<ConstantCoefficients>&,
                                                                         const Vec3&, const Vec3&, const Vec3&,
                                                                         const FlightSteps&, Vec3&, Vec3&);

}  // namespace juggler::ball
