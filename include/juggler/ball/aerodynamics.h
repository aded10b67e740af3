#pragma once
// Flight dynamics of the ball (docs/model.md section 1, paper eq. 1a-1b):
//
//   p' = v
//   v' = -g e3 - k_d(v, w) |v| v + k_l(v, w) (w x v),     w' = 0
//
// The coefficients k_d, k_l are a policy: ConstantCoefficients (the default, from
// BallParams) or FunctionCoefficients wrapping two user callables of (v, w). A policy is
// any type with
//
//   template <typename S> S kd(const Vec3T<S>& v, const Vec3T<S>& w) const;
//   template <typename S> S kl(const Vec3T<S>& v, const Vec3T<S>& w) const;
//   bool valid() const;                      // parameters usable (checked by integrators)
//   static constexpr bool is_constant;       // optional: enables the analytic Jacobian
//
// Everything is templated on the scalar: double, float and juggler::Jet<double, N>
// (for a Jet, user callables must be generic, e.g. [](const auto& v, const auto& w) {...}).
#include <algorithm>
#include <cmath>
#include <type_traits>
#include <utility>

#include <juggler/ball/params.h>
#include <juggler/ball/state.h>
#include <juggler/core/types.h>
#include <juggler/core/jet.h>

namespace juggler::ball {

/// Constant k_d (1/m) and k_l (m); the default policy.
struct ConstantCoefficients {
  static constexpr bool is_constant = true;
  double drag = 0.0;  ///< k_d, >= 0
  double lift = 0.0;  ///< k_l

  ConstantCoefficients() = default;
  ConstantCoefficients(double kd_, double kl_) : drag(kd_), lift(kl_) {}
  explicit ConstantCoefficients(const BallParams& ball) : drag(ball.kd()), lift(ball.kl()) {}

  template <typename S> S kd(const Vec3T<S>&, const Vec3T<S>&) const { return S(drag); }
  template <typename S> S kl(const Vec3T<S>&, const Vec3T<S>&) const { return S(lift); }
  bool valid() const { return std::isfinite(drag) && drag >= 0.0 && std::isfinite(lift); }
};

/// k_d = fd(v, w), k_l = fl(v, w) from user callables. Autodiff = true: the callables are
/// generic over the scalar (e.g. [](const auto& v, const auto& w) {...}), so flights run
/// on Jets and the flight Jacobian is exact; false: double-only callables, Jacobian by
/// central differences (sensitivities to about 1e-9 relative).
template <typename Fd, typename Fl, bool Autodiff = true>
struct FunctionCoefficients {
  static constexpr bool is_constant = false;
  Fd fd;
  Fl fl;
  template <typename S> S kd(const Vec3T<S>& v, const Vec3T<S>& w) const { return S(fd(v, w)); }
  template <typename S> S kl(const Vec3T<S>& v, const Vec3T<S>& w) const { return S(fl(v, w)); }
  bool valid() const { return true; }  // checked through the state's finiteness in flight
};

namespace detail {
template <typename C, typename = void> struct is_constant_policy : std::false_type {};
template <typename C>
struct is_constant_policy<C, std::void_t<decltype(C::is_constant)>>
    : std::integral_constant<bool, C::is_constant> {};
// Policies are assumed Jet-capable, except FunctionCoefficients<..., false> (double-only
// callables), whose Jacobian falls back to central finite differences.
template <typename C> struct jet_callable : std::true_type {};
template <typename S> Mat3T<S> skew(const Vec3T<S>& a) {
  Mat3T<S> m;
  m << S(0), -a.z(), a.y(), a.z(), S(0), -a.x(), -a.y(), a.x(), S(0);
  return m;
}
}  // namespace detail

namespace detail {
template <typename Fd, typename Fl, bool A>
struct jet_callable<FunctionCoefficients<Fd, Fl, A>> : std::integral_constant<bool, A> {};
}  // namespace detail

/// The flight model: a coefficient policy and the gravity magnitude (along -z).
template <typename Coeffs = ConstantCoefficients>
struct FlightModel {
  using Coefficients = Coeffs;
  Coeffs coefficients{};
  double gravity = kGravity;  ///< m/s^2, >= 0

  FlightModel() = default;
  explicit FlightModel(const Coeffs& c, double g = kGravity) : coefficients(c), gravity(g) {}

