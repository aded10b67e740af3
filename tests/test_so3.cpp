// SO(3) helpers (include/juggler/core/so3.h): exp/log round trips and every Jacobian
// against finite differences at the fixtures 0, 1e-8, 1e-4, 1, pi - 1e-6 and pi, plus an
// automatic-differentiation instantiation (juggler::Jet).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <juggler/core/so3.h>
#include <juggler/core/jet.h>

namespace {

using juggler::kPi;
using juggler::Mat3;
using juggler::Quat;
using juggler::Vec3;

const std::vector<double> kAngles = {0.0, 1e-8, 1e-4, 1.0, kPi - 1e-6, kPi};

std::vector<Vec3> fixture_axes() {
  std::mt19937 rng(42);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Vec3> axes = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
  for (int i = 0; i < 5; ++i) {
    const double x = n(rng), y = n(rng), z = n(rng);
    axes.push_back(Vec3(x, y, z).normalized());
  }
  return axes;
}

Mat3 reference_exp(const Vec3& phi) {
  const double t = phi.norm();
  if (t == 0) return Mat3::Identity();
  return Eigen::AngleAxisd(t, phi / t).toRotationMatrix();
}

// The representative of log's answer closest to `ref` (at angle pi, phi and its antipode
// -phi (2 pi - t)/t describe the same rotation).
Vec3 unwrap_near(const Vec3& phi, const Vec3& ref) {
  const double t = phi.norm();
  if (t < 1.0) return phi;
  const Vec3 other = -phi * (2 * kPi - t) / t;
  return (other - ref).norm() < (phi - ref).norm() ? other : phi;
}

TEST(So3, HatVee) {
  const Vec3 w(0.3, -1.2, 2.5), x(-0.7, 0.4, 1.1);
  EXPECT_LT((juggler::hat(w) * x - w.cross(x)).norm(), 1e-15);
  EXPECT_LT((juggler::vee<double>(juggler::hat(w)) - w).norm(), 0.0 + 1e-16);
  EXPECT_LT((juggler::hat(w) + juggler::hat(w).transpose()).norm(), 1e-16);
}

TEST(So3, ExpMatchesAngleAxisAndIsARotation) {
  for (const Vec3& u : fixture_axes())
    for (double t : kAngles) {
      const Vec3 phi = t * u;
      const Mat3 r = juggler::so3_exp(phi);
      EXPECT_LT((r - reference_exp(phi)).cwiseAbs().maxCoeff(), 1e-15) << "t=" << t;
      EXPECT_LT(juggler::orthonormality_error(r), 1e-15);
      EXPECT_NEAR(r.determinant(), 1.0, 1e-15);
      const Mat3 rq = juggler::so3_exp_quat(phi).toRotationMatrix();
      EXPECT_LT((rq - r).cwiseAbs().maxCoeff(), 1e-15) << "t=" << t;
      EXPECT_NEAR(juggler::so3_exp_quat(phi).norm(), 1.0, 1e-15);
    }
}

TEST(So3, LogExpRoundTrip) {
  for (const Vec3& u : fixture_axes())
    for (double t : kAngles) {
      const Vec3 phi = t * u;
      const Mat3 r = juggler::so3_exp(phi);
      const Vec3 back = juggler::so3_log(r);
      // exp(log(R)) = R everywhere (also at pi, where log may return the antipode)
      EXPECT_LT((juggler::so3_exp(back) - r).cwiseAbs().maxCoeff(), 2e-15) << "t=" << t;
      if (t < kPi - 1e-7) {
        // relative accuracy: small angles keep full precision
        EXPECT_LT((back - phi).norm(), 4e-16 * std::max(1.0, t) + 1e-15 * t) << "t=" << t;
      } else {
        EXPECT_NEAR(back.norm(), t, 1e-9);
        EXPECT_LT((unwrap_near(back, phi) - phi).norm(), 2e-9) << "t=" << t;
      }
      const Vec3 backq = juggler::so3_log_quat(juggler::so3_exp_quat(phi));
      EXPECT_LT((unwrap_near(backq, phi) - phi).norm(), 1e-15 + 1e-15 * t) << "t=" << t;
    }
  // Tiny angles keep relative precision (the series branch).
  const Vec3 tiny(3e-12, -1e-12, 2e-12);
  EXPECT_LT((juggler::so3_log(juggler::so3_exp(tiny)) - tiny).norm(), 1e-27);
}

// Central differences of a map R^3 -> R^3 at x with step e, column i = d f / d x_i.
template <typename F>
Mat3 numeric_jacobian(F f, double e) {
  Mat3 j;
  for (int i = 0; i < 3; ++i) {
    const Vec3 d = e * Vec3::Unit(i);
    j.col(i) = (f(d) - f(-d)) / (2 * e);
  }
  return j;
}

TEST(So3, RightAndLeftJacobiansAgainstFiniteDifferences) {
  for (const Vec3& u : fixture_axes())
    for (double t : kAngles) {
      const Vec3 phi = t * u;
      const Mat3 r = juggler::so3_exp(phi);
      // exp(phi + d) = exp(phi) exp(J_r d): the small rotation exp(phi)^T exp(phi + d)
      const Mat3 jr = numeric_jacobian(
          [&](const Vec3& d) { return juggler::so3_log<double>(r.transpose() * juggler::so3_exp<double>(phi + d)); },
          1e-6);
      const Mat3 jl = numeric_jacobian(
          [&](const Vec3& d) { return juggler::so3_log<double>(juggler::so3_exp<double>(phi + d) * r.transpose()); },
          1e-6);
      EXPECT_LT((jr - juggler::so3_right_jacobian(phi)).cwiseAbs().maxCoeff(), 1e-9) << "t=" << t;
      EXPECT_LT((jl - juggler::so3_left_jacobian(phi)).cwiseAbs().maxCoeff(), 1e-9) << "t=" << t;
      // inverses are inverses
      EXPECT_LT((juggler::so3_right_jacobian_inverse(phi) * juggler::so3_right_jacobian(phi) -
                 Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-14) << "t=" << t;
      EXPECT_LT((juggler::so3_left_jacobian_inverse(phi) * juggler::so3_left_jacobian(phi) -
                 Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-14) << "t=" << t;
    }
}

TEST(So3, InverseJacobiansAgainstFiniteDifferencesOfLog) {
  for (const Vec3& u : fixture_axes())
    for (double t : kAngles) {
      const Vec3 phi = t * u;
      const Mat3 r = juggler::so3_exp(phi);
      // Near pi the log is smooth only within the ball |phi| < pi: a step well below
      // pi - t keeps central differences valid; at exactly pi the answer is unwrapped to
      // the representative nearest phi (log is continuous on the quotient).
      const double e = t > 3.0 ? 1e-9 : 1e-6;
      const Mat3 jri = numeric_jacobian(
          [&](const Vec3& d) { return unwrap_near(juggler::so3_log<double>(r * juggler::so3_exp<double>(d)), phi); }, e);
      const Mat3 jli = numeric_jacobian(
          [&](const Vec3& d) { return unwrap_near(juggler::so3_log<double>(juggler::so3_exp<double>(d) * r), phi); }, e);
      const double tol = t > 3.0 ? 2e-6 : 1e-9;
      EXPECT_LT((jri - juggler::so3_right_jacobian_inverse(phi)).cwiseAbs().maxCoeff(), tol) << "t=" << t;
      EXPECT_LT((jli - juggler::so3_left_jacobian_inverse(phi)).cwiseAbs().maxCoeff(), tol) << "t=" << t;
    }
}

TEST(So3, BodyVelocityOfACurveIsRightJacobianTimesRate) {
  // R(s) = exp(phi + s v): body velocity R^T R' = J_r(phi) v (checked by differences).
  const Vec3 v(0.3, -0.8, 0.5);
  for (double t : kAngles) {
    const Vec3 phi = t * Vec3(1, 2, -2).normalized();
    const double e = 1e-6;
    const Mat3 rp = juggler::so3_exp<double>(phi + e * v), rm = juggler::so3_exp<double>(phi - e * v);
    const Mat3 r = juggler::so3_exp(phi);
    const Vec3 body = juggler::vee<double>(r.transpose() * (rp - rm) / (2 * e));
    EXPECT_LT((body - juggler::so3_right_jacobian(phi) * v).norm(), 1e-9) << "t=" << t;
  }
}

TEST(So3, AutomaticDifferentiationWithJet) {
  using J3 = juggler::Jet<double, 3>;
  using V3J = juggler::Vec3T<J3>;
  const Vec3 x(0.2, -0.5, 0.9);
  for (double t : {1e-8, 1e-4, 1.0, kPi - 1e-6}) {
    const Vec3 phi = t * Vec3(-1, 2, 0.5).normalized();
    V3J phij;
    for (int i = 0; i < 3; ++i) phij[i] = J3(phi[i], i);
    // d/dphi (exp(phi) x) = -exp(phi) [x]x J_r(phi)
    const V3J y = juggler::so3_exp<J3>(phij) * x.cast<J3>();
    Mat3 dy;
    for (int i = 0; i < 3; ++i) dy.row(i) = y[i].v.transpose();
    const Mat3 expected = -juggler::so3_exp(phi) * juggler::hat(x) * juggler::so3_right_jacobian(phi);
    EXPECT_LT((dy - expected).cwiseAbs().maxCoeff(), 1e-9) << "t=" << t;
    // d/dphi log(exp(phi)) = I
    const V3J back = juggler::so3_log<J3>(juggler::so3_exp<J3>(phij));
    Mat3 db;
    for (int i = 0; i < 3; ++i) db.row(i) = back[i].v.transpose();
    EXPECT_LT((db - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-6) << "t=" << t;
  }
}

TEST(So3, RotationCheck) {
  const Mat3 r = juggler::so3_exp<double>(Vec3(0.3, 0.2, -1.0));
  EXPECT_TRUE(juggler::is_rotation<double>(r, 1e-12));
  Mat3 scaled = 1.001 * r;
  EXPECT_FALSE(juggler::is_rotation<double>(scaled, 1e-9));
  Mat3 reflected = r;
  reflected.col(2) *= -1;
  EXPECT_FALSE(juggler::is_rotation<double>(reflected, 1e-9));
  Mat3 nan = r;
  nan(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(juggler::is_rotation<double>(nan, 1e-9));
  Mat3 inf = r;
  inf(0, 2) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(juggler::is_rotation<double>(inf, 1e-9));
  // log of garbage does not crash; it gives a non-finite or some vector, never UB
  const Vec3 l = juggler::so3_log(nan);
  EXPECT_FALSE(l.allFinite());
}

}  // namespace
