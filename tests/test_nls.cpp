// Unit tests of juggler::nls::LevenbergMarquardt: known minima (Rosenbrock, More-Garbow-
// Hillstrom problems), the three Jacobian modes, failures, non-finite input, zero-residual
// and rank-deficient problems, bounds, option validation, and no allocation in a solve;
// robust losses (definitions, the SciPy and Ceres conventions, Triggs' correction, robust
// fits against closed-form conditions and against SciPy's least_squares) and the parameter
// covariance (closed forms, rank deficiency, statuses), both without allocation.
// tests/test_nls_plain.cpp runs this file again with the plain-Eigen column kernels.
#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <Eigen/SVD>

#include "alloc_counter.h"
#include "juggler/nls/levenberg_marquardt.h"
#include "juggler/viz/spawn.h"
#include "nist_problems.h"

namespace {

using juggler::nls::JacobianMode;
using juggler::nls::LevenbergMarquardt;
using juggler::nls::LmOptions;
using juggler::nls::LmStatus;

struct Rosenbrock {
  static constexpr int NUM_PARAMETERS = 2, NUM_RESIDUALS = 2;
  template <typename T> bool operator()(const T* x, T* r) const {
    r[0] = 10.0 * (x[1] - x[0] * x[0]);
    r[1] = 1.0 - x[0];
    return true;
  }
};
// The same with an analytic Jacobian only (column-major).
struct RosenbrockAnalytic {
  static constexpr int NUM_PARAMETERS = 2, NUM_RESIDUALS = 2;
  bool operator()(const double* x, double* r, double* J) const {
    r[0] = 10.0 * (x[1] - x[0] * x[0]);
    r[1] = 1.0 - x[0];
    if (J) { J[0] = -20.0 * x[0]; J[1] = -1.0; J[2] = 10.0; J[3] = 0.0; }
    return true;
  }
};
// MGH 7: helical valley, minimum 0 at (1, 0, 0).
struct HelicalValley {
  static constexpr int NUM_PARAMETERS = 3, NUM_RESIDUALS = 3;
  template <typename T> bool operator()(const T* x, T* r) const {
    using std::atan2;
    using std::sqrt;
    const double pi2 = 2.0 * 3.14159265358979323846;
    T theta = atan2(x[1], x[0]) / pi2;
    if (theta < 0.0) theta += 1.0;  // MGH's arctan(x2/x1)/2pi branch (x1 > 0 near the minimum)
    r[0] = 10.0 * (x[2] - 10.0 * theta);
    r[1] = 10.0 * (sqrt(x[0] * x[0] + x[1] * x[1]) - 1.0);
    r[2] = x[2];
    return true;
  }
};
// MGH 13: Powell singular, minimum 0 at the origin with a singular Jacobian there.
struct PowellSingular {
  static constexpr int NUM_PARAMETERS = 4, NUM_RESIDUALS = 4;
  template <typename T> bool operator()(const T* x, T* r) const {
    r[0] = x[0] + 10.0 * x[1];
    r[1] = std::sqrt(5.0) * (x[2] - x[3]);
    r[2] = (x[1] - 2.0 * x[2]) * (x[1] - 2.0 * x[2]);
    r[3] = std::sqrt(10.0) * (x[0] - x[3]) * (x[0] - x[3]);
    return true;
  }
};
// MGH 4: Brown badly scaled, minimum 0 at (1e6, 2e-6).
struct BrownBadlyScaled {
  static constexpr int NUM_PARAMETERS = 2, NUM_RESIDUALS = 3;
  template <typename T> bool operator()(const T* x, T* r) const {
    r[0] = x[0] - 1e6;
    r[1] = x[1] - 2e-6;
    r[2] = x[0] * x[1] - 2.0;
    return true;
  }
};
// MGH 10: Meyer (a hard, badly scaled exponential fit), cost 87.9458 at the minimum.
struct Meyer {
  static constexpr int NUM_PARAMETERS = 3, NUM_RESIDUALS = 16;
  template <typename T> bool operator()(const T* x, T* r) const {
    using std::exp;
    static const double y[16] = {34780, 28610, 23650, 19630, 16370, 13720, 11540, 9744,
                                 8261,  7030,  6005,  5147,  4427,  3820,  3307,  2872};
    for (int i = 0; i < 16; ++i) {
      const double t = 45.0 + 5.0 * (i + 1);
      r[i] = x[0] * exp(x[1] / (t + x[2])) - y[i];
    }
    return true;
  }
};

TEST(LevenbergMarquardt, RosenbrockReachesItsMinimum) {
  LevenbergMarquardt<Rosenbrock> solver;
  Eigen::Vector2d x(-1.2, 1.0);
  const auto s = solver.solve(Rosenbrock{}, x);
  EXPECT_TRUE(juggler::nls::is_ok(s.status)) << to_string(s.status);
  // The step criterion (step_tolerance 1e-10, relative) stops within ~1e-10 of the minimum.
  EXPECT_NEAR(x[0], 1.0, 1e-10);
  EXPECT_NEAR(x[1], 1.0, 1e-10);
  EXPECT_LT(s.final_cost, 1e-20);
  EXPECT_DOUBLE_EQ(s.initial_cost, 0.5 * (4.4 * 4.4 + 2.2 * 2.2));
  EXPECT_GT(s.iterations, 0);
}

TEST(LevenbergMarquardt, MoreGarbowHillstromProblems) {
  {
    LevenbergMarquardt<HelicalValley> solver;
    Eigen::Vector3d x(-1, 0, 0);
    const auto s = solver.solve(HelicalValley{}, x);
    EXPECT_TRUE(juggler::nls::is_ok(s.status)) << to_string(s.status);
    EXPECT_NEAR((x - Eigen::Vector3d(1, 0, 0)).norm(), 0, 1e-9);
  }
  {
    LevenbergMarquardt<PowellSingular> solver;
    Eigen::Vector4d x(3, -1, 0, 1);
    const auto s = solver.solve(PowellSingular{}, x);
    EXPECT_TRUE(juggler::nls::usable(s.status)) << to_string(s.status);
    EXPECT_LT(s.final_cost, 1e-20);
    EXPECT_LT(x.norm(), 1e-4);  // singular at the solution: linear convergence only
  }
  {
    LevenbergMarquardt<BrownBadlyScaled> solver;
    Eigen::Vector2d x(1, 1);
    const auto s = solver.solve(BrownBadlyScaled{}, x);
    EXPECT_TRUE(juggler::nls::is_ok(s.status)) << to_string(s.status);
    EXPECT_NEAR(x[0] / 1e6, 1.0, 1e-10);
    EXPECT_NEAR(x[1] / 2e-6, 1.0, 1e-10);
  }
  {
    LevenbergMarquardt<Meyer> solver;
    Eigen::Vector3d x(0.02, 4000, 250);
    const auto s = solver.solve(Meyer{}, x);
    EXPECT_TRUE(juggler::nls::is_ok(s.status)) << to_string(s.status);
    EXPECT_NEAR(2.0 * s.final_cost, 87.9458, 1e-3);  // MGH: f = 87.9458...
  }
}

TEST(LevenbergMarquardt, ThreeJacobianModesAgree) {
  // At a fixed point the Jacobians agree; from the same start the solves agree.
  const Eigen::Vector2d x0(-1.2, 1.0);
  Eigen::Vector2d xa = x0, xd = x0, xc = x0;
  LmOptions o;
  o.jacobian = JacobianMode::kAutoDiff;
  LevenbergMarquardt<Rosenbrock> ad(o);
  o.jacobian = JacobianMode::kCentralDifference;
  LevenbergMarquardt<Rosenbrock> cd(o);
  LevenbergMarquardt<RosenbrockAnalytic> an;  // kAutomatic -> analytic
  const auto sa = an.solve(RosenbrockAnalytic{}, xa);
  const auto sd = ad.solve(Rosenbrock{}, xd);
  const auto sc = cd.solve(Rosenbrock{}, xc);
  EXPECT_TRUE(juggler::nls::is_ok(sa.status));
  EXPECT_TRUE(juggler::nls::is_ok(sd.status));
  EXPECT_TRUE(juggler::nls::is_ok(sc.status));
  EXPECT_NEAR((xa - xd).norm(), 0, 1e-12);
  EXPECT_NEAR((xa - xc).norm(), 0, 1e-8);
  EXPECT_EQ(sa.iterations, sd.iterations);  // identical Jacobians: identical path

  juggler::nls::JacobianEvaluator<Rosenbrock> ev;
  ev.resize(2, 2);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int k = 0; k < 20; ++k) {
    const double x[2] = {u(rng), u(rng)};
    double r1[2], r2[2], Ja[4], Jd[4], Jc[4];
    RosenbrockAnalytic{}(x, r1, Ja);
    ASSERT_TRUE(ev.jacobian(Rosenbrock{}, JacobianMode::kAutoDiff, x, 2, 2, r2, Jd));
    ASSERT_TRUE(ev.jacobian(Rosenbrock{}, JacobianMode::kCentralDifference, x, 2, 2, r2, Jc));
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(Ja[i], Jd[i], 1e-14);
      EXPECT_NEAR(Ja[i], Jc[i], 1e-8 * (1 + std::abs(Ja[i])));
    }
  }
  // Asking for a mode the functor lacks is a setup error with a message.
  LmOptions bad;
  bad.jacobian = JacobianMode::kAutoDiff;
  EXPECT_THROW(LevenbergMarquardt<RosenbrockAnalytic>{bad}, std::invalid_argument);
}

