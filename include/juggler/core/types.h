#pragma once
// Scalar aliases and fixed-size Eigen types used across the library. Every algorithm is
// templated on Scalar (double, float, or an automatic-differentiation scalar such as
// juggler::Jet); the double aliases are for everyday use. SI units throughout,
// world frame z up.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace juggler {

template <typename S> using Vec3T = Eigen::Matrix<S, 3, 1>;
template <typename S> using Vec6T = Eigen::Matrix<S, 6, 1>;
template <typename S> using Mat3T = Eigen::Matrix<S, 3, 3>;
template <typename S> using Mat6T = Eigen::Matrix<S, 6, 6>;
template <typename S> using QuatT = Eigen::Quaternion<S>;

using Vec3 = Vec3T<double>;
using Vec6 = Vec6T<double>;
using Mat3 = Mat3T<double>;
using Mat6 = Mat6T<double>;
using Quat = QuatT<double>;

/// pi, the one definition of the library (M_PI is not standard C++).
inline constexpr double kPi = 3.14159265358979323846;

/// Standard gravity magnitude (m/s^2); gravity acts along -z of the world frame.
inline constexpr double kGravity = 9.81;

}  // namespace juggler
