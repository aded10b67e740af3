#pragma once
// SO(3) helpers: hat, vee, exp, log, and the left/right Jacobians with their inverses.
//
// Conventions (the same as Sophus and manif):
//   hat(w) * x = w.cross(x);  vee(hat(w)) = w.
//   exp(phi) = I + sin(t)/t [phi]x + (1 - cos(t))/t^2 [phi]x^2,  t = |phi|.
//   log(R) returns phi with |phi| in [0, pi]; at exactly pi either of the two
//   antipodal vectors is a valid answer (exp of both is R).
//   Right Jacobian:  exp(phi + d) ~= exp(phi) exp(right_jacobian(phi) d)
//   Left Jacobian:   exp(phi + d) ~= exp(left_jacobian(phi) d) exp(phi)
//   so for R(t) = exp(phi(t)) the body angular velocity (R' = R [w]x) is
//   w = right_jacobian(phi) phi' and the spatial one is left_jacobian(phi) phi'.
//   Inverses: log(exp(phi) exp(d)) ~= phi + right_jacobian_inverse(phi) d, and the left
//   analogue. The inverses are singular at |phi| = 2 pi (never reached by log's output).
//
// Every function is templated on the scalar (double, float, juggler::Jet): math
// functions are called unqualified after using-declarations. Small angles use Taylor
// series in t^2 (no sqrt of 0, smooth for automatic differentiation); log goes through a
// quaternion (Shepperd's method inside Eigen) so that angles near and exactly pi are as
// accurate as small ones. Nothing allocates or throws.
#include <cmath>

#include <juggler/core/types.h>

namespace juggler {

namespace so3_detail {
/// Below this squared angle the series are used (t < 1e-2: the first dropped term is
/// t^8/10! ~ 3e-23 relative).
template <typename S> inline S small_angle2() { return S(1e-4); }
}  // namespace so3_detail

/// Skew-symmetric matrix of w: hat(w) x = w x x.
template <typename S>
inline Mat3T<S> hat(const Vec3T<S>& w) {
  Mat3T<S> m;
  m << S(0), -w.z(), w.y(),
       w.z(), S(0), -w.x(),
       -w.y(), w.x(), S(0);
  return m;
}

/// Inverse of hat on the skew part: vee(M) = vee((M - M^T)/2).
template <typename S>
inline Vec3T<S> vee(const Mat3T<S>& m) {
  return Vec3T<S>((m(2, 1) - m(1, 2)) * S(0.5), (m(0, 2) - m(2, 0)) * S(0.5),
                  (m(1, 0) - m(0, 1)) * S(0.5));
}

/// Coefficients of the Rodrigues-type series, functions of t^2:
///   a = sin t / t,  b = (1 - cos t)/t^2,  c = (t - sin t)/t^3,
///   d = (1 - (t/2) cot(t/2)) / t^2   (the [phi]^2 coefficient of the inverse Jacobians).
template <typename S>
struct So3Coefficients {
  S a, b, c, d;
};

/// Coefficients a, b, c, d at t^2 = theta2 (see So3Coefficients); robust at 0 and at pi.
template <typename S>
inline So3Coefficients<S> so3_coefficients(const S& theta2) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  So3Coefficients<S> k;
  if (theta2 < so3_detail::small_angle2<S>()) {
    const S t2 = theta2, t4 = t2 * t2, t6 = t4 * t2;
    k.a = S(1) - t2 / S(6) + t4 / S(120) - t6 / S(5040);
    k.b = S(0.5) - t2 / S(24) + t4 / S(720) - t6 / S(40320);
    k.c = S(1) / S(6) - t2 / S(120) + t4 / S(5040) - t6 / S(362880);
    k.d = S(1) / S(12) + t2 / S(720) + t4 / S(30240) + t6 / S(1209600);
    return k;
  }
  const S t = sqrt(theta2);
  const S s = sin(t);
  const S sh = sin(t * S(0.5)), ch = cos(t * S(0.5));
  k.a = s / t;
  k.b = S(2) * sh * sh / theta2;  // (1 - cos t)/t^2 without cancellation
  k.c = (t - s) / (theta2 * t);
  // (t/2) cot(t/2) = (t/2) ch / sh; at t = pi ch = 0 and d = 1/pi^2.
  k.d = (S(1) - S(0.5) * t * ch / sh) / theta2;
  return k;
}

/// Rotation matrix exp([phi]x).
template <typename S>
inline Mat3T<S> so3_exp(const Vec3T<S>& phi) {
  const S theta2 = phi.squaredNorm();
  const So3Coefficients<S> k = so3_coefficients(theta2);
  const Mat3T<S> h = hat(phi);
  return Mat3T<S>::Identity() + k.a * h + k.b * (h * h);
}