// Fails on every call after the first `good` calls.
struct FailsAfter {
  static constexpr int NUM_PARAMETERS = 2, NUM_RESIDUALS = 2;
  int good;
  mutable int calls = 0;
  template <typename T> bool operator()(const T* x, T* r) const {
    if (++calls > good) return false;
    return Rosenbrock{}(x, r);
  }
};
// Undefined for x0 < 0.5 (a domain the path from the start would cross).
struct Domain {
  static constexpr int NUM_PARAMETERS = 1, NUM_RESIDUALS = 2;
  template <typename T> bool operator()(const T* x, T* r) const {
    using std::sqrt;
    if (x[0] < 0.5) return false;
    r[0] = sqrt(x[0]) - 1.5;  // minimum at x = 2.25
    r[1] = 0.1 * (x[0] - 2.25);
    return true;
  }
};

TEST(LevenbergMarquardt, ResidualFailureIsHonoured) {
  {
    FailsAfter f{3};
    LevenbergMarquardt<FailsAfter> solver;
    Eigen::Vector2d x(-1.2, 1.0);
    const auto s = solver.solve(f, x);
    EXPECT_EQ(s.status, LmStatus::kResidualFailed);
    // The returned cost describes the returned point.
    double r[2];
    Rosenbrock{}(x.data(), r);
    EXPECT_NEAR(s.final_cost, 0.5 * (r[0] * r[0] + r[1] * r[1]), 1e-12 * (1 + s.final_cost));
    EXPECT_LE(s.final_cost, s.initial_cost);
  }
  {
    FailsAfter f{0};  // fails at the start
    LevenbergMarquardt<FailsAfter> solver;
    Eigen::Vector2d x(-1.2, 1.0);
    EXPECT_EQ(solver.solve(f, x).status, LmStatus::kResidualFailed);
  }
  {
    // Trial points in the failing region are rejected; the solve goes around them.
    LevenbergMarquardt<Domain> solver;
    Eigen::Matrix<double, 1, 1> x(0.6);
    const auto s = solver.solve(Domain{}, x);
    EXPECT_TRUE(juggler::nls::is_ok(s.status)) << to_string(s.status);
    EXPECT_NEAR(x[0], 2.25, 1e-9);
  }
}

struct NanAt {
  static constexpr int NUM_PARAMETERS = 2, NUM_RESIDUALS = 2;
  template <typename T> bool operator()(const T* x, T* r) const {
    Rosenbrock{}(x, r);
    if (x[0] > 5.0) r[0] = r[0] * std::numeric_limits<double>::quiet_NaN();
    return true;
  }
};

TEST(LevenbergMarquardt, NonFiniteInputAndValues) {
  LevenbergMarquardt<Rosenbrock> solver;
  Eigen::Vector2d x(std::numeric_limits<double>::quiet_NaN(), 1.0);
  auto s = solver.solve(Rosenbrock{}, x);
  EXPECT_EQ(s.status, LmStatus::kInvalidInput);
  x << std::numeric_limits<double>::infinity(), 1.0;
  EXPECT_EQ(solver.solve(Rosenbrock{}, x).status, LmStatus::kInvalidInput);
  // A NaN residual at the start.
  LevenbergMarquardt<NanAt> nsolver;
  Eigen::Vector2d xn(6.0, 1.0);
  EXPECT_EQ(nsolver.solve(NanAt{}, xn).status, LmStatus::kNonFinite);
  // NaN residuals at some trial points only: rejected like a failure, solve converges.
  xn << -1.2, 1.0;
  s = nsolver.solve(NanAt{}, xn);
  EXPECT_TRUE(juggler::nls::is_ok(s.status)) << to_string(s.status);
  EXPECT_NEAR(xn[0], 1.0, 1e-10);
}

// Zero-residual and rank-deficient: r = (x0 x1 - 1, 2 (x0 x1 - 1)), J rank 1 everywhere.
struct RankOne {
  static constexpr int NUM_PARAMETERS = 2, NUM_RESIDUALS = 2;
  template <typename T> bool operator()(const T* x, T* r) const {
    r[0] = x[0] * x[1] - 1.0;
    r[1] = 2.0 * (x[0] * x[1] - 1.0);
    return true;
  }
};
// Linear with a zero column and a non-zero optimum cost: r = A x - b, A(:,2) = 0.
struct ZeroColumn {
  static constexpr int NUM_PARAMETERS = 2, NUM_RESIDUALS = 3;
  template <typename T> bool operator()(const T* x, T* r) const {
    r[0] = x[0] - 1.0;
    r[1] = 2.0 * x[0] - 1.0;
    r[2] = 0.0 * x[1] + 0.5;
    return true;
  }
};

TEST(LevenbergMarquardt, ZeroResidualAndRankDeficient) {
  {
    LevenbergMarquardt<Rosenbrock> solver;
    Eigen::Vector2d x(1.0, 1.0);  // start at the zero-residual solution
    const auto s = solver.solve(Rosenbrock{}, x);
    EXPECT_EQ(s.status, LmStatus::kOk);
    EXPECT_EQ(s.converged_by, juggler::nls::LmCriterion::kGradient);
    EXPECT_EQ(s.iterations, 0);
    EXPECT_EQ(s.final_cost, 0.0);
  }
  {
    LevenbergMarquardt<RankOne> solver;
    Eigen::Vector2d x(3.0, 2.0);
    const auto s = solver.solve(RankOne{}, x);
    EXPECT_TRUE(juggler::nls::is_ok(s.status)) << to_string(s.status);
    EXPECT_NEAR(x[0] * x[1], 1.0, 1e-9);
  }
  {
    LevenbergMarquardt<ZeroColumn> solver;
    Eigen::Vector2d x(0.0, 7.0);
    const auto s = solver.solve(ZeroColumn{}, x);
    EXPECT_TRUE(juggler::nls::is_ok(s.status)) << to_string(s.status);
    EXPECT_NEAR(x[0], 0.6, 1e-12);  // least squares of (x-1, 2x-1)
    EXPECT_DOUBLE_EQ(x[1], 7.0);    // undetermined parameter left alone
    EXPECT_NEAR(2.0 * s.final_cost, 0.2 + 0.25, 1e-12);
  }
}

