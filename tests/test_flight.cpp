// Flight integration: fixed-step RK4 (double, float, Jet) and adaptive Dormand-Prince
// 5(4) with dense output, events and sensitivities; against closed forms, measured
// convergence orders, finite differences, and bad input.
#define EIGEN_RUNTIME_NO_MALLOC  // before any Eigen include: lets the test forbid malloc
// Eigen checks "malloc allowed" with eigen_assert, which NDEBUG (Release) compiles out:
// count failed Eigen assertions instead, so the no-allocation test holds in any build.
#include <atomic>
namespace juggler_test {
inline std::atomic<int>& eigen_assert_failures() {
  static std::atomic<int> n{0};
  return n;
}
}  // namespace juggler_test
#define eigen_assert(x) \
  do {                  \
    if (!(x)) ++juggler_test::eigen_assert_failures(); \
  } while (false)
#include "alloc_counter.h"

#include <array>
#include <chrono>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <juggler/ball/ball.h>
#include <juggler/ball/velocity_sensitivity.h>
#include <juggler/core/jet.h>

namespace {
using namespace juggler;
using namespace juggler::ball;

const BallState kCase1(Vec3(0.25, 0.0, 0.4), Vec3(1.65, -0.2, 0.05));
const BallState kSpinning(Vec3(0.25, 0.0, 0.4), Vec3(1.65, -0.2, 2.5), Vec3(30.0, -50.0, 80.0));

/// max_j |J_j - fd_j| / max(1, |fd_j|), fd_j the central difference (step h) of the flow
/// x0 -> x(T) computed by flow(start, end) along the 9 state components.
template <typename Jac, typename Flow>
double worst_fd_error(const Jac& J, const BallState& x0, double h, Flow&& flow) {
  double worst = 0;
  for (int j = 0; j < 9; ++j) {
    BallVector xp = x0.vector(), xm = xp;
    xp[j] += h;
    xm[j] -= h;
    BallState a, b;
    flow(BallState::from_vector(xp), a);
    flow(BallState::from_vector(xm), b);
    const BallVector fd = (a.vector() - b.vector()) / (2 * h);
    worst = std::max(worst, (J.col(j) - fd).norm() / std::max(1.0, fd.norm()));
  }
  return worst;
}

Dopri5Options tol(double t) {
  Dopri5Options o;
  o.rtol = o.atol = t;
  return o;
}
double dist(const BallState& a, const BallState& b) { return (a.vector() - b.vector()).norm(); }

// 1-D vertical fall with quadratic drag from v0 <= 0 (|v0| < vt): closed form.
//   v(t) = -vt tanh(c + g t / vt),  z(t) = z0 - (vt^2/g) [ln cosh(c + g t/vt) - ln cosh c]
struct VerticalFall {
  double kd, z0, v0;
  double vt() const { return std::sqrt(kGravity / kd); }
  double c() const { return std::atanh(-v0 / vt()); }
  double v(double t) const { return -vt() * std::tanh(c() + kGravity * t / vt()); }
  double z(double t) const {
    const double a = c() + kGravity * t / vt();
    return z0 - vt() * vt() / kGravity * (std::log(std::cosh(a)) - std::log(std::cosh(c())));
  }
};

// ---- drag-free flight is the parabola ---------------------------------------------------
TEST(Flight, DragFreeEqualsTheParabola) {
  const FlightModel<> vacuum = drag_free_model();
  for (double T : {0.3, 0.5, 1.0, -0.4}) {
    const BallState exact = drag_free_flight(kCase1, T);
    BallState rk;
    ASSERT_EQ(integrate_rk4(vacuum, kCase1, T, 7, rk), FlightStatus::kOk);
    EXPECT_LT(dist(rk, exact), 1e-12) << "T = " << T;
    const FlightResult dp = integrate_dopri5(vacuum, kCase1, 0.0, T, tol(1e-10));
    ASSERT_EQ(dp.status, FlightStatus::kOk);
    EXPECT_LT(dist(dp.state, exact), 1e-12) << "T = " << T;
    EXPECT_DOUBLE_EQ(dp.t, T);
  }
}

// ---- with drag ---------------------------------------------------------------------------
TEST(Flight, DragMatchesTheVerticalFallClosedForm) {
  const double kd = BallParams().kd();
  const FlightModel<> model(ConstantCoefficients(kd, 0.0));
  const VerticalFall fall{kd, 2.0, -1.0};
  const BallState x0(Vec3(0, 0, fall.z0), Vec3(0, 0, fall.v0));
  const FlightResult r = integrate_dopri5(model, x0, 0.0, 1.5, tol(1e-12));
  ASSERT_EQ(r.status, FlightStatus::kOk);
  EXPECT_NEAR(r.state.p.z(), fall.z(1.5), 1e-10);
  EXPECT_NEAR(r.state.v.z(), fall.v(1.5), 1e-10);
}

TEST(Flight, EnergyDecreasesMonotonicallyAndSpeedTendsToTerminal) {
  const FlightModel<> model = make_flight_model(BallParams());
  std::vector<BallSample> samples(4000);
  SampleRecorder rec(samples.data(), static_cast<int>(samples.size()), 0.01);
  const FlightResult r = integrate_dopri5(model, kSpinning, 0.0, 30.0, tol(1e-10), NoEvents(), rec);
  ASSERT_EQ(r.status, FlightStatus::kOk);
  ASSERT_GT(rec.count, 2900);
  EXPECT_EQ(rec.dropped, 0);
  double worst_increase = -1e300;
  for (int i = 1; i < rec.count; ++i)
    worst_increase = std::max(worst_increase, specific_energy(samples[i].state) - specific_energy(samples[i - 1].state));
  EXPECT_LT(worst_increase, 0.0);  // strictly decreasing (Magnus does no work)
  // without spin (Magnus lift would change the balance) the speed tends to sqrt(g/k_d)
  const FlightResult fall = integrate_dopri5(model, kCase1, 0.0, 30.0, tol(1e-10));
  ASSERT_EQ(fall.status, FlightStatus::kOk);
  const double vt = terminal_speed(model.coefficients.drag);
  EXPECT_NEAR(vt, 8.745, 1e-3);
  EXPECT_NEAR(fall.state.v.norm() / vt, 1.0, 1e-9);
  EXPECT_LT(fall.state.v.head<2>().norm(), 1e-9 * vt);  // and turns vertical
}

TEST(Flight, BackwardUndoesForward) {
  const FlightModel<> model = make_flight_model(BallParams());
  for (const BallState& x0 : {kCase1, kSpinning}) {
    const FlightResult fwd = integrate_dopri5(model, x0, 0.0, 0.5, tol(1e-13));
    ASSERT_EQ(fwd.status, FlightStatus::kOk);
    const FlightResult back = integrate_dopri5(model, fwd.state, 0.5, -0.5, tol(1e-13));
    ASSERT_EQ(back.status, FlightStatus::kOk);
    EXPECT_LT(dist(back.state, x0), 1e-10);
    EXPECT_NEAR(back.t, 0.0, 1e-15);
    BallState a, b;
    ASSERT_EQ(integrate_rk4(model, x0, 0.5, 400, a), FlightStatus::kOk);
    ASSERT_EQ(integrate_rk4(model, a, -0.5, 400, b), FlightStatus::kOk);
    EXPECT_LT(dist(b, x0), 1e-10);
    EXPECT_LT(dist(a, fwd.state), 1e-10);  // the two integrators agree
  }
}

// Measured order: log2 of successive error ratios over halved steps.
TEST(Flight, ConvergenceOrders) {
  const FlightModel<> strong(ConstantCoefficients(1.0, 0.0));  // a light ball: strong drag
  const VerticalFall fall{1.0, 3.0, -0.5};
  const BallState x0(Vec3(0, 0, fall.z0), Vec3(0, 0, fall.v0));
  const double T = 1.0;
  auto err_rk4 = [&](int n) {
    BallState x;
    integrate_rk4(strong, x0, T, n, x);
    return std::hypot(x.p.z() - fall.z(T), x.v.z() - fall.v(T));
  };
  auto err_dp5 = [&](int n) {
    BallState x;
    integrate_dopri5_fixed(strong, x0, T, n, x);
    return std::hypot(x.p.z() - fall.z(T), x.v.z() - fall.v(T));
  };
  const double rk4 = std::log2(err_rk4(20) / err_rk4(40));
  // Dormand-Prince's small error constants delay the asymptotic regime: h = T/160, T/320
  const double dp5 = std::log2(err_dp5(160) / err_dp5(320));
  EXPECT_NEAR(rk4, 4.0, 0.3) << "RK4 measured order " << rk4;
  EXPECT_NEAR(dp5, 5.0, 0.3) << "Dormand-Prince measured order " << dp5;
  // 3-D with spin, without an exact solution: ratios of successive differences
  const FlightModel<> model(ConstantCoefficients(1.0, 0.02));
  auto rk = [&](int n) { BallState x; integrate_rk4(model, kSpinning, T, n, x); return x.vector(); };
  auto dp = [&](int n) { BallState x; integrate_dopri5_fixed(model, kSpinning, T, n, x); return x.vector(); };
  const double rk4_3d = std::log2((rk(16) - rk(32)).norm() / (rk(32) - rk(64)).norm());
  const double dp5_3d = std::log2((dp(128) - dp(256)).norm() / (dp(256) - dp(512)).norm());
  EXPECT_NEAR(rk4_3d, 4.0, 0.3) << rk4_3d;
  EXPECT_NEAR(dp5_3d, 5.0, 0.3) << dp5_3d;
}

TEST(Flight, AdaptiveMeetsItsToleranceAndDenseOutputIsAccurate) {
  const FlightModel<> model = make_flight_model(BallParams());
  BallState ref;
  integrate_rk4(model, kSpinning, 0.5, 4000, ref);
  const FlightResult loose = integrate_dopri5(model, kSpinning, 0.0, 0.5, tol(1e-6));
  const FlightResult tight = integrate_dopri5(model, kSpinning, 0.0, 0.5, tol(1e-10));
  EXPECT_LT(dist(loose.state, ref), 1e-5);
  EXPECT_LT(dist(tight.state, ref), 1e-9);
  EXPECT_LT(tight.steps, 200);
  EXPECT_GT(tight.steps, loose.steps);
  // dense output at 10 ms samples against RK4 at the same instants
  std::array<BallSample, 64> buf;
  SampleRecorder rec(buf.data(), 64, 0.05);
  integrate_dopri5(model, kSpinning, 0.0, 0.5, tol(1e-10), NoEvents(), rec);
  ASSERT_EQ(rec.count, 11);
  double worst = 0;
  for (int i = 0; i < rec.count; ++i) {
    BallState x;
    integrate_rk4(model, kSpinning, buf[i].t, 2000, x);
    if (buf[i].t == 0.0) x = kSpinning;
    worst = std::max(worst, dist(buf[i].state, x));
  }
  EXPECT_LT(worst, 3e-9);  // the order-4 interpolant: a few times the step tolerance
}

TEST(Flight, FloatAndJetRk4) {
  const FlightModel<> model = make_flight_model(BallParams());
  BallState xd;
  BallStateF xf;
  integrate_rk4(model, kSpinning, 0.5, 100, xd);
  ASSERT_EQ(integrate_rk4<float>(model, kSpinning.cast<float>(), 0.5f, 100, xf), FlightStatus::kOk);
  EXPECT_LT(dist(xf.cast<double>(), xd), 1e-5);
  // Jet: the derivative of the discrete map equals central differences of it
  BallState x1;
  BallJacobian J;
  ASSERT_EQ(flow_jacobian_rk4(model, kSpinning, 0.5, 200, x1, J), FlightStatus::kOk);
  EXPECT_LT(dist(x1, [&] { BallState y; integrate_rk4(model, kSpinning, 0.5, 200, y); return y; }()), 1e-15);
  EXPECT_LT(worst_fd_error(J, kSpinning, 1e-6, [&](const BallState& x0, BallState& x) {
              integrate_rk4(model, x0, 0.5, 200, x);
            }),
            1e-6);
}

// ---- sensitivities ---------------------------------------------------------------------
template <typename Model>
void check_sensitivity(const Model& model, const BallState& x0, double T) {
  Dopri5Options o = tol(1e-12);
  o.sensitivities = true;
  const FlightResult r = integrate_dopri5(model, x0, 0.0, T, o);
  ASSERT_EQ(r.status, FlightStatus::kOk);
  ASSERT_TRUE(r.has_sensitivity);
  // against central differences of a fine fixed-step flow (smooth in x0)
  const double worst = worst_fd_error(r.sensitivity, x0, 1e-5, [&](const BallState& y0, BallState& y) {
    integrate_rk4(model, y0, T, 3000, y);
  });
  EXPECT_LT(worst, 1e-6) << "relative error of d x(T) / d x(0)";
  // same state as without sensitivities (same steps on the state part)
  const FlightResult plain = integrate_dopri5(model, x0, 0.0, T, tol(1e-12));
  EXPECT_LT(dist(plain.state, r.state), 1e-11);
}

TEST(Flight, SensitivitiesMatchCentralDifferences) {
  check_sensitivity(make_flight_model(BallParams()), kSpinning, 0.5);
  check_sensitivity(make_flight_model(BallParams()), kCase1, -0.3);  // backward
  auto speed_dependent = make_flight_model(
      [](const auto& v, const auto&) { using std::sqrt; return 0.1 + 0.01 * sqrt(v.squaredNorm()); },
      [](const auto&, const auto&) { return 6e-3; });
  check_sensitivity(speed_dependent, kSpinning, 0.5);
  auto double_only = make_flight_model_double_only(
      [](const Vec3& v, const Vec3&) { return 0.1 + 0.01 * v.norm(); },
      [](const Vec3&, const Vec3&) { return 6e-3; });
  check_sensitivity(double_only, kSpinning, 0.5);
}

// ---- events ------------------------------------------------------------------------------
TEST(Events, ParabolaCrossingAPlaneIsTheAnalyticRoot) {
  const FlightModel<> vacuum = drag_free_model();
  const double r = 0.02, plane = -0.1;
  const auto floor = plane_contact_event(Vec3(0, 0, plane), Vec3::UnitZ(), r);
  const FlightResult res = integrate_dopri5(vacuum, kCase1, 0.0, 2.0, tol(1e-10), floor);
  ASSERT_EQ(res.status, FlightStatus::kOk);  // stopped at the event: kOk, event_hit()
  ASSERT_TRUE(res.event_hit());
  const double z0 = kCase1.p.z() - plane - r, vz = kCase1.v.z();
  const double root = (vz + std::sqrt(vz * vz + 2 * kGravity * z0)) / kGravity;
  EXPECT_NEAR(res.t, root, 1e-12);
  EXPECT_LT(std::abs(res.event_value), 1e-11);
  EXPECT_EQ(res.event_index, 0);
  EXPECT_LT(dist(res.state, drag_free_flight(kCase1, root)), 1e-10);
  // an inclined plane, backward in time: the crossing before t = 0 (rising clearance
  // along the integration? going back the ball climbs back over the plane)
  const Vec3 n = Vec3(0.3, 0.1, 1.0).normalized();
  const Vec3 point(0.0, 0.0, 0.3);
  auto clearance = [&](double t) { return n.dot(drag_free_flight(kCase1, t).p - point) - r; };
  const auto tilted = make_event(PlaneClearance{point, n, r}, EventDirection::kFalling);
  const FlightResult back = integrate_dopri5(vacuum, kCase1, 0.0, -1.0, tol(1e-10), tilted);
  ASSERT_EQ(back.status, FlightStatus::kOk);  // stopped at the event: kOk, event_hit()
  ASSERT_TRUE(back.event_hit());
  EXPECT_LT(std::abs(clearance(back.t)), 1e-11);
  EXPECT_LT(back.t, 0.0);
}

TEST(Events, DirectionsEarliestComponentAndDrag) {
  const FlightModel<> model = make_flight_model(BallParams());
  const BallState up(Vec3(0, 0, 0), Vec3(0.5, 0, 3.0));
  // apex: v_z goes from > 0 to <= 0
  auto vz = [](double, const BallState& x) { return x.v.z(); };
  const FlightResult apex = integrate_dopri5(model, up, 0.0, 2.0, tol(1e-12), make_event(vz, EventDirection::kFalling));
  ASSERT_EQ(apex.status, FlightStatus::kOk);  // stopped at the event: kOk, event_hit()
  ASSERT_TRUE(apex.event_hit());
  EXPECT_LT(std::abs(apex.state.v.z()), 1e-10);
  // a rising-only event on the same function never fires in this flight
  const FlightResult none = integrate_dopri5(model, up, 0.0, 0.5, tol(1e-12), make_event(vz, EventDirection::kRising));
  EXPECT_EQ(none.status, FlightStatus::kOk);
  EXPECT_FALSE(none.event_hit());  // no rising crossing: the whole duration
  // two components: plane z = 0.2 going up (first) and the apex
  auto both = make_events<2>([](double, const BallState& x) { return Eigen::Vector2d(x.p.z() - 0.2, x.v.z()); },
                             {EventDirection::kRising, EventDirection::kFalling});
  const FlightResult first = integrate_dopri5(model, up, 0.0, 2.0, tol(1e-12), both);
  ASSERT_EQ(first.status, FlightStatus::kOk);  // stopped at the event: kOk, event_hit()
  ASSERT_TRUE(first.event_hit());
  EXPECT_EQ(first.event_index, 0);
  EXPECT_NEAR(first.state.p.z(), 0.2, 1e-10);
  // the event time is located to 1e-12 s: re-integrating to it gives the same state
  const FlightResult to_apex = integrate_dopri5(model, up, 0.0, apex.t, tol(1e-13));
  EXPECT_LT(dist(to_apex.state, apex.state), 1e-10);
  // restarting at the event does not stop again at its first point
  const FlightResult again = integrate_dopri5(model, apex.state, apex.t, 0.2, tol(1e-12), make_event(vz, EventDirection::kAny));
  EXPECT_EQ(again.status, FlightStatus::kOk);
  EXPECT_FALSE(again.event_hit());
  // a time-dependent event: a plane moving up at 1 m/s from z = -0.5
  auto moving = make_event([](double t, const BallState& x) { return x.p.z() - (-0.5 + 1.0 * t); }, EventDirection::kFalling);
  const FlightResult hit = integrate_dopri5(drag_free_model(), kCase1, 0.0, 2.0, tol(1e-10), moving);
  ASSERT_EQ(hit.status, FlightStatus::kOk);  // stopped at the event: kOk, event_hit()
  ASSERT_TRUE(hit.event_hit());
  EXPECT_NEAR(hit.state.p.z(), -0.5 + hit.t, 1e-10);
}

// ---- no allocation -----------------------------------------------------------------------
TEST(Flight, NoHeapAllocationInsideAnIntegration) {
  const FlightModel<> model = make_flight_model(BallParams());
  Dopri5Options o = tol(1e-10);
  o.sensitivities = true;
  std::array<BallSample, 256> buf;
  SampleRecorder rec(buf.data(), 256, 0.0);
  const auto floor = plane_contact_event(Vec3(0, 0, -0.1), Vec3::UnitZ(), 0.02);
  BallState x1;
  BallJacobian J;
  FlightResult a, b;
  FlightStatus s1, s2, s3;
  // positive control: a dynamic Eigen allocation is caught while malloc is forbidden
  const int before = juggler_test::eigen_assert_failures();
  Eigen::internal::set_is_malloc_allowed(false);
  {
    Eigen::VectorXd dynamic(16);
    dynamic.setZero();
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_GT(juggler_test::eigen_assert_failures(), before);
  const int baseline = juggler_test::eigen_assert_failures();
  {
    test::AllocationCounter counter;
    Eigen::internal::set_is_malloc_allowed(false);
    a = integrate_dopri5(model, kSpinning, 0.0, 2.0, o, floor, rec);
    b = integrate_dopri5(model, kCase1, 0.0, 0.5);
    s1 = integrate_rk4(model, kCase1, 0.5, 100, x1);
    s2 = flow_jacobian_rk4(model, kCase1, 0.5, 100, x1, J);
    const FlightSteps mesh = FlightSteps::graded(0.5, kCase1.v, kCase1.w, model.gravity, model.coefficients.drag,
                                                 model.coefficients.lift, 1e-10, 0.025);
    Mat3 P, V;
    s3 = integrate_dopri5_fixed_dv(model, kCase1, mesh, x1, &P, &V);
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(counter.count(), 0u);  // operator new
  }
  EXPECT_EQ(juggler_test::eigen_assert_failures(), baseline);  // Eigen's malloc
  EXPECT_EQ(a.status, FlightStatus::kOk);  // stopped at the event: kOk, event_hit()
  ASSERT_TRUE(a.event_hit());
  EXPECT_EQ(b.status, FlightStatus::kOk);
  EXPECT_EQ(s1, FlightStatus::kOk);
  EXPECT_EQ(s2, FlightStatus::kOk);
  EXPECT_EQ(s3, FlightStatus::kOk);
  EXPECT_GT(rec.count, 3);
}

// ---- bad input ---------------------------------------------------------------------------
TEST(FlightBadInput, StatusesNeverCrashOrHang) {
  const FlightModel<> model = make_flight_model(BallParams());
  BallState nan_state = kCase1, inf_state = kCase1;
  nan_state.v.x() = NAN;
  inf_state.p.z() = INFINITY;
  EXPECT_EQ(integrate_dopri5(model, nan_state, 0.0, 0.5).status, FlightStatus::kInvalidState);
  EXPECT_EQ(integrate_dopri5(model, inf_state, 0.0, 0.5).status, FlightStatus::kInvalidState);
  EXPECT_EQ(integrate_dopri5(model, kCase1, 0.0, NAN).status, FlightStatus::kInvalidDuration);
  EXPECT_EQ(integrate_dopri5(model, kCase1, INFINITY, 0.5).status, FlightStatus::kInvalidDuration);
  Dopri5Options forward_only;
  forward_only.allow_backward = false;
  EXPECT_EQ(integrate_dopri5(model, kCase1, 0.0, -0.5, forward_only).status, FlightStatus::kInvalidDuration);
  const FlightResult zero = integrate_dopri5(model, kCase1, 0.0, 0.0);
  EXPECT_EQ(zero.status, FlightStatus::kOk);  // duration 0: the state unchanged, not a degradation
  EXPECT_FALSE(zero.event_hit());
  EXPECT_EQ(zero.t, 0.0);
  EXPECT_EQ(zero.state.vector(), kCase1.vector());
  EXPECT_TRUE(usable(zero.status));
  // RK4
  BallState x;
  EXPECT_EQ(integrate_rk4(model, nan_state, 0.5, 10, x), FlightStatus::kInvalidState);
  EXPECT_EQ(integrate_rk4(model, kCase1, NAN, 10, x), FlightStatus::kInvalidDuration);
  EXPECT_EQ(integrate_rk4(model, kCase1, 0.5, 0, x), FlightStatus::kInvalidOptions);
  EXPECT_EQ(integrate_rk4(model, kCase1, 0.0, 10, x), FlightStatus::kOk);  // duration 0
  EXPECT_EQ(x.vector(), kCase1.vector());
  EXPECT_EQ(integrate_dopri5_fixed(model, kCase1, 0.5, -3, x), FlightStatus::kInvalidOptions);
  // invalid model parameters
  const FlightModel<> negative(ConstantCoefficients(-0.1, 0.0));
  EXPECT_EQ(integrate_dopri5(negative, kCase1, 0.0, 0.5).status, FlightStatus::kInvalidModel);
  EXPECT_EQ(integrate_rk4(negative, kCase1, 0.5, 10, x), FlightStatus::kInvalidModel);
  // invalid options: a status from the integrator, a named field from validate()
  struct Case { const char* field; void (*set)(Dopri5Options&); };
  const Case cases[] = {
      {"rtol", [](Dopri5Options& o) { o.rtol = -1; }},
      {"atol", [](Dopri5Options& o) { o.atol = NAN; }},
      {"rtol/atol", [](Dopri5Options& o) { o.rtol = 0; o.atol = 0; }},
      {"max_steps", [](Dopri5Options& o) { o.max_steps = 0; }},
      {"safety", [](Dopri5Options& o) { o.safety = 1.5; }},
      {"max_step", [](Dopri5Options& o) { o.max_step = -1; }},
      {"event_tolerance", [](Dopri5Options& o) { o.event_tolerance = 0; }},
      {"beta", [](Dopri5Options& o) { o.beta = 0.5; }},
  };
  for (const Case& c : cases) {
    Dopri5Options o;
    c.set(o);
    EXPECT_EQ(integrate_dopri5(model, kCase1, 0.0, 0.5, o).status, FlightStatus::kInvalidOptions) << c.field;
    try {
      o.validate();
      ADD_FAILURE() << "validate() accepted a bad " << c.field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(Dopri5Options().validate());
}

TEST(FlightBadInput, FailuresInFlightEndQuickly) {
  // coefficients that turn NaN beyond a speed: the integrator must stop with a status
  auto poisoned = make_flight_model(
      [](const auto& v, const auto&) { using std::sqrt; return sqrt(v.squaredNorm()) > 1.7 ? NAN : 0.1; },
      [](const auto&, const auto&) { return 0.0; });
  const BallState fast(Vec3::Zero(), Vec3(1.65, 0, 0.0));  // falls: speed passes 1.7 m/s
  const auto start = std::chrono::steady_clock::now();
  const FlightResult r = integrate_dopri5(poisoned, fast, 0.0, 1.0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(static_cast<int>(r.status), 0) << to_string(r.status);
  EXPECT_TRUE(r.state.is_finite());  // the last good point is reported
  EXPECT_LT(seconds, 1.0);
  // a NaN from the very first evaluation
  auto nan_model = make_flight_model([](const auto&, const auto&) { return NAN; },
                                     [](const auto&, const auto&) { return 0.0; });
  EXPECT_EQ(integrate_dopri5(nan_model, kCase1, 0.0, 0.5).status, FlightStatus::kNonFinite);
  // max steps and step-size underflow
  Dopri5Options few = tol(1e-12);
  few.max_steps = 3;
  const FlightResult capped = integrate_dopri5(make_flight_model(BallParams()), kCase1, 0.0, 0.5, few);
  EXPECT_EQ(capped.status, FlightStatus::kMaxStepsExceeded);
  EXPECT_LT(capped.t, 0.5);
  Dopri5Options coarse = tol(1e-14);
  coarse.min_step = 0.2;
  coarse.initial_step = 0.25;
  const FlightResult under = integrate_dopri5(FlightModel<>(ConstantCoefficients(5.0, 0.0)), kSpinning, 0.0, 2.0, coarse);
  EXPECT_EQ(under.status, FlightStatus::kStepSizeUnderflow);
  // every status has a distinct message
  const FlightStatus all[] = {FlightStatus::kOk,
                              FlightStatus::kInvalidState, FlightStatus::kInvalidDuration,
                              FlightStatus::kInvalidOptions, FlightStatus::kInvalidModel,
                              FlightStatus::kStepSizeUnderflow, FlightStatus::kMaxStepsExceeded,
                              FlightStatus::kNonFinite};
  for (FlightStatus a : all) {
    for (FlightStatus b : all) {
      if (a != b) {
        EXPECT_STRNE(to_string(a), to_string(b));
      }
    }
  }
}

}  // namespace

// ---- graded fixed meshes (the least-squares flights of the impact solver) ---------------
namespace {
struct MeshCase {
  BallState x0;
  double T;
  bool vertical;
};
// Random flights like the fit of FlightSteps' constants (a different seed): speeds up to
// ~7 m/s, both time directions, half with spin, a quarter near-vertical, some exactly.
std::vector<MeshCase> mesh_cases(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), dt(0.2, 0.8);
  std::vector<MeshCase> out;
  for (int k = 0; k < n; ++k) {
    Vec3 v(3 * u(rng), 3 * u(rng), 5 * u(rng));
    if (k % 4 == 0) v.head<2>() *= 0.03;
    const bool vertical = k % 97 == 0;
    if (vertical) v.head<2>().setZero();
    const Vec3 w = k % 2 ? Vec3(40 * u(rng), 40 * u(rng), 40 * u(rng)) : Vec3::Zero();
    const double T = dt(rng) * (k % 3 == 0 ? -1 : 1);
    out.push_back({BallState(Vec3::Zero(), v, w), T, vertical});
  }
  return out;
}
FlightSteps mesh_for(const FlightModel<>& m, const MeshCase& c, double tolerance, double h_max) {
  return FlightSteps::graded(c.T, c.x0.v, c.x0.w, m.gravity, m.coefficients.drag, m.coefficients.lift, tolerance,
                             h_max);
}
}  // namespace

// The steps of a graded mesh add up to the duration, share its sign, respect h_max.
TEST(FlightMesh, StepsCoverTheDurationWithinTheBound) {
  const FlightModel<> model = make_flight_model(BallParams());
  for (const MeshCase& c : mesh_cases(300, 11)) {
    const FlightSteps mesh = mesh_for(model, c, 1e-10, 0.025);
    double sum = 0, worst = 0;
    int n = 0, wrong_sign = 0;
    ASSERT_TRUE(mesh.for_each([&](double h) {
      sum += h;
      worst = std::max(worst, std::abs(h));
      if (h * c.T <= 0) ++wrong_sign;
      ++n;
    }));
    EXPECT_NEAR(sum, c.T, 1e-14);
    EXPECT_LE(worst, 0.025 * (1 + 1e-12));
    EXPECT_EQ(wrong_sign, 0);
    EXPECT_GE(n, 1);
  }
}

// The graded mesh meets its error estimate: against an adaptive 1e-14 reference, every
// flight but the exactly vertical ones within the tolerance (fit: 0.5x at worst), the
// exactly vertical ones (a kink of |v| v at the apex) within 10x (fit: 6x).
TEST(FlightMesh, GradedFlightMeetsItsTolerance) {
  const FlightModel<> model = make_flight_model(BallParams());
  const double tolerance = 1e-11;
  Dopri5Options o;
  o.rtol = 1e-14;
  o.atol = 1e-16;
  o.max_steps = 2000000;
  double worst = 0, worst_vertical = 0;
  for (const MeshCase& c : mesh_cases(1000, 23)) {
    const BallState ref = integrate_dopri5(model, c.x0, 0.0, c.T, o).state;
    BallState x1;
    ASSERT_EQ(integrate_dopri5_fixed_dv(model, c.x0, mesh_for(model, c, tolerance, 0.1), x1), FlightStatus::kOk);
    (c.vertical ? worst_vertical : worst) = std::max(c.vertical ? worst_vertical : worst, (x1.p - ref.p).norm());
  }
  EXPECT_LT(worst, tolerance);
  EXPECT_LT(worst_vertical, 10 * tolerance);
  std::printf("graded mesh at 1e-11: worst %.2e m, exactly vertical %.2e m\n", worst, worst_vertical);
}

// The templated state-only flight on a mesh equals the sensitivity flight's state, and
// through Jets its derivative is the sensitivity d p(T) / d v(0).
TEST(FlightMesh, TemplatedFlightMatchesTheSensitivityFlight) {
  const FlightModel<> model = make_flight_model(BallParams());
  const FlightSteps mesh = FlightSteps::graded(0.5, kSpinning.v, kSpinning.w, model.gravity, model.coefficients.drag,
                                               model.coefficients.lift, 1e-10, 0.025);
  BallState x1;
  Mat3 P, V;
  ASSERT_EQ(integrate_dopri5_fixed_dv(model, kSpinning, mesh, x1, &P, &V), FlightStatus::kOk);
  Vec3 p1, v1;
  ASSERT_TRUE(integrate_dopri5_mesh<double>(model, kSpinning.p, kSpinning.v, kSpinning.w, mesh, p1, v1));
  EXPECT_LT((p1 - x1.p).norm(), 1e-14);
  EXPECT_LT((v1 - x1.v).norm(), 1e-14);
  using J = Jet<double, 3>;
  const Vec3T<J> pj = kSpinning.p.cast<J>(), wj = kSpinning.w.cast<J>();
  Vec3T<J> vj;
  for (int i = 0; i < 3; ++i) vj[i] = J(kSpinning.v[i], i);
  Vec3T<J> pj1, vj1;
  ASSERT_TRUE(integrate_dopri5_mesh<J>(model, pj, vj, wj, mesh, pj1, vj1));
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT((pj1[i].v - P.row(i).transpose()).norm(), 1e-13);
    EXPECT_LT((vj1[i].v - V.row(i).transpose()).norm(), 1e-13);
  }
}

TEST(FlightMesh, BadMeshesGetAStatus) {
  const FlightModel<> model = make_flight_model(BallParams());
  BallState x1;
  FlightSteps bad = FlightSteps::graded(0.5, kCase1.v, kCase1.w, model.gravity, model.coefficients.drag,
                                        model.coefficients.lift, 1e-10, 0.0);  // h_max = 0
  EXPECT_EQ(integrate_dopri5_fixed_dv(model, kCase1, bad, x1), FlightStatus::kInvalidOptions);
  bad = FlightSteps::graded(std::nan(""), kCase1.v, kCase1.w, model.gravity, model.coefficients.drag,
                            model.coefficients.lift, 1e-10, 0.025);
  EXPECT_EQ(integrate_dopri5_fixed_dv(model, kCase1, bad, x1), FlightStatus::kInvalidDuration);
  EXPECT_EQ(integrate_dopri5_fixed_dv(model, kCase1, 0.5, 0, x1), FlightStatus::kInvalidOptions);
  EXPECT_EQ(integrate_dopri5_fixed_dv(model, kCase1, FlightSteps::equal(0.5, FlightSteps::kMaxSteps + 1), x1),
            FlightStatus::kInvalidOptions);
}
