// Tests of juggler::Jet: every function's derivative against its analytic form and
// against central differences, and Jets inside Eigen expressions.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include <Eigen/Geometry>

#include "juggler/core/types.h"
#include "juggler/core/jet.h"

namespace {

using juggler::Jet;
using J1 = Jet<double, 1>;
using J2 = Jet<double, 2>;
using J3 = Jet<double, 3>;

// Central difference of a scalar function of one variable.
double central(const std::function<double(double)>& f, double x) {
  const double h = 1e-6 * std::max(1.0, std::abs(x));
  return (f(x + h) - f(x - h)) / (2 * h);
}

struct UnaryCase {
  const char* name;
  std::function<J1(const J1&)> jf;
  std::function<double(double)> f;
  std::function<double(double)> df;  // analytic derivative
  double lo, hi;                     // sample range
};

TEST(Jet, UnaryDerivativesMatchAnalyticAndFiniteDifferences) {
  using std::acos;
  using std::asin;
  using std::atan;
  using std::cos;
  using std::exp;
  using std::log;
  using std::sin;
  using std::sqrt;
  using std::tan;
  using std::tanh;
  const std::vector<UnaryCase> cases = {
      {"sqrt", [](const J1& x) { return sqrt(x); }, [](double x) { return std::sqrt(x); },
       [](double x) { return 0.5 / std::sqrt(x); }, 0.1, 5},
      {"cbrt", [](const J1& x) { return cbrt(x); }, [](double x) { return std::cbrt(x); },
       [](double x) { return 1.0 / (3 * std::cbrt(x) * std::cbrt(x)); }, 0.1, 5},
      {"exp", [](const J1& x) { return exp(x); }, [](double x) { return std::exp(x); },
       [](double x) { return std::exp(x); }, -3, 3},
      {"expm1", [](const J1& x) { return expm1(x); }, [](double x) { return std::expm1(x); },
       [](double x) { return std::exp(x); }, -3, 3},
      {"log", [](const J1& x) { return log(x); }, [](double x) { return std::log(x); },
       [](double x) { return 1 / x; }, 0.1, 5},
      {"log10", [](const J1& x) { return log10(x); }, [](double x) { return std::log10(x); },
       [](double x) { return 1 / (x * std::log(10.0)); }, 0.1, 5},
      {"log1p", [](const J1& x) { return log1p(x); }, [](double x) { return std::log1p(x); },
       [](double x) { return 1 / (1 + x); }, -0.5, 5},
      {"sin", [](const J1& x) { return sin(x); }, [](double x) { return std::sin(x); },
       [](double x) { return std::cos(x); }, -4, 4},
      {"cos", [](const J1& x) { return cos(x); }, [](double x) { return std::cos(x); },
       [](double x) { return -std::sin(x); }, -4, 4},
      {"tan", [](const J1& x) { return tan(x); }, [](double x) { return std::tan(x); },
       [](double x) { return 1 / (std::cos(x) * std::cos(x)); }, -1.2, 1.2},
      {"asin", [](const J1& x) { return asin(x); }, [](double x) { return std::asin(x); },
       [](double x) { return 1 / std::sqrt(1 - x * x); }, -0.9, 0.9},
      {"acos", [](const J1& x) { return acos(x); }, [](double x) { return std::acos(x); },
       [](double x) { return -1 / std::sqrt(1 - x * x); }, -0.9, 0.9},
      {"atan", [](const J1& x) { return atan(x); }, [](double x) { return std::atan(x); },
       [](double x) { return 1 / (1 + x * x); }, -4, 4},
      {"sinh", [](const J1& x) { return sinh(x); }, [](double x) { return std::sinh(x); },
       [](double x) { return std::cosh(x); }, -3, 3},
      {"cosh", [](const J1& x) { return cosh(x); }, [](double x) { return std::cosh(x); },
       [](double x) { return std::sinh(x); }, -3, 3},
      {"tanh", [](const J1& x) { return tanh(x); }, [](double x) { return std::tanh(x); },
       [](double x) { return 1 - std::tanh(x) * std::tanh(x); }, -3, 3},
      {"abs", [](const J1& x) { return abs(x); }, [](double x) { return std::abs(x); },
       [](double x) { return x < 0 ? -1.0 : 1.0; }, -3, 3},
      {"pow2.5", [](const J1& x) { return pow(x, 2.5); }, [](double x) { return std::pow(x, 2.5); },
       [](double x) { return 2.5 * std::pow(x, 1.5); }, 0.1, 3},
      {"pow_int", [](const J1& x) { return pow(x, -2); }, [](double x) { return std::pow(x, -2); },
       [](double x) { return -2 * std::pow(x, -3); }, 0.3, 3},
      {"3^x", [](const J1& x) { return pow(3.0, x); }, [](double x) { return std::pow(3.0, x); },
       [](double x) { return std::log(3.0) * std::pow(3.0, x); }, -2, 2},
      {"x^x", [](const J1& x) { return pow(x, x); }, [](double x) { return std::pow(x, x); },
       [](double x) { return std::pow(x, x) * (std::log(x) + 1); }, 0.2, 3},
      {"quotient", [](const J1& x) { return (x * x + 1.0) / (2.0 - x); },
       [](double x) { return (x * x + 1) / (2 - x); },
       [](double x) { return (2 * x * (2 - x) + (x * x + 1)) / ((2 - x) * (2 - x)); }, -1, 1.5},
      {"scalar/x", [](const J1& x) { return 3.0 / x - x / 4.0 + 1.0 - x; },
       [](double x) { return 3 / x - x / 4 + 1 - x; },
       [](double x) { return -3 / (x * x) - 0.25 - 1; }, 0.5, 3},
  };
  std::mt19937 rng(12345);
  for (const auto& c : cases) {
    std::uniform_real_distribution<double> u(c.lo, c.hi);
    for (int k = 0; k < 20; ++k) {
      const double x = u(rng);
      const J1 y = c.jf(J1(x, 0));
      const double d = c.df(x);
      EXPECT_NEAR(y.a, c.f(x), 1e-14 * (1 + std::abs(c.f(x)))) << c.name << " x=" << x;
      EXPECT_NEAR(y.v[0], d, 1e-13 * (1 + std::abs(d))) << c.name << " x=" << x;
      EXPECT_NEAR(y.v[0], central(c.f, x), 1e-6 * (1 + std::abs(d))) << c.name << " x=" << x;
    }
  }
}

TEST(Jet, BinaryFunctionsHaveBothPartials) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int k = 0; k < 50; ++k) {
    const double x = u(rng), y = u(rng);
    const J2 jx(x, 0), jy(y, 1);
    const J2 t = atan2(jy, jx);
    const double r2 = x * x + y * y;
    EXPECT_NEAR(t.a, std::atan2(y, x), 1e-15);
    EXPECT_NEAR(t.v[0], -y / r2, 1e-12);  // d/dx
    EXPECT_NEAR(t.v[1], x / r2, 1e-12);   // d/dy
    const J2 h = hypot(jx, jy);
    EXPECT_NEAR(h.a, std::hypot(x, y), 1e-15);
    EXPECT_NEAR(h.v[0], x / std::hypot(x, y), 1e-12);
    EXPECT_NEAR(h.v[1], y / std::hypot(x, y), 1e-12);
    // Mixed-constant overloads agree with the all-Jet ones.
    EXPECT_NEAR(atan2(jy, x).v[1], x / r2, 1e-12);
    EXPECT_NEAR(atan2(y, jx).v[0], -y / r2, 1e-12);
    EXPECT_NEAR(hypot(jx, y).v[0], x / std::hypot(x, y), 1e-12);
    // Jet^Jet.
    const double bx = std::abs(x) + 0.1;
    const J2 p = pow(J2(bx, 0), jy);
    EXPECT_NEAR(p.v[0], y * std::pow(bx, y - 1), 1e-10 * (1 + std::abs(p.v[0])));
    EXPECT_NEAR(p.v[1], std::log(bx) * std::pow(bx, y), 1e-10 * (1 + std::abs(p.v[1])));
    // Product and quotient rules.
    const J2 q = jx * jy / (jx * jx + 1.0);
    EXPECT_NEAR(q.v[0], y * (1 - x * x) / ((x * x + 1) * (x * x + 1)), 1e-12);
    EXPECT_NEAR(q.v[1], x / (x * x + 1), 1e-12);
  }
}