// Dense linear least squares r = A x - b of any size (analytic Jacobian, dynamic sizes):
// the solver's QR (reflectors applied in pairs, with single-reflector steps for the last
// column, short columns and zero columns) must reproduce Eigen's least-squares solution.
struct DenseLinear {
  static constexpr int NUM_PARAMETERS = Eigen::Dynamic, NUM_RESIDUALS = Eigen::Dynamic;
  const Eigen::MatrixXd* A = nullptr;
  const Eigen::VectorXd* b = nullptr;
  int NumParameters() const { return static_cast<int>(A->cols()); }
  int NumResiduals() const { return static_cast<int>(A->rows()); }
  bool operator()(const double* x, double* r, double* J) const {
    const Eigen::Map<const Eigen::VectorXd> xv(x, A->cols());
    Eigen::Map<Eigen::VectorXd>(r, A->rows()) = *A * xv - *b;
    if (J) Eigen::Map<Eigen::MatrixXd>(J, A->rows(), A->cols()) = *A;
    return true;
  }
};

TEST(LevenbergMarquardt, QrMatchesEigenLeastSquaresForEverySize) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  int cases = 0;
  for (int n = 1; n <= 10; ++n) {
    for (int extra : {0, 1, 2, 3, 40}) {
      for (int zero_col : {-1, 0, 1, n - 1}) {
        if (n == 1 && zero_col >= 0) continue;  // no column left to fit
        // Square and rank deficient: the unpivoted QR leaves a zero pivot whose row still
        // carries residual, and only the gradient criterion can stop (a known limitation).
        if (extra == 0 && zero_col >= 0) continue;
        const int m = n + extra;
        Eigen::MatrixXd A(m, n);
        for (int i = 0; i < m; ++i)
          for (int j = 0; j < n; ++j) A(i, j) = normal(rng) * std::pow(10.0, j % 3);  // uneven scales
        if (zero_col >= 0) A.col(zero_col).setZero();
        Eigen::VectorXd b(m);
        for (int i = 0; i < m; ++i) b[i] = normal(rng);
        // Reference: Eigen's QR on the non-zero columns; the zero column's parameter stays.
        Eigen::MatrixXd Ar(m, zero_col >= 0 ? n - 1 : n);
        for (int j = 0, c = 0; j < n; ++j)
          if (j != zero_col) Ar.col(c++) = A.col(j);
        Eigen::VectorXd ref_r = Ar.colPivHouseholderQr().solve(b);
        Eigen::VectorXd ref(n);
        for (int j = 0, c = 0; j < n; ++j) ref[j] = j == zero_col ? 0.5 : ref_r[c++];
        DenseLinear f{&A, &b};
        LevenbergMarquardt<DenseLinear> solver;
        Eigen::VectorXd x = Eigen::VectorXd::Constant(n, 0.5);
        const auto s = solver.solve(f, x);
        EXPECT_TRUE(juggler::nls::is_ok(s.status)) << "n " << n << " m " << m << " zero " << zero_col << ": "
                                                       << to_string(s.status);
        EXPECT_LE((x - ref).norm(), 1e-10 * ref.norm()) << "n " << n << " m " << m << " zero " << zero_col;
        if (zero_col >= 0) {
          EXPECT_EQ(x[zero_col], 0.5);
        }
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, 158);
}

TEST(LevenbergMarquardt, BoxBounds) {
  LevenbergMarquardt<Rosenbrock> solver;
  solver.set_bounds(Eigen::Vector2d(-5, -5), Eigen::Vector2d(0.5, 5));
  Eigen::Vector2d x(-1.2, 1.0);
  const auto s = solver.solve(Rosenbrock{}, x);
  EXPECT_TRUE(juggler::nls::is_ok(s.status)) << to_string(s.status);
  EXPECT_DOUBLE_EQ(x[0], 0.5);  // the bound is active
  EXPECT_NEAR(x[1], 0.25, 1e-10);
  EXPECT_THROW(solver.set_bounds(Eigen::Vector2d(1, 0), Eigen::Vector2d(0, 1)), std::invalid_argument);
}

TEST(LevenbergMarquardt, OptionValidationNamesTheField) {
  LmOptions o;
  o.max_iterations = 0;
  try {
    o.validate();
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_iterations"), std::string::npos);
  }
  o = LmOptions();
  o.initial_damping = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = LmOptions();
  o.step_tolerance = -1;
  EXPECT_THROW(LevenbergMarquardt<Rosenbrock>{o}, std::invalid_argument);
  EXPECT_NO_THROW(LmOptions().validate());
  EXPECT_STREQ(to_string(LmStatus::kOk), "converged");
  EXPECT_STREQ(to_string(juggler::nls::LmCriterion::kStep), "step");
}

// The shape of the impact solver's problem: 3 unknowns, 3 residuals, a smooth nonlinear map.
struct Ballistic {
  static constexpr int NUM_PARAMETERS = 3, NUM_RESIDUALS = 3;
  Eigen::Vector3d target;
  template <typename T> bool operator()(const T* v, T* r) const {
    // Drag-affected flight, explicit Euler over 50 steps: p(T) - target.
    using std::sqrt;
    T p[3] = {T(0.0), T(0.0), T(0.0)}, w[3] = {v[0], v[1], v[2]};
    const double dt = 0.01, kd = 0.12828;
    for (int k = 0; k < 50; ++k) {
      const T s = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
      for (int i = 0; i < 3; ++i) p[i] += dt * w[i];
      for (int i = 0; i < 3; ++i) w[i] -= dt * kd * s * w[i];
      w[2] -= dt * 9.81;
    }
    for (int i = 0; i < 3; ++i) r[i] = p[i] - target[i];
    return true;
  }
};

TEST(LevenbergMarquardt, FixedSizeSolveAllocatesNothing) {
  LevenbergMarquardt<Ballistic> solver;  // workspace, reused
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int k = 0; k < 20; ++k) {
    Ballistic f{Eigen::Vector3d(0.7 + u(rng), u(rng), 0.1 + u(rng))};
    Eigen::Vector3d x(1.0, 0.0, 2.0);
    juggler::nls::LmSummary s;
    {
      juggler::test::AllocationCounter counter;
      Eigen::internal::set_is_malloc_allowed(false);
      s = solver.solve(f, x);
      Eigen::internal::set_is_malloc_allowed(true);
      EXPECT_EQ(counter.count(), 0u);
    }
    EXPECT_TRUE(juggler::nls::is_ok(s.status)) << to_string(s.status);
    double r[3];
    f(x.data(), r);
    EXPECT_LT(Eigen::Vector3d(r[0], r[1], r[2]).norm(), 1e-9);  // metres
  }
}

// Bounded-dynamic sizes: no heap either.
struct BoundedLine {
  static constexpr int NUM_PARAMETERS = 2, NUM_RESIDUALS = Eigen::Dynamic, MAX_RESIDUALS = 16;
  int m = 10;
  int NumResiduals() const { return m; }
  template <typename T> bool operator()(const T* x, T* r) const {
    using std::exp;
    for (int i = 0; i < m; ++i) r[i] = x[0] * exp(x[1] * (0.1 * i)) - 2.0 * std::exp(-0.3 * (0.1 * i));
    return true;
  }
};