  /// v' for velocity v and spin w.
  template <typename S>
  Vec3T<S> acceleration(const Vec3T<S>& v, const Vec3T<S>& w) const {
    using std::sqrt;
    const S v2 = v.squaredNorm();
    // |v| v is differentiable at v = 0 (derivative 0) but sqrt is not: skip the zero case.
    const S minus_kd_speed =
        value_of(v2) > 0 ? S(-coefficients.template kd<S>(v, w) * sqrt(v2)) : S(0);
    Vec3T<S> a = minus_kd_speed * v;
    bool magnus = true;
    if constexpr (detail::is_constant_policy<Coeffs>::value && std::is_arithmetic_v<S>) {
      // skip the Magnus term when it vanishes (plain scalars only: a Jet spin of value 0
      // still carries a derivative)
      magnus = coefficients.lift != 0.0 && !(w.x() == S(0) && w.y() == S(0) && w.z() == S(0));
    }
    if (magnus) a += coefficients.template kl<S>(v, w) * w.cross(v);
    a.z() -= S(gravity);
    return a;
  }

  /// Jacobians of the acceleration: dadv = d v'/d v, dadw = d v'/d w (double).
  void acceleration_jacobian(const Vec3& v, const Vec3& w, Mat3& dadv, Mat3& dadw) const {
    if constexpr (detail::is_constant_policy<Coeffs>::value) {
      const double kd = coefficients.drag, kl = coefficients.lift;
      const double speed = v.norm();
      dadv = kl * detail::skew<double>(w);
      if (speed > 0.0) dadv -= kd * (speed * Mat3::Identity() + v * v.transpose() / speed);
      dadw = -kl * detail::skew<double>(v);
    } else if constexpr (!detail::jet_callable<Coeffs>::value) {
      // coefficients only callable on double: central differences (step ~1e-6 relative)
      for (int j = 0; j < 3; ++j) {
        for (int part = 0; part < 2; ++part) {
          Vec3 vp = v, vm = v, wp = w, wm = w;
          Vec3& xp = part == 0 ? vp : wp;
          Vec3& xm = part == 0 ? vm : wm;
          const double base = part == 0 ? v[j] : w[j];
          const double hstep = 1e-6 * std::max(1.0, std::abs(base));
          xp[j] += hstep;
          xm[j] -= hstep;
          const Vec3 col = (acceleration<double>(vp, wp) - acceleration<double>(vm, wm)) / (2 * hstep);
          (part == 0 ? dadv : dadw).col(j) = col;
        }
      }
    } else {
      using J = Jet<double, 6>;
      Vec3T<J> vj, wj;
      for (int i = 0; i < 3; ++i) {
        vj[i] = J(v[i], i);
        wj[i] = J(w[i], 3 + i);
      }
      const Vec3T<J> a = acceleration<J>(vj, wj);
      for (int i = 0; i < 3; ++i) {
        dadv.row(i) = a[i].v.template head<3>().transpose();
        dadw.row(i) = a[i].v.template tail<3>().transpose();
      }
    }
  }

  /// Parameters usable: finite gravity >= 0 and a valid coefficient policy.
  bool valid() const { return std::isfinite(gravity) && gravity >= 0.0 && coefficients.valid(); }
};

/// The default model from ball parameters (validated: throws std::invalid_argument).
inline FlightModel<> make_flight_model(const BallParams& ball, double gravity = kGravity) {
  ball.validate();
  return FlightModel<>(ConstantCoefficients(ball), gravity);
}
/// Drag-free (vacuum) model: the parabola.
inline FlightModel<> drag_free_model(double gravity = kGravity) {
  return FlightModel<>(ConstantCoefficients(0.0, 0.0), gravity);
}
/// A model with k_d = fd(v, w), k_l = fl(v, w); fd, fl generic over the scalar.
template <typename Fd, typename Fl>
FlightModel<FunctionCoefficients<std::decay_t<Fd>, std::decay_t<Fl>, true>> make_flight_model(
    Fd&& fd, Fl&& fl, double gravity = kGravity) {
  using C = FunctionCoefficients<std::decay_t<Fd>, std::decay_t<Fl>, true>;
  return FlightModel<C>(C{std::forward<Fd>(fd), std::forward<Fl>(fl)}, gravity);
}
/// A model with k_d = fd(v, w), k_l = fl(v, w) for callables of (const Vec3&, const Vec3&)
/// only (double flights; Jacobian by central differences).
template <typename Fd, typename Fl>
FlightModel<FunctionCoefficients<std::decay_t<Fd>, std::decay_t<Fl>, false>>
make_flight_model_double_only(Fd&& fd, Fl&& fl, double gravity = kGravity) {
  using C = FunctionCoefficients<std::decay_t<Fd>, std::decay_t<Fl>, false>;
  return FlightModel<C>(C{std::forward<Fd>(fd), std::forward<Fl>(fl)}, gravity);
}

/// Terminal speed sqrt(g / k_d) of the constant-drag model (infinite without drag).
inline double terminal_speed(double kd, double gravity = kGravity) {
  return kd > 0.0 ? std::sqrt(gravity / kd) : HUGE_VAL;
}

}  // namespace juggler::ball