/// Unit quaternion of exp([phi]x): (cos(t/2), sin(t/2)/t phi).
template <typename S>
inline QuatT<S> so3_exp_quat(const Vec3T<S>& phi) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const S theta2 = phi.squaredNorm();
  S w, f;  // f = sin(t/2)/t
  if (theta2 < so3_detail::small_angle2<S>()) {
    w = S(1) - theta2 / S(8) + theta2 * theta2 / S(384) - theta2 * theta2 * theta2 / S(46080);
    f = S(0.5) - theta2 / S(48) + theta2 * theta2 / S(3840) - theta2 * theta2 * theta2 / S(645120);
  } else {
    const S t = sqrt(theta2);
    w = cos(t * S(0.5));
    f = sin(t * S(0.5)) / t;
  }
  return QuatT<S>(w, f * phi.x(), f * phi.y(), f * phi.z());
}

/// Rotation vector of a unit quaternion, |phi| in [0, pi] (q and -q give the same R).
template <typename S>
inline Vec3T<S> so3_log_quat(const QuatT<S>& q_in) {
  using std::atan2;
  using std::sqrt;
  // Pick the hemisphere w >= 0 so the angle 2 atan2(|v|, w) lies in [0, pi].
  const S sign = q_in.w() < S(0) ? S(-1) : S(1);
  const S w = sign * q_in.w();
  const Vec3T<S> v = sign * q_in.vec();
  const S n2 = v.squaredNorm();
  S f;  // phi = f v, f = 2 atan2(|v|, w) / |v|
  if (n2 < S(1e-12) * w * w) {
    // |v| / w < 1e-6: 2 atan(x)/|v| = (2/w)(1 - x^2/3 + x^4/5), x = |v|/w.
    const S x2 = n2 / (w * w);
    f = S(2) / w * (S(1) - x2 / S(3) + x2 * x2 / S(5));
  } else {
    const S n = sqrt(n2);
    f = S(2) * atan2(n, w) / n;
  }
  return f * v;
}

/// Rotation vector of a rotation matrix, |phi| in [0, pi]; accurate at 0, near 0, near
/// and exactly pi (the matrix is converted to a quaternion by Shepperd's method).
template <typename S>
inline Vec3T<S> so3_log(const Mat3T<S>& r) {
  return so3_log_quat(QuatT<S>(r));
}

/// Right Jacobian: exp(phi + d) ~= exp(phi) exp(J_r(phi) d). J_r = I - b[phi] + c[phi]^2.
template <typename S>
inline Mat3T<S> so3_right_jacobian(const Vec3T<S>& phi) {
  const So3Coefficients<S> k = so3_coefficients(phi.squaredNorm());
  const Mat3T<S> h = hat(phi);
  return Mat3T<S>::Identity() - k.b * h + k.c * (h * h);
}

/// Left Jacobian: exp(phi + d) ~= exp(J_l(phi) d) exp(phi). J_l(phi) = J_r(-phi).
template <typename S>
inline Mat3T<S> so3_left_jacobian(const Vec3T<S>& phi) {
  const So3Coefficients<S> k = so3_coefficients(phi.squaredNorm());
  const Mat3T<S> h = hat(phi);
  return Mat3T<S>::Identity() + k.b * h + k.c * (h * h);
}

/// Inverse of the right Jacobian: I + [phi]/2 + d [phi]^2 (finite at |phi| = pi).
template <typename S>
inline Mat3T<S> so3_right_jacobian_inverse(const Vec3T<S>& phi) {
  const So3Coefficients<S> k = so3_coefficients(phi.squaredNorm());
  const Mat3T<S> h = hat(phi);
  return Mat3T<S>::Identity() + S(0.5) * h + k.d * (h * h);
}

/// Inverse of the left Jacobian: I - [phi]/2 + d [phi]^2.
template <typename S>
inline Mat3T<S> so3_left_jacobian_inverse(const Vec3T<S>& phi) {
  const So3Coefficients<S> k = so3_coefficients(phi.squaredNorm());
  const Mat3T<S> h = hat(phi);
  return Mat3T<S>::Identity() - S(0.5) * h + k.d * (h * h);
}

/// Largest entry of |R^T R - I| (0 for an exact rotation); NaN entries give NaN.
template <typename S>
inline S orthonormality_error(const Mat3T<S>& r) {
  return (r.transpose() * r - Mat3T<S>::Identity()).cwiseAbs().maxCoeff();
}

/// True when R is finite, orthonormal to `tolerance` (max entry of |R^T R - I|) and
/// has determinant +1 (within the same tolerance scaled by 3).
template <typename S>
inline bool is_rotation(const Mat3T<S>& r, const S& tolerance) {
  using std::abs;
  if (!r.allFinite()) return false;
  if (!(orthonormality_error(r) <= tolerance)) return false;
  return abs(r.determinant() - S(1)) <= S(3) * tolerance;
}

}  // namespace juggler