TEST(LevenbergMarquardt, BoundedDynamicSolveAllocatesNothing) {
  LevenbergMarquardt<BoundedLine> solver;
  Eigen::Vector2d x(1.0, 0.0);
  juggler::nls::LmSummary s;
  {
    juggler::test::AllocationCounter counter;
    Eigen::internal::set_is_malloc_allowed(false);
    s = solver.solve(BoundedLine{}, x);
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(counter.count(), 0u);
  }
  EXPECT_TRUE(juggler::nls::is_ok(s.status));
  EXPECT_NEAR(x[0], 2.0, 1e-10);
  EXPECT_NEAR(x[1], -0.3, 1e-10);
}

// ---- robust losses ---------------------------------------------------------------------------

using juggler::nls::CovarianceOptions;
using juggler::nls::CovarianceStatus;
using juggler::nls::LossKind;
using juggler::nls::RobustLoss;

TEST(RobustLoss, DefinitionsFollowSciPyAndCeres) {
  // Written out here from the two libraries' documentation, independently of the code:
  // SciPy least_squares: rho_C(s) = C^2 rho(s / C^2) with rho(z) of each loss;
  // Ceres: HuberLoss(a), SoftLOneLoss(a), CauchyLoss(a) with a = C, ArctanLoss(a) with a = C^2.
  auto scipy = [](LossKind k, double C, double s) {
    const double z = s / (C * C);
    double rho = z;
    switch (k) {
      case LossKind::kTrivial: rho = z; break;
      case LossKind::kHuber: rho = z <= 1 ? z : 2 * std::sqrt(z) - 1; break;
      case LossKind::kSoftL1: rho = 2 * (std::sqrt(1 + z) - 1); break;
      case LossKind::kCauchy: rho = std::log(1 + z); break;
      case LossKind::kArctan: rho = std::atan(z); break;
    }
    return C * C * rho;
  };
  auto ceres = [](LossKind k, double a, double s) {
    switch (k) {
      case LossKind::kHuber: return s > a * a ? 2 * a * std::sqrt(s) - a * a : s;
      case LossKind::kSoftL1: return 2 * a * a * (std::sqrt(1 + s / (a * a)) - 1);
      case LossKind::kCauchy: return a * a * std::log(1 + s / (a * a));
      case LossKind::kArctan: return a * std::atan(s / a);
      default: return s;
    }
  };
  for (LossKind k : {LossKind::kTrivial, LossKind::kHuber, LossKind::kSoftL1, LossKind::kCauchy, LossKind::kArctan}) {
    for (double C : {0.01, 0.3, 1.0, 7.0}) {
      const RobustLoss loss{k, C};
      const double a = k == LossKind::kArctan ? C * C : C;  // Ceres' parameter
      for (double s : {0.0, 1e-6, 0.01, 0.5, 1.0, 2.0, 49.0, 1e4}) {
        const auto v = juggler::nls::evaluate(loss, s);
        EXPECT_NEAR(v.rho, scipy(k, C, s), 1e-13 * (1 + std::abs(v.rho))) << to_string(k) << " C " << C << " s " << s;
        if (k != LossKind::kTrivial) {
          EXPECT_NEAR(v.rho, ceres(k, a, s), 1e-12 * (1 + std::abs(v.rho))) << to_string(k) << " C " << C << " s " << s;
        }
        // Derivatives against central differences, where the loss bends (z = s / C^2 in
        // [1e-3, 1e6]; away from Huber's kink at z = 1).
        const double z = s / (C * C);
        if (z >= 1e-3 && z <= 1e6 && !(k == LossKind::kHuber && std::abs(z - 1) < 1e-3)) {
          const double h = 1e-5 * s;
          const auto p = juggler::nls::evaluate(loss, s + h), m = juggler::nls::evaluate(loss, s - h);
          EXPECT_NEAR(v.d1, (p.rho - m.rho) / (2 * h), 1e-7 * (1 + std::abs(v.d1))) << to_string(k) << " s " << s;
          EXPECT_NEAR(v.d2, (p.d1 - m.d1) / (2 * h), 1e-4 * std::abs(v.d2) + 1e-12 / (C * C))
              << to_string(k) << " C " << C << " s " << s;
        }
        // Small residuals: every loss is the plain square to first order.
        if (s == 1e-6) {
          EXPECT_NEAR(v.d1, 1.0, 2e-6 / (C * C));
        }
      }
    }
  }
}

TEST(RobustLoss, TriggsCorrectionReproducesTheRobustModel) {
  // One block of 3 residuals, 4 parameters. The corrected r~, J~ must give the robust
  // cost's gradient rho' J^T r and Gauss-Newton Hessian J^T (rho' I + 2 rho'' r r^T) J
  // where rho'' > 0 (a convex loss, here rho = s + s^2 / 2), and Ceres' reweighting
  // sqrt(rho') where rho'' <= 0 (Cauchy).
  std::mt19937 rng(5);
  std::normal_distribution<double> nd;
  Eigen::Vector3d r;
  Eigen::Matrix<double, 3, 4> J;
  for (int i = 0; i < 3; ++i) r[i] = nd(rng);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 4; ++j) J(i, j) = nd(rng);
  const double s = r.squaredNorm();
  {
    const juggler::nls::LossValue rho{s + 0.5 * s * s, 1.0 + s, 1.0};
    const auto c = juggler::nls::detail::make_corrector(s, rho);
    const Eigen::Vector3d rt = c.residual_scaling * r;
    const Eigen::Matrix<double, 3, 4> Jt = c.sqrt_rho1 * (J - c.alpha_sq_norm * r * (r.transpose() * J));
    const Eigen::Vector4d g = rho.d1 * J.transpose() * r;
    const Eigen::Matrix4d H = J.transpose() * (rho.d1 * Eigen::Matrix3d::Identity() + 2 * rho.d2 * r * r.transpose()) * J;
    EXPECT_LT((Jt.transpose() * rt - g).norm(), 1e-12 * g.norm());
    EXPECT_LT((Jt.transpose() * Jt - H).norm(), 1e-12 * H.norm());
  }
  {
    const auto rho = juggler::nls::evaluate(RobustLoss{LossKind::kCauchy, 0.7}, s);
    ASSERT_LT(rho.d2, 0.0);
    const auto c = juggler::nls::detail::make_corrector(s, rho);
    EXPECT_DOUBLE_EQ(c.alpha_sq_norm, 0.0);
    EXPECT_DOUBLE_EQ(c.residual_scaling, std::sqrt(rho.d1));
    EXPECT_DOUBLE_EQ(c.sqrt_rho1, std::sqrt(rho.d1));
    // The in-place correction of a block does the same.
    Eigen::Vector3d rr = r;
    Eigen::Matrix<double, 3, 4> JJ = J;
    double scale[1], alpha[1];
    juggler::nls::detail::correct(RobustLoss{LossKind::kCauchy, 0.7}, rr.data(), JJ.data(), 3, 4, 3, scale, alpha);
    EXPECT_LT((rr - std::sqrt(rho.d1) * r).norm(), 1e-15);
    EXPECT_LT((JJ - std::sqrt(rho.d1) * J).norm(), 1e-14);
  }
}

// 1-D location with gross outliers: the robust estimate m solves sum_i psi(m - y_i) = 0,
// psi(r) = rho'(r^2) r (the M-estimator's condition, independent of the solver).
struct Location {
  static constexpr int NUM_PARAMETERS = 1, NUM_RESIDUALS = 12;
  const double* y;
  template <typename T> bool operator()(const T* m, T* r) const {
    for (int i = 0; i < 12; ++i) r[i] = m[0] - y[i];
    return true;
  }
};

