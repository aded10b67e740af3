#pragma once
// Fixed-step classical Runge-Kutta (order 4) flight integration, templated on the
// scalar (double, float, juggler::Jet). N equal steps over a signed duration:
// backward flight is the same call with a negative duration. No allocation, no throw.
//
//   BallState x1;
//   FlightStatus s = integrate_rk4(model, x0, 0.3, 300, x1);
//
// With S = Jet<double, N> the whole integration is differentiated (exactly the
// derivative of the discrete RK4 map); flow_jacobian_rk4 does it for d x(T) / d x(0).
#include <cmath>
#include <type_traits>

#include <juggler/ball/aerodynamics.h>
#include <juggler/ball/state.h>
#include <juggler/ball/status.h>
#include <juggler/core/jet.h>

namespace juggler::ball {

namespace detail {
template <typename T> struct type_identity { using type = T; };
template <typename T> using type_identity_t = typename type_identity<T>::type;
}  // namespace detail

/// x1 = flight of x0 over `duration` (s, any sign) in `steps` RK4 steps (>= 1).
/// Status: kOk (a duration of 0: x1 = x0); kInvalidState / kInvalidDuration /
/// kInvalidOptions (steps < 1) / kInvalidModel / kNonFinite (then x1 is not usable).
template <typename S, typename Coeffs>
FlightStatus integrate_rk4(const FlightModel<Coeffs>& model, const BallStateT<S>& x0,
                           const detail::type_identity_t<S>& duration, int steps,
                           BallStateT<S>& x1) {
  using std::isfinite;
  x1 = x0;
  if (!model.valid()) return FlightStatus::kInvalidModel;
  if (steps < 1) return FlightStatus::kInvalidOptions;
  if (!isfinite(value_of(duration))) return FlightStatus::kInvalidDuration;
  if (!x0.is_finite()) return FlightStatus::kInvalidState;
  if (value_of(duration) == 0) return FlightStatus::kOk;  // the state unchanged

  const S h = duration / S(steps);
  const S half = S(0.5) * h, sixth = h / S(6);
  const Vec3T<S>& w = x0.w;
  Vec3T<S> p = x0.p, v = x0.v;
  for (int i = 0; i < steps; ++i) {
    const Vec3T<S> a1 = model.template acceleration<S>(v, w);
    const Vec3T<S> v2 = v + half * a1;
    const Vec3T<S> a2 = model.template acceleration<S>(v2, w);
    const Vec3T<S> v3 = v + half * a2;
    const Vec3T<S> a3 = model.template acceleration<S>(v3, w);
    const Vec3T<S> v4 = v + h * a3;
    const Vec3T<S> a4 = model.template acceleration<S>(v4, w);
    p += sixth * (v + S(2) * (v2 + v3) + v4);
    v += sixth * (a1 + S(2) * (a2 + a3) + a4);
  }
  x1.p = p;
  x1.v = v;
  return x1.is_finite() ? FlightStatus::kOk : FlightStatus::kNonFinite;
}

/// RK4 flight in double with its exact derivative d x1 / d x0 (9x9, [p; v; w] order),
/// computed by running the same steps on Jet<double, 9>.
template <typename Coeffs>
FlightStatus flow_jacobian_rk4(const FlightModel<Coeffs>& model, const BallState& x0,
                               double duration, int steps, BallState& x1, BallJacobian& J) {
  using Jet9 = Jet<double, 9>;
  BallStateT<Jet9> xj0, xj1;
  for (int i = 0; i < 3; ++i) {
    xj0.p[i] = Jet9(x0.p[i], i);
    xj0.v[i] = Jet9(x0.v[i], 3 + i);
    xj0.w[i] = Jet9(x0.w[i], 6 + i);
  }
  const FlightStatus s = integrate_rk4<Jet9>(model, xj0, Jet9(duration), steps, xj1);
  const BallVectorT<Jet9> xv = xj1.vector();
  BallVector out;
  for (int i = 0; i < 9; ++i) {
    out[i] = xv[i].a;
    J.row(i) = xv[i].v.transpose();
  }
  x1 = BallState::from_vector(out);
  return s;
}

// The default flight model in double is compiled once, in src/ball/rk4.cpp; other
// models and scalars (float, Jets) instantiate from the templates above.
extern template FlightStatus integrate_rk4<double, ConstantCoefficients>(const FlightModel<ConstantCoefficients>&,
                                                                         const BallState&, const double&, int,
                                                                         BallState&);
extern template FlightStatus flow_jacobian_rk4<ConstantCoefficients>(const FlightModel<ConstantCoefficients>&,
                                                                     const BallState&, double, int, BallState&,
                                                                     BallJacobian&);

}  // namespace juggler::ball