TEST(Jet, PowEdgeCasesAtZero) {
  EXPECT_EQ(pow(J1(0.0, 0), 0.0).a, 1.0);
  EXPECT_EQ(pow(J1(0.0, 0), 0.0).v[0], 0.0);
  EXPECT_EQ(pow(J1(0.0, 0), 2.0).a, 0.0);
  EXPECT_EQ(pow(J1(0.0, 0), 2.0).v[0], 0.0);
  EXPECT_EQ(pow(J1(0.0, 0), 1.0).v[0], 1.0);
  EXPECT_EQ(pow(0.0, J1(2.0, 0)).v[0], 0.0);
  EXPECT_EQ(pow(J1(0.0, 0), J1(2.0, 0)).a, 0.0);
  EXPECT_TRUE(std::isfinite(pow(J1(0.0, 0), J1(2.0, 0)).v[0]));
}

TEST(Jet, CompoundAssignmentMatchesBinaryOperators) {
  J2 x(1.5, 0), y(-0.7, 1);
  J2 z = x;
  z *= y;
  z += x;
  z -= 2.0;
  z /= y;
  z *= 3.0;
  z /= 2.0;
  z += 1.0;
  z -= y;
  const J2 ref = ((x * y + x - 2.0) / y) * 3.0 / 2.0 + 1.0 - y;
  EXPECT_DOUBLE_EQ(z.a, ref.a);
  EXPECT_NEAR((z.v - ref.v).norm(), 0.0, 1e-14);
}