TEST(RobustLoss, LocationEstimatesSatisfyTheirEstimatingEquation) {
  const double y[12] = {1.02, 0.97, 1.05, 0.99, 1.01, 0.96, 1.03, 0.98, 1.00, 1.04, 9.0, -7.5};
  for (LossKind k : {LossKind::kHuber, LossKind::kSoftL1, LossKind::kCauchy, LossKind::kArctan}) {
    LmOptions o;
    o.loss = RobustLoss{k, 0.05};
    LevenbergMarquardt<Location> solver(o);
    Eigen::Matrix<double, 1, 1> m(0.0);
    const auto s = solver.solve(Location{y}, m);
    EXPECT_TRUE(juggler::nls::is_ok(s.status)) << to_string(k) << ": " << to_string(s.status);
    double psi = 0, scale = 0;
    for (double yi : y) {
      const double ri = m[0] - yi;
      const double d1 = juggler::nls::evaluate(o.loss, ri * ri).d1;
      psi += d1 * ri;
      scale += d1;
    }
    // The estimating equation to the accuracy the function criterion implies (a relative
    // cost reduction of 1e-12 left: m within ~1e-7 of the root).
    EXPECT_LT(std::abs(psi) / scale, 1e-6) << to_string(k);
    EXPECT_NEAR(m[0], 1.005, 0.03) << to_string(k);  // the inliers' centre, the outliers ignored
    // The reported cost is the robust cost at m.
    double cost = 0;
    for (double yi : y) cost += 0.5 * juggler::nls::evaluate(o.loss, (m[0] - yi) * (m[0] - yi)).rho;
    EXPECT_NEAR(s.final_cost, cost, 1e-14 * cost);
    EXPECT_NEAR(solver.residuals()[10], m[0] - 9.0, 1e-15);  // the raw residuals
  }
  // The plain mean is dragged away by the outliers.
  LevenbergMarquardt<Location> plain;
  Eigen::Matrix<double, 1, 1> m(0.0);
  plain.solve(Location{y}, m);
  EXPECT_NEAR(m[0], (1.02 + 0.97 + 1.05 + 0.99 + 1.01 + 0.96 + 1.03 + 0.98 + 1.00 + 1.04 + 9.0 - 7.5) / 12, 1e-12);
}

// The ball-state estimator's shape: 3-D positions of 64 camera frames (bounded-dynamic,
// blocks of 3) fitted by p0 + v0 t + g t^2 / 2 (6 parameters), a few frames gross outliers.
struct BallTrack {
  static constexpr int NUM_PARAMETERS = 6, NUM_RESIDUALS = Eigen::Dynamic, MAX_RESIDUALS = 3 * 64;
  const double* t;      // frame times
  const double* p;      // measured positions, 3 per frame
  int frames = 64;
  int NumResiduals() const { return 3 * frames; }
  template <typename T> bool operator()(const T* x, T* r) const {
    const double g[3] = {0.0, 0.0, -9.81};
    for (int k = 0; k < frames; ++k)
      for (int i = 0; i < 3; ++i) r[3 * k + i] = x[i] + x[3 + i] * t[k] + 0.5 * g[i] * t[k] * t[k] - p[3 * k + i];
    return true;
  }
};

struct BallData {
  std::vector<double> t, p;
  Eigen::Matrix<double, 6, 1> truth;
  std::vector<int> outliers;
};
BallData ball_data(unsigned seed, int frames) {
  BallData d;
  d.truth << 0.1, -0.2, 1.0, 0.5, 0.3, 3.0;
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.002);  // 2 mm camera noise
  for (int k = 0; k < frames; ++k) {
    const double t = k / 120.0;
    d.t.push_back(t);
    const double g[3] = {0.0, 0.0, -9.81};
    for (int i = 0; i < 3; ++i) d.p.push_back(d.truth[i] + d.truth[3 + i] * t + 0.5 * g[i] * t * t + noise(rng));
  }
  for (int k : {7, 30, 51}) {  // three frames 0.3 m off (those within the track)
    if (k >= frames) continue;  // regression: frame 51 of a 40-frame track wrote past d.p (ASan)
    d.outliers.push_back(k);
    d.p[3 * k + 0] += 0.3;
    d.p[3 * k + 2] -= 0.3;
  }
  return d;
}

TEST(RobustLoss, BlockCauchyFitAndCovarianceAllocateNothing) {
  const BallData d = ball_data(3, 64);
  const BallTrack f{d.t.data(), d.p.data(), 64};
  LmOptions o;
  o.loss = RobustLoss{LossKind::kCauchy, 0.01};  // 1 cm
  o.loss_block_size = 3;
  LevenbergMarquardt<BallTrack> solver(o);
  LevenbergMarquardt<BallTrack>::ParameterVector x = LevenbergMarquardt<BallTrack>::ParameterVector::Zero();
  LevenbergMarquardt<BallTrack>::SquareMatrix cov, corr;
  juggler::nls::LmSummary s;
  juggler::nls::CovarianceResult c;
  Eigen::Matrix<double, 6, 1> sd;
  for (int pass = 0; pass < 2; ++pass) {  // the second pass reuses the workspace
    x.setZero();
    juggler::test::AllocationCounter counter;
    Eigen::internal::set_is_malloc_allowed(false);
    s = solver.solve(f, x);
    c = solver.covariance(cov);
    sd = juggler::nls::standard_deviations(cov);
    corr = juggler::nls::correlation(cov);
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(counter.count(), 0u);
  }
  EXPECT_TRUE(juggler::nls::is_ok(s.status)) << to_string(s.status);
  EXPECT_EQ(c.status, CovarianceStatus::kOk);
  EXPECT_EQ(c.rank, 6);
  // The outliers are ignored: the estimate is within a few standard errors of the truth
  // (inlier-only: sd(p0) ~ 0.5 mm, sd(v0) ~ 4 mm/s), whereas the plain fit is off by cm.
  for (int j = 0; j < 6; ++j) EXPECT_LT(std::abs(x[j] - d.truth[j]), 5 * sd[j] + 1e-4) << j;
  LevenbergMarquardt<BallTrack> plain;
  LevenbergMarquardt<BallTrack>::ParameterVector xp = LevenbergMarquardt<BallTrack>::ParameterVector::Zero();
  plain.solve(f, xp);
  EXPECT_GT(std::abs(xp[0] - d.truth[0]), 0.005);
  // Covariance: Ceres' definition with the corrected Jacobian, s2 (J^T W J)^-1 with
  // W = rho'(s_b) per frame and s2 = 2 cost / (m - n), from the closed form here.
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  double cost = 0;
  for (int k = 0; k < 64; ++k) {
    Eigen::Matrix<double, 3, 6> Jk = Eigen::Matrix<double, 3, 6>::Zero();
    Jk.leftCols<3>().setIdentity();
    Jk.rightCols<3>() = d.t[k] * Eigen::Matrix3d::Identity();
    Eigen::Vector3d rk;
    for (int i = 0; i < 3; ++i) rk[i] = solver.residuals()[3 * k + i];
    const auto v = juggler::nls::evaluate(o.loss, rk.squaredNorm());
    A += v.d1 * Jk.transpose() * Jk;
    cost += 0.5 * v.rho;
  }
  EXPECT_NEAR(cost, s.final_cost, 1e-12 * cost);
  const Eigen::Matrix<double, 6, 6> expected = (2 * cost / (192 - 6)) * A.ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
  EXPECT_NEAR(c.residual_variance, 2 * cost / (192 - 6), 1e-12 * c.residual_variance);
  EXPECT_LT((cov - expected).norm(), 1e-9 * expected.norm());
  for (int j = 0; j < 6; ++j) {
    EXPECT_NEAR(sd[j], std::sqrt(expected(j, j)), 1e-9 * sd[j]);
    EXPECT_DOUBLE_EQ(corr(j, j), 1.0);
  }
  EXPECT_NEAR(corr(0, 3), expected(0, 3) / std::sqrt(expected(0, 0) * expected(3, 3)), 1e-9);
  EXPECT_LT(corr(0, 3), -0.5);  // position and velocity of the same axis anti-correlate
}

