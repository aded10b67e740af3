#pragma once
// The ball state: position p, velocity v and spin w (world frame, SI units). Spin is
// constant during flight. Two equivalent forms:
//   BallStateT<S>   a struct (x.p, x.v, x.w)
//   BallVectorT<S>  a 9-vector [p; v; w], with position(x), velocity(x), spin(x) views.
#include <cmath>

#include <juggler/core/types.h>
#include <juggler/core/jet.h>

namespace juggler::ball {

template <typename S> using BallVectorT = Eigen::Matrix<S, 9, 1>;
using BallVector = BallVectorT<double>;

/// 9x9 sensitivity d state(T) / d state(0), rows and columns ordered [p; v; w].
using BallJacobian = Eigen::Matrix<double, 9, 9>;

template <typename S>
struct BallStateT {
  Vec3T<S> p = Vec3T<S>::Zero();  ///< world_p_ball, m
  Vec3T<S> v = Vec3T<S>::Zero();  ///< world_v_ball, m/s
  Vec3T<S> w = Vec3T<S>::Zero();  ///< world_w_ball, rad/s (constant in flight)

  BallStateT() = default;
  BallStateT(const Vec3T<S>& p_, const Vec3T<S>& v_, const Vec3T<S>& w_ = Vec3T<S>::Zero())
      : p(p_), v(v_), w(w_) {}
  /// From a 9-vector [p; v; w].
  template <typename Derived>
  static BallStateT from_vector(const Eigen::MatrixBase<Derived>& x) {
    static_assert(Derived::SizeAtCompileTime == 9, "BallStateT::from_vector needs a 9-vector");
    return BallStateT(x.template segment<3>(0), x.template segment<3>(3),
                      x.template segment<3>(6));
  }
  /// The 9-vector [p; v; w].
  BallVectorT<S> vector() const {
    BallVectorT<S> x;
    x << p, v, w;
    return x;
  }
  /// True when every component (and, for a Jet, every derivative) is finite.
  bool is_finite() const {
    using std::isfinite;
    for (int i = 0; i < 3; ++i)
      if (!isfinite(p[i]) || !isfinite(v[i]) || !isfinite(w[i])) return false;
    return true;
  }
  template <typename T>
  BallStateT<T> cast() const {
    return BallStateT<T>(p.template cast<T>(), v.template cast<T>(), w.template cast<T>());
  }
};
using BallState = BallStateT<double>;
using BallStateF = BallStateT<float>;

/// Views into a 9-vector [p; v; w] (writable when x is).
template <typename Derived> auto position(Eigen::MatrixBase<Derived>& x) { return x.template segment<3>(0); }
template <typename Derived> auto velocity(Eigen::MatrixBase<Derived>& x) { return x.template segment<3>(3); }
template <typename Derived> auto spin(Eigen::MatrixBase<Derived>& x) { return x.template segment<3>(6); }
template <typename Derived> auto position(const Eigen::MatrixBase<Derived>& x) { return x.template segment<3>(0); }
template <typename Derived> auto velocity(const Eigen::MatrixBase<Derived>& x) { return x.template segment<3>(3); }
template <typename Derived> auto spin(const Eigen::MatrixBase<Derived>& x) { return x.template segment<3>(6); }

/// Mechanical energy per unit mass, v^2/2 + g z (J/kg). Non-increasing in flight with drag.
template <typename S>
S specific_energy(const BallStateT<S>& x, double gravity = kGravity) {
  return S(0.5) * x.v.squaredNorm() + S(gravity) * x.p.z();
}

}  // namespace juggler::ball