TEST(Jet, ComparisonsUseTheValueAndClassificationSeesDerivatives) {
  const J2 x(1.0, 0), y(2.0, 1);
  EXPECT_TRUE(x < y);
  EXPECT_TRUE(x <= 1.0);
  EXPECT_TRUE(2.0 > x);
  EXPECT_TRUE(x == J2(1.0, 1));  // value only
  EXPECT_TRUE(x != y);
  EXPECT_TRUE(isfinite(x));
  J2 bad = x;
  bad.v[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(isfinite(bad));
  EXPECT_TRUE(isnan(bad));
  EXPECT_FALSE(isinf(bad));
  const J1 s = sqrt(J1(0.0, 0));  // derivative of sqrt at 0 is infinite
  EXPECT_EQ(s.a, 0.0);
  EXPECT_TRUE(isinf(s));
  EXPECT_EQ(juggler::value_of(2.5), 2.5);
  EXPECT_EQ(juggler::value_of(x), 1.0);
}

// Jets inside Eigen: cross product, norm, a double matrix times a Jet vector, quaternion.
TEST(Jet, EigenExpressionsGiveTheRightJacobians) {
  using V3J = juggler::Vec3T<J3>;
  const juggler::Vec3 p(0.3, -1.2, 0.8), q(1.1, 0.4, -0.5);
  V3J pj;
  for (int i = 0; i < 3; ++i) pj[i] = J3(p[i], i);
  const V3J qj = q.cast<J3>();

  // d(p x q)/dp = -[q]x
  const V3J c = pj.cross(qj);
  juggler::Mat3 qx;
  qx << 0, -q.z(), q.y(), q.z(), 0, -q.x(), -q.y(), q.x(), 0;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(c[i].a, p.cross(q)[i], 1e-15);
    EXPECT_NEAR((c[i].v - (-qx.row(i).transpose())).norm(), 0, 1e-15);
  }
  // d|p|/dp = p^T/|p|
  const J3 n = pj.norm();
  EXPECT_NEAR(n.a, p.norm(), 1e-15);
  EXPECT_NEAR((n.v - p / p.norm()).norm(), 0, 1e-15);
  EXPECT_NEAR(pj.squaredNorm().a, p.squaredNorm(), 1e-15);
  EXPECT_NEAR(pj.dot(qj).v[1], q[1], 1e-15);

  // Mixed scalar types: double matrix * Jet vector, Jet vector * double.
  juggler::Mat3 A;
  A << 1, 2, 3, -1, 0.5, 2, 0, -3, 1;
  const V3J Ap = A * pj;
  const V3J Ap2 = (pj * 2.0) + A.cast<J3>() * pj - pj * 2.0;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(Ap[i].a, (A * p)[i], 1e-15);
    EXPECT_NEAR((Ap[i].v - A.row(i).transpose()).norm(), 0, 1e-15);
    EXPECT_NEAR((Ap2[i].v - A.row(i).transpose()).norm(), 0, 1e-14);
  }
  // Quaternion of a rotation about z by a Jet angle: d(R p)/dtheta = e_z x (R p).
  const J3 theta(0.7, 0);
  const Eigen::Quaternion<J3> rq(Eigen::AngleAxis<J3>(theta, V3J::UnitZ()));
  const V3J rp = rq * qj;
  const juggler::Vec3 rpd = Eigen::AngleAxisd(0.7, juggler::Vec3::UnitZ()) * q;
  const juggler::Vec3 drp = juggler::Vec3::UnitZ().cross(rpd);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(rp[i].a, rpd[i], 1e-15);
    EXPECT_NEAR(rp[i].v[0], drp[i], 1e-14);
  }
  const Eigen::Matrix<J3, 3, 3> R = rq.toRotationMatrix();
  EXPECT_NEAR((R.transpose() * R).trace().a, 3.0, 1e-14);
}

// A Jet-valued ballistic step (the shape of the flight models that will use Jets):
// the Jacobian matches central differences.
template <typename S>
juggler::Vec3T<S> drag_accel(const juggler::Vec3T<S>& v, double kd) {
  using std::sqrt;
  const S speed = v.norm();
  juggler::Vec3T<S> acc = -kd * speed * v;
  acc.z() -= S(juggler::kGravity);
  return acc;
}

TEST(Jet, DragAccelerationJacobianMatchesFiniteDifferences) {
  const juggler::Vec3 v(1.65, -0.2, 0.05);
  juggler::Vec3T<J3> vj;
  for (int i = 0; i < 3; ++i) vj[i] = J3(v[i], i);
  const auto aj = drag_accel<J3>(vj, 0.12828);
  for (int j = 0; j < 3; ++j) {
    juggler::Vec3 vp = v, vm = v;
    vp[j] += 1e-6;
    vm[j] -= 1e-6;
    const juggler::Vec3 fd = (drag_accel<double>(vp, 0.12828) - drag_accel<double>(vm, 0.12828)) / 2e-6;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(aj[i].v[j], fd[i], 1e-8);
  }
}

}  // namespace