// 9 parameters (p0, v0 and a constant acceleration), fixed sizes, Huber loss: no heap.
struct BallTrackAccel {
  static constexpr int NUM_PARAMETERS = 9, NUM_RESIDUALS = 3 * 40;
  const double* t;
  const double* p;
  template <typename T> bool operator()(const T* x, T* r) const {
    for (int k = 0; k < 40; ++k)
      for (int i = 0; i < 3; ++i)
        r[3 * k + i] = x[i] + x[3 + i] * t[k] + 0.5 * x[6 + i] * t[k] * t[k] - p[3 * k + i];
    return true;
  }
};

TEST(RobustLoss, FixedSizeHuberFitAndCovarianceAllocateNothing) {
  const BallData d = ball_data(9, 40);
  LmOptions o;
  o.loss = RobustLoss{LossKind::kHuber, 0.005};
  o.loss_block_size = 3;
  LevenbergMarquardt<BallTrackAccel> solver(o);
  Eigen::Matrix<double, 9, 1> x = Eigen::Matrix<double, 9, 1>::Zero();
  Eigen::Matrix<double, 9, 9> cov;
  juggler::nls::LmSummary s;
  juggler::nls::CovarianceResult c;
  {
    juggler::test::AllocationCounter counter;
    Eigen::internal::set_is_malloc_allowed(false);
    s = solver.solve(BallTrackAccel{d.t.data(), d.p.data()}, x);
    c = solver.covariance(cov);
    const auto sd = juggler::nls::standard_deviations(cov);
    const auto corr = juggler::nls::correlation(cov);
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(counter.count(), 0u);
    EXPECT_TRUE(sd.allFinite());
    EXPECT_TRUE(corr.allFinite());
  }
  EXPECT_TRUE(juggler::nls::is_ok(s.status)) << to_string(s.status);
  EXPECT_EQ(c.status, CovarianceStatus::kOk);
  EXPECT_NEAR(x[8], -9.81, 0.5);  // the fitted gravity
}

TEST(RobustLoss, BadBlockSizeAndOptionsAreReported) {
  LmOptions o;
  o.loss = RobustLoss{LossKind::kCauchy, 1.0};
  o.loss_block_size = 5;  // 12 residuals are not blocks of 5
  LevenbergMarquardt<Location> solver(o);
  const double y[12] = {};
  Eigen::Matrix<double, 1, 1> m(0.0);
  EXPECT_EQ(solver.solve(Location{y}, m).status, LmStatus::kInvalidInput);
  EXPECT_EQ(m[0], 0.0);
  o.loss_block_size = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.loss_block_size = 1;
  o.loss.scale = 0.0;
  try {
    o.validate();
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("LmOptions.loss.scale = 0"), std::string::npos) << e.what();
  }
  o.loss.scale = 1.0;
  o.loss.kind = static_cast<LossKind>(9);
  EXPECT_THROW(o.validate(), std::invalid_argument);
  EXPECT_STREQ(to_string(LossKind::kSoftL1), "soft_l1");
}

// ---- robust fit of Misra1a with gross outliers, and its SciPy peer ----------------------------

struct MisraFit {
  static constexpr int NUM_PARAMETERS = 2, NUM_RESIDUALS = 14;
  const double* x;
  const double* y;
  const double* w = nullptr;  // optional weights (0 drops a point)
  template <typename T> bool operator()(const T* b, T* r) const {
    using std::exp;
    for (int i = 0; i < 14; ++i) r[i] = (b[0] * (1.0 - exp(-b[1] * x[i])) - y[i]) * (w ? w[i] : 1.0);
    return true;
  }
};

struct RobustCase {
  juggler::nist::Problem p;
  std::vector<double> y;  // with the outliers
  int outlier[2];
};
// Misra1a with 2 of its 14 points (seeded) moved by 15..30 (150..300 times the residual
// standard deviation 0.10).
RobustCase misra_with_outliers() {
  RobustCase c{juggler::nist::parse_file(std::string(JUGGLER_DATA_DIR) + "/nist/Misra1a.dat", "Misra1a"),
               {}, {0, 0}};
  c.y = c.p.y;
  std::mt19937 rng(17);
  std::uniform_int_distribution<int> pick(0, 13);
  c.outlier[0] = pick(rng);
  do c.outlier[1] = pick(rng); while (c.outlier[1] == c.outlier[0]);
  std::uniform_real_distribution<double> magnitude(15.0, 30.0);
  std::bernoulli_distribution sign(0.5);
  for (int i : c.outlier) c.y[static_cast<size_t>(i)] += (sign(rng) ? 1.0 : -1.0) * magnitude(rng);
  return c;
}

constexpr double kMisraScale = 0.25;  // f_scale: ~2.4 residual sd, the Cauchy loss's usual tuning

Eigen::Vector2d robust_misra(const RobustCase& c, LossKind kind, double* cost = nullptr,
                             LmStatus* status = nullptr, bool to_the_floor = false) {
  LmOptions o;
  o.loss = RobustLoss{kind, kMisraScale};
  if (to_the_floor) {  // stop at the precision of the cost only, like the SciPy peer
    o.function_tolerance = 1e-16;
    o.step_tolerance = 1e-14;
  }
  LevenbergMarquardt<MisraFit> solver(o);
  Eigen::Vector2d b(c.p.start2[0], c.p.start2[1]);
  const auto s = solver.solve(MisraFit{c.p.x1.data(), c.y.data()}, b);
  if (cost) *cost = s.final_cost;
  if (status) *status = s.status;
  return b;
}

double max_rel_error(const Eigen::Vector2d& b, const std::vector<double>& ref) {
  return std::max(std::abs(b[0] / ref[0] - 1), std::abs(b[1] / ref[1] - 1));
}

TEST(RobustFit, CauchyRecoversMisra1aDespiteOutliers) {
  const RobustCase c = misra_with_outliers();
  // The plain loss misses the certified parameters by far more than 10 %.
  LevenbergMarquardt<MisraFit> plain;
  Eigen::Vector2d bp(c.p.start2[0], c.p.start2[1]);
  const auto sp = plain.solve(MisraFit{c.p.x1.data(), c.y.data()}, bp);
  const double plain_err = max_rel_error(bp, c.p.certified);
  EXPECT_GT(plain_err, 0.10);
  // The oracle: the fit of the 12 clean points alone.
  const std::vector<double> w = [&] {
    std::vector<double> v(14, 1.0);
    for (int i : c.outlier) v[static_cast<size_t>(i)] = 0.0;
    return v;
  }();
  LevenbergMarquardt<MisraFit> clean;
  Eigen::Vector2d bc(c.p.start2[0], c.p.start2[1]);
  clean.solve(MisraFit{c.p.x1.data(), c.y.data(), w.data()}, bc);
  LmStatus st;
  const Eigen::Vector2d cauchy = robust_misra(c, LossKind::kCauchy, nullptr, &st);
  EXPECT_TRUE(juggler::nls::is_ok(st)) << to_string(st);
  const Eigen::Vector2d soft = robust_misra(c, LossKind::kSoftL1);
  const double cauchy_err = max_rel_error(cauchy, c.p.certified), soft_err = max_rel_error(soft, c.p.certified);
  std::printf("Misra1a, outliers at points %d and %d, f_scale %.2f: max relative parameter error\n", c.outlier[0] + 1,
              c.outlier[1] + 1, kMisraScale);
  std::printf("  plain    %.3g %%  (%s, b1 = %.6g)\n", 100 * plain_err, to_string(sp.status), bp[0]);
  std::printf("  soft_l1  %.3g %%  (b = %.10g, %.10g)\n", 100 * soft_err, soft[0], soft[1]);
  std::printf("  cauchy   %.3g %%  (b = %.10g, %.10g)\n", 100 * cauchy_err, cauchy[0], cauchy[1]);
  std::printf("  12 clean points alone %.3g %%\n", 100 * max_rel_error(bc, c.p.certified));
  std::printf("RESULT robust_fit plain_err_pct=%.3g cauchy_err_pct=%.3g soft_l1_err_pct=%.3g\n", 100 * plain_err,
              100 * cauchy_err, 100 * soft_err);
  EXPECT_LT(cauchy_err, 0.01);
  // Cauchy ignores the outliers: it lands within 0.2 % of the clean-points fit.
  EXPECT_LT(std::abs(cauchy[0] / bc[0] - 1), 2e-3);
  EXPECT_LT(std::abs(cauchy[1] / bc[1] - 1), 2e-3);
  EXPECT_LT(soft_err, plain_err);  // soft-L1 bounds the outliers' pull without removing it
}

