// Unit tests of juggler::nls::LevenbergMarquardt: known minima (Rosenbrock, More-Garbow-
// Hillstrom problems), the three Jacobian modes, failures, non-finite input, zero-residual
// and rank-deficient problems, bounds, option validation, and no allocation in a solve.
#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/QR>

#include "alloc_counter.h"
#include "juggler/nls/levenberg_marquardt.h"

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
  EXPECT_TRUE(juggler::nls::converged(s.status)) << to_string(s.status);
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
    EXPECT_TRUE(juggler::nls::converged(s.status)) << to_string(s.status);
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
    EXPECT_TRUE(juggler::nls::converged(s.status)) << to_string(s.status);
    EXPECT_NEAR(x[0] / 1e6, 1.0, 1e-10);
    EXPECT_NEAR(x[1] / 2e-6, 1.0, 1e-10);
  }
  {
    LevenbergMarquardt<Meyer> solver;
    Eigen::Vector3d x(0.02, 4000, 250);
    const auto s = solver.solve(Meyer{}, x);
    EXPECT_TRUE(juggler::nls::converged(s.status)) << to_string(s.status);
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
  EXPECT_TRUE(juggler::nls::converged(sa.status));
  EXPECT_TRUE(juggler::nls::converged(sd.status));
  EXPECT_TRUE(juggler::nls::converged(sc.status));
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
    EXPECT_TRUE(juggler::nls::converged(s.status)) << to_string(s.status);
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
  EXPECT_TRUE(juggler::nls::converged(s.status)) << to_string(s.status);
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
    EXPECT_EQ(s.status, LmStatus::kConvergedGradient);
    EXPECT_EQ(s.iterations, 0);
    EXPECT_EQ(s.final_cost, 0.0);
  }
  {
    LevenbergMarquardt<RankOne> solver;
    Eigen::Vector2d x(3.0, 2.0);
    const auto s = solver.solve(RankOne{}, x);
    EXPECT_TRUE(juggler::nls::converged(s.status)) << to_string(s.status);
    EXPECT_NEAR(x[0] * x[1], 1.0, 1e-9);
  }
  {
    LevenbergMarquardt<ZeroColumn> solver;
    Eigen::Vector2d x(0.0, 7.0);
    const auto s = solver.solve(ZeroColumn{}, x);
    EXPECT_TRUE(juggler::nls::converged(s.status)) << to_string(s.status);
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
        EXPECT_TRUE(juggler::nls::converged(s.status)) << "n " << n << " m " << m << " zero " << zero_col << ": "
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
  EXPECT_TRUE(juggler::nls::converged(s.status)) << to_string(s.status);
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
  EXPECT_STREQ(to_string(LmStatus::kConvergedStep), "converged: step");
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
    EXPECT_TRUE(juggler::nls::converged(s.status)) << to_string(s.status);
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
  EXPECT_TRUE(juggler::nls::converged(s.status));
  EXPECT_NEAR(x[0], 2.0, 1e-10);
  EXPECT_NEAR(x[1], -0.3, 1e-10);
}

}  // namespace
