#pragma once
// Closed-form flights, for initial guesses (docs/model.md section 3: "a simplified free flight
// model") and as test oracles. Templated on the scalar; t may be negative.
//
//  drag_free_flight:      p(t) = p0 + v0 t - g t^2/2 e3,  v(t) = v0 - g t e3
//  linear_drag_flight:    v' = -g e3 - c v with c = k_d |v_ref| frozen (c > 0), in a
//                         form without cancellation (see the function)
#include <cmath>

#include <juggler/core/jet.h>

#include <juggler/ball/state.h>

namespace juggler::ball {

template <typename S>
BallStateT<S> drag_free_flight(const BallStateT<S>& x0, const S& t, double gravity = kGravity) {
  BallStateT<S> x = x0;
  x.p = x0.p + x0.v * t;
  x.p.z() -= S(0.5 * gravity) * t * t;
  x.v.z() -= S(gravity) * t;
  return x;
}

/// Flight with the drag linearised at a frozen rate c = k_d |v_ref| (1/s); c = 0 gives
/// the parabola. Spin (Magnus) is ignored. Written with phi1 = (1 - e^{-ct})/c and
/// phi2 = (ct - 1 + e^{-ct})/c^2 (series for small ct), so it is accurate for any c >= 0:
///   v(t) = v0 e^{-ct} - g phi1 e3,   p(t) = p0 + v0 phi1 - g phi2 e3.
template <typename S>
BallStateT<S> linear_drag_flight(const BallStateT<S>& x0, const S& t, double c,
                                 double gravity = kGravity) {
  using std::exp;
  using std::expm1;
  if (!(c > 0.0)) return drag_free_flight(x0, t, gravity);
  const S ct = S(c) * t;
  const S decay = exp(-ct);
  const S phi1 = -expm1(-ct) / S(c);
  S phi2;
  if (std::abs(static_cast<double>(value_of(ct))) < 1e-3)
    phi2 = t * t * (S(0.5) - ct * (S(1.0 / 6) - ct * (S(1.0 / 24) - ct * S(1.0 / 120))));
  else
    phi2 = (ct + expm1(-ct)) / S(c * c);
  BallStateT<S> x = x0;
  x.v = x0.v * decay;
  x.v.z() -= S(gravity) * phi1;
  x.p = x0.p + x0.v * phi1;
  x.p.z() -= S(gravity) * phi2;
  return x;
}

}  // namespace juggler::ball