// Runs tests/scipy_robust_fit.py with /usr/bin/python3; false (and the reason) if SciPy is
// not available.
bool scipy_fit(const RobustCase& c, const char* loss, Eigen::Vector2d& b, double& cost, std::string& why) {
  if (access("/usr/bin/python3", X_OK) != 0) {
    why = "/usr/bin/python3 not found";
    return false;
  }
  const std::string data = std::string(JUGGLER_BINARY_DIR) + "/tests/scipy_robust_fit_" + std::to_string(getpid()) + ".txt";
  {
    std::ofstream out(data);
    out.precision(17);
    for (int i = 0; i < 14; ++i) out << c.p.x1[static_cast<size_t>(i)] << " " << c.y[static_cast<size_t>(i)] << "\n";
  }
  // An argument vector, no shell (docs/bad_input.md, "Outputs").
  const auto num = [](double x) {
    std::ostringstream o;
    o.precision(17);
    o << x;
    return o.str();
  };
  juggler::viz::RunOptions options;
  options.capture_output = true;
  const juggler::viz::RunResult run = juggler::viz::run_program({"/usr/bin/python3", std::string(JUGGLER_SOURCE_DIR) + "/tests/scipy_robust_fit.py",
                                               loss, num(kMisraScale), num(c.p.start2[0]), num(c.p.start2[1]), data},
                                              options);
  const std::string& out = run.output;
  std::remove(data.c_str());
  if (run.exit_code < 0 || run.exit_code == 2) {
    why = "SciPy not available (apt-get install python3-scipy): " + run.error + " " + out;
    return false;
  }
  std::istringstream is(out);
  if (run.exit_code != 0 || !(is >> b[0] >> b[1] >> cost)) {
    ADD_FAILURE() << "scipy_robust_fit.py failed: " << out;
    why = "failed";
    return false;
  }
  return true;
}

TEST(RobustFit, MatchesSciPyLeastSquares) {
  const RobustCase c = misra_with_outliers();
  for (const auto& [kind, name] : {std::pair<LossKind, const char*>{LossKind::kCauchy, "cauchy"},
                                   {LossKind::kSoftL1, "soft_l1"}, {LossKind::kHuber, "huber"},
                                   {LossKind::kArctan, "arctan"}}) {
    Eigen::Vector2d ref;
    double ref_cost = 0;
    std::string why;
    if (!scipy_fit(c, name, ref, ref_cost, why)) {
      if (why == "failed") return;
      GTEST_SKIP() << why;
    }
    // Both solvers run to the precision of the cost (SciPy: tolerances at machine
    // epsilon; ours: function_tolerance 1e-16): with the defaults ours stops when a relative
    // cost reduction of 1e-12 is left, ~1e-8 in these parameters.
    double cost = 0;
    const Eigen::Vector2d b = robust_misra(c, kind, &cost, nullptr, /*to_the_floor=*/true);
    std::printf("%-8s ours b = %.12g %.12g cost %.12g | scipy b = %.12g %.12g cost %.12g | rel diff %.2e\n", name, b[0],
                b[1], cost, ref[0], ref[1], ref_cost, max_rel_error(b, {ref[0], ref[1]}));
    // 1e-8 for the losses of the robust-fit test (Cauchy, soft-L1). Huber and arctan are
    // flatter at their optimum: the precision of the cost there is ~1e-8 in the parameters
    // (neither solver gets closer with tighter tolerances).
    const bool main_loss = kind == LossKind::kCauchy || kind == LossKind::kSoftL1;
    EXPECT_LT(max_rel_error(b, {ref[0], ref[1]}), main_loss ? 1e-8 : 5e-8) << name;
    EXPECT_NEAR(cost, ref_cost, 1e-10 * ref_cost) << name;  // the same definition of the cost
  }
}

// ---- parameter covariance ----------------------------------------------------------------------

TEST(Covariance, LinearProblemMatchesTheClosedForm) {
  std::mt19937 rng(21);
  std::normal_distribution<double> nd;
  const int m = 30, n = 4;
  Eigen::MatrixXd A(m, n);
  Eigen::VectorXd b(m);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j) A(i, j) = nd(rng) * std::pow(10.0, j);  // units 1 .. 1000
    b[i] = nd(rng);
  }
  DenseLinear f{&A, &b};
  LevenbergMarquardt<DenseLinear> solver;
  Eigen::MatrixXd cov;
  EXPECT_EQ(solver.covariance(cov).status, CovarianceStatus::kNotSolved);  // before any solve
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  ASSERT_TRUE(juggler::nls::is_ok(solver.solve(f, x).status));
  const Eigen::MatrixXd AtA_inv = (A.transpose() * A).ldlt().solve(Eigen::MatrixXd::Identity(n, n));
  const double s2 = (A * x - b).squaredNorm() / (m - n);
  auto c = solver.covariance(cov);
  EXPECT_EQ(c.status, CovarianceStatus::kOk);
  EXPECT_EQ(c.rank, n);
  EXPECT_NEAR(c.residual_variance, s2, 1e-12 * s2);
  EXPECT_LT((cov - s2 * AtA_inv).norm(), 1e-10 * (s2 * AtA_inv).norm());
  CovarianceOptions unscaled;
  unscaled.scale_by_residual_variance = false;
  c = solver.covariance(cov, unscaled);
  EXPECT_EQ(c.status, CovarianceStatus::kOk);
  EXPECT_LT((cov - AtA_inv).norm(), 1e-10 * AtA_inv.norm());
  const Eigen::VectorXd sd = juggler::nls::standard_deviations(cov);
  for (int j = 0; j < n; ++j) EXPECT_NEAR(sd[j], std::sqrt(AtA_inv(j, j)), 1e-10 * sd[j]);
  CovarianceOptions bad;
  bad.rank_tolerance = 0;
  EXPECT_EQ(solver.covariance(cov, bad).status, CovarianceStatus::kInvalidOptions);
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(Covariance, BothPathsMatchTheClosedForm) {
  // Nearly collinear columns (equilibrated condition ~1e6): the triangular fast path with
  // the default tolerance, and the SVD path when the tolerance is set just below the true
  // 1/cond (the fast path's bound then cannot prove full rank). The SVD path reports the
  // exact 1/cond, the fast path a lower bound of it.
  std::mt19937 rng(12);
  std::normal_distribution<double> nd;
  const int m = 20, n = 4;
  Eigen::MatrixXd A(m, n);
  Eigen::VectorXd b(m);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < 3; ++j) A(i, j) = nd(rng);
    A(i, 3) = 1e3 * (A(i, 0) + A(i, 1) + 1e-6 * nd(rng));
    b[i] = nd(rng);
  }
  Eigen::MatrixXd Ae = A;
  for (int j = 0; j < n; ++j) Ae.col(j).normalize();
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(Ae).singularValues();
  const double rcond = sv[n - 1] / sv[0];
  ASSERT_LT(rcond, 1e-5);
  DenseLinear f{&A, &b};
  LevenbergMarquardt<DenseLinear> solver;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  ASSERT_TRUE(juggler::nls::usable(solver.solve(f, x).status));
  CovarianceOptions o;
  o.scale_by_residual_variance = false;
  // The reference from Eigen's SVD of A itself, V S^-2 V^T (the normal equations would
  // square the condition number).
  const Eigen::JacobiSVD<Eigen::MatrixXd> ref(A, Eigen::ComputeThinV);
  const Eigen::MatrixXd expected =
      ref.matrixV() * ref.singularValues().array().square().inverse().matrix().asDiagonal() * ref.matrixV().transpose();
  Eigen::MatrixXd fast, svd;
  const auto cf = solver.covariance(fast, o);
  o.rank_tolerance = 0.99 * rcond;
  const auto cs = solver.covariance(svd, o);
  ASSERT_EQ(cf.status, CovarianceStatus::kOk);
  ASSERT_EQ(cs.status, CovarianceStatus::kOk);
  EXPECT_LE(cf.reciprocal_condition, rcond * (1 + 1e-9));
  EXPECT_GT(cf.reciprocal_condition, rcond / n);
  EXPECT_NEAR(cs.reciprocal_condition, rcond, 1e-6 * rcond);
  // Accurate to ~cond * eps relative.
  EXPECT_LT((fast - expected).norm(), 1e-8 * expected.norm());
  EXPECT_LT((svd - expected).norm(), 1e-8 * expected.norm());
  EXPECT_LT((fast - svd).norm(), 1e-8 * svd.norm());
}

TEST(Covariance, RankDeficiencyIsReportedNeverHidden) {
  // Column 2 = column 0 + column 1: rank 2 of 3.
  std::mt19937 rng(4);
  std::normal_distribution<double> nd;
  const int m = 12;
  Eigen::MatrixXd A(m, 3);
  Eigen::VectorXd b(m);
  for (int i = 0; i < m; ++i) {
    A(i, 0) = nd(rng);
    A(i, 1) = 100 * nd(rng);
    A(i, 2) = A(i, 0) + A(i, 1);
    b[i] = nd(rng);
  }
  DenseLinear f{&A, &b};
  LevenbergMarquardt<DenseLinear> solver;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(3);
  ASSERT_TRUE(juggler::nls::usable(solver.solve(f, x).status));
  Eigen::MatrixXd cov;
  auto c = solver.covariance(cov);
  EXPECT_EQ(c.status, CovarianceStatus::kRankDeficient);
  EXPECT_EQ(c.rank, 2);
  EXPECT_FALSE(juggler::nls::usable(c.status));
  EXPECT_TRUE(cov.array().isNaN().all());  // no silent numbers
  CovarianceOptions pinv;
  pinv.allow_pseudo_inverse = true;
  pinv.scale_by_residual_variance = false;
  c = solver.covariance(cov, pinv);
  EXPECT_EQ(c.status, CovarianceStatus::kPseudoInverse);
  EXPECT_TRUE(juggler::nls::usable(c.status));
  EXPECT_EQ(c.rank, 2);
  // A generalised inverse of A^T A: (A^T A) cov (A^T A) = A^T A, and symmetric.
  const Eigen::MatrixXd AtA = A.transpose() * A;
  EXPECT_LT((AtA * cov * AtA - AtA).norm(), 1e-9 * AtA.norm());
  EXPECT_LT((cov - cov.transpose()).norm(), 1e-14 * cov.norm());
  // Every estimable combination c^T x (c = A^T u, in the row space of A) has its true
  // variance u^T P u, P the projection on the column space of A, whatever the generalised
  // inverse; here c = A^T e_0, and P from the first two columns (the same column space).
  const Eigen::VectorXd cr = A.row(0).transpose();
  const Eigen::MatrixXd Ar = A.leftCols(2);  // the same column space, full rank
  const Eigen::Vector2d cr2 = Ar.row(0).transpose();
  const double var_true = cr2.dot((Ar.transpose() * Ar).ldlt().solve(cr2));
  EXPECT_NEAR(cr.dot(cov * cr), var_true, 1e-9 * var_true);
}

TEST(Covariance, StatusesForUnsolvedAndSquareProblems) {
  LevenbergMarquardt<Rosenbrock> solver;
  Eigen::Matrix2d cov;
  EXPECT_EQ(solver.covariance(cov).status, CovarianceStatus::kNotSolved);
  EXPECT_TRUE(cov.array().isNaN().all());
  Eigen::Vector2d x(-1.2, 1.0);
  ASSERT_TRUE(juggler::nls::is_ok(solver.solve(Rosenbrock{}, x).status));
  // m = n: no residual variance.
  EXPECT_EQ(solver.covariance(cov).status, CovarianceStatus::kTooFewResiduals);
  // Unscaled: (J^T J)^-1 = (J^T J)^-1 at (1, 1), J = [-20 10; -1 0].
  CovarianceOptions unscaled;
  unscaled.scale_by_residual_variance = false;
  ASSERT_EQ(solver.covariance(cov, unscaled).status, CovarianceStatus::kOk);
  Eigen::Matrix2d J;
  J << -20.0 * x[0], 10.0, -1.0, 0.0;
  const Eigen::Matrix2d expected = (J.transpose() * J).ldlt().solve(Eigen::Matrix2d::Identity());
  EXPECT_LT((cov - expected).norm(), 1e-8 * expected.norm());
  // A failed solve: no Jacobian at the returned point.
  x << std::numeric_limits<double>::quiet_NaN(), 1.0;
  solver.solve(Rosenbrock{}, x);
  EXPECT_EQ(solver.covariance(cov, unscaled).status, CovarianceStatus::kNotSolved);
  EXPECT_STREQ(to_string(CovarianceStatus::kRankDeficient), "rank deficient");
}

TEST(Covariance, StandardDeviationsAndCorrelation) {
  Eigen::Matrix3d cov;
  cov << 4.0, 1.2, -0.5, 1.2, 9.0, 0.0, -0.5, 0.0, 0.25;
  const Eigen::Vector3d sd = juggler::nls::standard_deviations(cov);
  EXPECT_DOUBLE_EQ(sd[0], 2.0);
  EXPECT_DOUBLE_EQ(sd[1], 3.0);
  EXPECT_DOUBLE_EQ(sd[2], 0.5);
  const Eigen::Matrix3d c = juggler::nls::correlation(cov);
  EXPECT_DOUBLE_EQ(c(0, 1), 0.2);
  EXPECT_DOUBLE_EQ(c(1, 0), 0.2);
  EXPECT_DOUBLE_EQ(c(0, 2), -0.5);
  EXPECT_DOUBLE_EQ(c(2, 2), 1.0);
  cov(2, 2) = -1.0;  // not a variance
  EXPECT_TRUE(std::isnan(juggler::nls::standard_deviations(cov)[2]));
  EXPECT_TRUE(std::isnan(juggler::nls::correlation(cov)(0, 2)));
}

TEST(LmStatusPattern, FollowsCoreStatus) {
  static_assert(juggler::is_status_enum_v<LmStatus>);
  static_assert(juggler::is_status_enum_v<CovarianceStatus>);
  EXPECT_TRUE(juggler::nls::usable(LmStatus::kMaxIterations));
  EXPECT_FALSE(juggler::nls::usable(LmStatus::kNonFinite));
  EXPECT_TRUE(juggler::nls::is_ok(LmStatus::kOk));
  EXPECT_FALSE(juggler::nls::is_ok(LmStatus::kStalled));
  EXPECT_TRUE(juggler::is_degraded(LmStatus::kStalled));
  EXPECT_STREQ(to_string(LmStatus::kStalled), "stalled: no cost reduction possible");
  EXPECT_STREQ(to_string(static_cast<LmStatus>(42)), "unknown status");
}

}  // namespace
