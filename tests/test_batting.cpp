// The per-impact computation (docs/model.md section 3): oracles, reference values, 1,000 random
// cases per orientation rule, bad input, and no allocation.
#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include <juggler/ball/dopri5.h>
#include <juggler/batting/impact_solver.h>

#include "alloc_counter.h"

using namespace juggler;
using batting::ImpactOptions;
using batting::ImpactPlan;
using batting::ImpactStatus;
using batting::OrientationRule;

namespace {

const ball::BallState kCase1Start(Vec3(0.25, 0.0, 0.4), Vec3(1.65, -0.2, 0.05));

/// An independent, much tighter flight: adaptive Dormand-Prince at 1e-13.
template <typename Model>
ball::BallState accurate_flight(const Model& model, const ball::BallState& x0, double dt) {
  ball::Dopri5Options o;
  o.rtol = 1e-13;
  o.atol = 1e-14;
  const ball::FlightResult r = ball::integrate_dopri5(model, x0, 0.0, dt, o);
  EXPECT_TRUE(ball::usable(r.status));
  return r.state;
}

ImpactOptions with_rule(OrientationRule rule) {
  ImpactOptions o;
  o.orientation = rule;
  return o;
}

}  // namespace

// Reference values for the first impact of case 1 computed outside this project with a
// different integrator (DOP853 at 1e-12), docs/model.md defaults. Agree to 1e-6.
TEST(ImpactSolver, Case1FirstImpactMatchesIndependentReference) {
  for (auto method : {batting::PredictionMethod::kLeastSquares, batting::PredictionMethod::kForward}) {
    ImpactOptions o;
    o.prediction = method;
    auto solver = batting::make_default_impact_solver(o);
    ImpactPlan plan;
    ASSERT_EQ(solver.solve(kCase1Start, 0.3, 0.5, Vec3::Zero(), plan), ImpactStatus::kOk);
    const double tol = 1e-6;
    EXPECT_NEAR((plan.p_imp - Vec3(0.726889, -0.057805, -0.014904)).cwiseAbs().maxCoeff(), 0.0, tol);
    EXPECT_NEAR((plan.v_minus - Vec3(1.514986, -0.183635, -2.760559)).cwiseAbs().maxCoeff(), 0.0, tol);
    EXPECT_NEAR((plan.v_plus - Vec3(-1.550312, 0.123286, 2.549615)).cwiseAbs().maxCoeff(), 0.0, tol);
    EXPECT_NEAR((plan.normal - Vec3(-0.49931, 0.049995, 0.86498)).cwiseAbs().maxCoeff(), 0.0, tol);
    EXPECT_NEAR(plan.theta, -0.523524, tol);
    EXPECT_NEAR(plan.phi, -0.050016, tol);
    EXPECT_NEAR((plan.world_v_paddle - Vec3(-0.187957, -0.013123, 0.189537)).cwiseAbs().maxCoeff(), 0.0, tol);
    // The paddle surface centre sits one ball radius below the ball centre along n.
    EXPECT_NEAR((plan.world_p_paddle - (plan.p_imp - 0.02 * plan.normal)).norm(), 0.0, 1e-15);
    EXPECT_EQ(plan.world_w_paddle.norm(), 0.0);
  }
}

// Stage 1's exact solution is the forward flight of the measurement (docs/model.md section 3).
TEST(ImpactSolver, StageOneEqualsForwardIntegration) {
  auto solver = batting::make_default_impact_solver();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), dt(0.2, 0.8);
  for (int k = 0; k < 50; ++k) {
    ball::BallState x(Vec3(0.3 * u(rng), 0.3 * u(rng), 0.2 + 0.1 * u(rng)),
                      Vec3(1.5 * u(rng), 1.5 * u(rng), 2.5 + u(rng)),
                      k % 2 ? Vec3(30 * u(rng), 30 * u(rng), 30 * u(rng)) : Vec3::Zero());
    const double t = dt(rng);
    ImpactPlan plan;
    ASSERT_EQ(solver.predict(x, t, plan), ImpactStatus::kOk) << k;
    const ball::BallState ref = accurate_flight(solver.model(), x, t);
    EXPECT_LT((plan.p_imp - ref.p).norm(), 1e-10) << k;
    EXPECT_LT((plan.v_minus - ref.v).norm(), 1e-10) << k;
    EXPECT_LT(plan.stage1_residual, 1e-11) << k;  // ImpactOptions::stage_tolerance
  }
}

// Stage 2: the forward flight from (p_imp, v+, w+) lands on the target.
TEST(ImpactSolver, StageTwoLandsOnTarget) {
  auto solver = batting::make_default_impact_solver();
  ImpactPlan plan;
  ASSERT_EQ(solver.solve(kCase1Start, 0.3, 0.5, Vec3::Zero(), plan), ImpactStatus::kOk);
  const ball::BallState land = accurate_flight(solver.model(), ball::BallState(plan.p_imp, plan.v_plus, plan.w_plus), 0.5);
  EXPECT_LT(land.p.norm(), 1e-9);
}

// Both simplified flight models of the initial guesses converge, to the same plan.
TEST(ImpactSolver, BothInitialGuessesConverge) {
  const ball::BallState case2(Vec3(0.5, -0.2, 0.5), Vec3(1.0, -0.2, 0.05));
  for (const auto& start : {kCase1Start, case2}) {
    ImpactPlan a, b;
    ImpactOptions o;
    o.initial_guess = batting::InitialGuess::kDragFree;
    auto s1 = batting::make_default_impact_solver(o);
    o.initial_guess = batting::InitialGuess::kLinearDrag;
    auto s2 = batting::make_default_impact_solver(o);
    ASSERT_EQ(s1.solve(start, 0.3, 0.5, Vec3::Zero(), a), ImpactStatus::kOk);
    ASSERT_EQ(s2.solve(start, 0.3, 0.5, Vec3::Zero(), b), ImpactStatus::kOk);
    EXPECT_LT((a.v_plus - b.v_plus).norm(), 1e-10);
    EXPECT_LT((a.p_imp - b.p_imp).norm(), 1e-10);
  }
}

TEST(ImpactSolver, PaperPlacementPutsPaddleAtBallCentre) {
  ImpactOptions o;
  o.placement = batting::PaddlePlacement::kBallCentre;
  auto solver = batting::make_default_impact_solver(o);
  ImpactPlan plan;
  ASSERT_EQ(solver.solve(kCase1Start, 0.3, 0.5, Vec3::Zero(), plan), ImpactStatus::kOk);
  EXPECT_EQ((plan.world_p_paddle - plan.p_imp).norm(), 0.0);
}

// 1,000 seeded random feasible cases per orientation rule, with and without spin: the
// reset map applied to the planned paddle state reproduces v+ (1e-12) and the spin the
// rule promises (1e-10); the plan is self-consistent (the flight with w+ lands).
class RandomCases : public ::testing::TestWithParam<OrientationRule> {};

TEST_P(RandomCases, ResetMapReproducesPlan) {
  const OrientationRule rule = GetParam();
  ImpactOptions o = with_rule(rule);
  if (rule == OrientationRule::kSpinTarget) {
    o.spin_target_x = 0.0;
    o.spin_target_y = 0.0;
  }
  auto solver = batting::make_default_impact_solver(o);
  ImpactOptions o2 = o;  // a nonzero spin target, for the spin rule
  o2.spin_target_x = 5.0;
  o2.spin_target_y = -3.0;
  auto solver2 = batting::make_default_impact_solver(o2);
  const ball::ReboundModel& rb = solver.rebound();

  std::mt19937 rng(20261213 + static_cast<int>(rule));
  std::uniform_real_distribution<double> u(-1.0, 1.0), dt(0.2, 0.8), unit(0.0, 1.0);
  int feasible = 0, tried = 0;
  double worst_v = 0, worst_w = 0, worst_land = 0;
  int most_steps = 0, most_passes = 0, most_stage1 = 0, most_stage2 = 0, most_orientation = 0;
  while (feasible < 1000 && tried < 5000) {
    ++tried;
    const bool spin = tried % 2 == 0;
    const ball::BallState x(Vec3(0.3 * u(rng), 0.3 * u(rng), 0.2 * u(rng)),
                            Vec3(1.5 * u(rng), 1.5 * u(rng), 1.0 + 2.5 * unit(rng)),
                            spin ? Vec3(40 * u(rng), 40 * u(rng), 40 * u(rng)) : Vec3::Zero());
    const double t_in = dt(rng), t_out = dt(rng);
    // A target within 1 m of the predicted impact point.
    Vec3 d(u(rng), u(rng), u(rng));
    while (d.norm() > 1.0) d = Vec3(u(rng), u(rng), u(rng));
    const bool nonzero_target = rule == OrientationRule::kSpinTarget && tried % 3 == 0;
    auto& s = nonzero_target ? solver2 : solver;
    ImpactPlan pre;
    ASSERT_EQ(s.predict(x, t_in, pre), ImpactStatus::kOk);
    const Vec3 target = pre.p_imp + d;
    ImpactPlan plan;
    const ImpactStatus st = s.solve(x, t_in, t_out, target, plan);
    if (st == ImpactStatus::kOrientationOutOfRange || st == ImpactStatus::kPaddleTooFast ||
        st == ImpactStatus::kNotApproaching)
      continue;  // a legitimate refusal: not a feasible case
    ASSERT_EQ(st, ImpactStatus::kOk) << "case " << tried << ": " << batting::to_string(st);
    ++feasible;
    most_steps = std::max(most_steps, plan.flight_work);
    most_passes = std::max(most_passes, plan.spin_iterations);
    most_stage1 = std::max(most_stage1, plan.stage1_iterations);
    most_stage2 = std::max(most_stage2, plan.stage2_iterations / std::max(plan.spin_iterations, 1));
    most_orientation = std::max(most_orientation, plan.orientation_iterations / std::max(plan.spin_iterations, 1));
    const ball::PostImpact post = rb.apply(plan.world_R_paddle, plan.world_v_paddle, plan.v_minus, plan.w_minus);
    worst_v = std::max(worst_v, (post.v - plan.v_plus).norm());
    if (rule == OrientationRule::kSpinTarget) {
      const Vec3 local = plan.world_R_paddle.transpose() * post.w;
      const double tx = nonzero_target ? 5.0 : 0.0, ty = nonzero_target ? -3.0 : 0.0;
      worst_w = std::max(worst_w, std::hypot(local.x() - tx, local.y() - ty));
    }
    if (rule == OrientationRule::kNormalVelocity) {
      EXPECT_LT((plan.world_v_paddle - plan.world_v_paddle.dot(plan.normal) * plan.normal).norm(), 1e-10);
    }
    // Self-consistency with an independent integrator: the ball leaves the impact with the
    // spin the reset map really gives (post.w, not the plan's own w+) and lands on target.
    const ball::BallState land = accurate_flight(s.model(), ball::BallState(plan.p_imp, post.v, post.w), t_out);
    worst_land = std::max(worst_land, (land.p - target).norm());
  }
  EXPECT_EQ(feasible, 1000) << "only " << feasible << " feasible cases in " << tried;
  EXPECT_LT(worst_v, 1e-12);
  EXPECT_LT(worst_w, 1e-10);
  // Every case: the 1e-9 m with margin. The least-squares flights run on meshes
  // graded for ImpactOptions::flight_tolerance = 1e-10 m (finer at slow apexes), whose
  // estimate errs on the safe side: 1.7e-11 m measured.
  EXPECT_LT(worst_land, 1e-10);
  RecordProperty("worst_v", std::to_string(worst_v));
  std::printf("rule %d: %d feasible of %d, worst |dv+| %.2e, worst spin %.2e, worst landing %.2e m\n",
              static_cast<int>(rule), feasible, tried, worst_v, worst_w, worst_land);
  std::printf("rule %d work: at most %d step units of flight (budget %d), %d spin passes (cap %d), %d stage-1 and %d stage-2 "
              "iterations per pass (cap %d), %d orientation iterations per pass\n",
              static_cast<int>(rule), most_steps, o.max_solve_work, most_passes, o.max_spin_iterations,
              most_stage1, most_stage2, o.lm.max_iterations, most_orientation);
}

INSTANTIATE_TEST_SUITE_P(AllRules, RandomCases,
                         ::testing::Values(OrientationRule::kSpinTarget, OrientationRule::kNormalVelocity,
                                           OrientationRule::kMinimumSpeed));

// The minimum-speed rule really is a minimum: nearby orientations need a faster paddle.
TEST(ImpactSolver, MinimumSpeedIsLocalMinimum) {
  auto solver = batting::make_default_impact_solver(with_rule(OrientationRule::kMinimumSpeed));
  ImpactPlan plan;
  ASSERT_EQ(solver.solve(kCase1Start, 0.3, 0.5, Vec3::Zero(), plan), ImpactStatus::kOk);
  const double best = plan.world_v_paddle.norm();
  for (double dth : {-1e-3, 0.0, 1e-3})
    for (double dph : {-1e-3, 0.0, 1e-3}) {
      const Mat3 R = batting::paddle_rotation(plan.theta + dth, plan.phi + dph);
      const double speed = solver.rebound().paddle_velocity(R, plan.v_minus, plan.v_plus, plan.w_minus).norm();
      EXPECT_GE(speed, best - 1e-12);
    }
  // And it is no faster than the mirror law's paddle.
  auto mirror = batting::make_default_impact_solver();
  ImpactPlan m;
  ASSERT_EQ(mirror.solve(kCase1Start, 0.3, 0.5, Vec3::Zero(), m), ImpactStatus::kOk);
  EXPECT_LE(best, m.world_v_paddle.norm() + 1e-12);
}

// A user's own aerodynamics (speed-dependent drag) and rubber (any constant matrices).
TEST(ImpactSolver, UserModelsDropIn) {
  const ball::BallParams bp;
  auto model = ball::make_flight_model([](const auto& v, const auto&) { return 0.12 + 0.01 * v.norm(); },
                                       [](const auto&, const auto&) { return 0.0057; });
  // An anisotropic rubber (not rotation-symmetric about the normal), slightly coupled.
  Mat3 Avv, Avw, Awv, Aww;
  Avv << 0.35, 0.02, 0.0, -0.01, 0.25, 0.0, 0.0, 0.0, -0.75;
  Avw << 0.0, 0.012, 0.0, -0.016, 0.0, 0.0, 0.0, 0.0, 0.0;
  Awv << 0.0, -45.0, 0.0, 55.0, 0.0, 0.0, 0.0, 0.0, 0.0;
  Aww << 0.1, 0.0, 0.0, 0.0, -0.05, 0.0, 0.0, 0.0, 1.0;
  const ball::ReboundModel rubber = ball::ReboundModel::from_matrices(Avv, Avw, Awv, Aww);
  batting::ImpactSolver<decltype(model)> solver(model, rubber, bp);
  EXPECT_FALSE(solver.mirror_law());
  ImpactPlan plan;
  const ImpactStatus st = solver.solve(kCase1Start, 0.3, 0.5, Vec3::Zero(), plan);
  ASSERT_EQ(st, ImpactStatus::kOk) << batting::to_string(st);
  const ball::PostImpact post = rubber.apply(plan.world_R_paddle, plan.world_v_paddle, plan.v_minus, plan.w_minus);
  EXPECT_LT((post.v - plan.v_plus).norm(), 1e-12);
  const Vec3 local = plan.world_R_paddle.transpose() * post.w;
  EXPECT_LT(std::hypot(local.x(), local.y()), 1e-10);
  // The throw goes through the user's flight model.
  const ball::BallState land = accurate_flight(model, ball::BallState(plan.p_imp, plan.v_plus, plan.w_plus), 0.5);
  EXPECT_LT(land.p.norm(), 1e-9);
}

// ---- bad input: a status naming the problem, never an exception or a garbage plan ----
TEST(ImpactSolverBadInput, NonFiniteMeasurement) {
  auto solver = batting::make_default_impact_solver();
  ImpactPlan plan;
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    ball::BallState x = kCase1Start;
    x.v.y() = bad;
    EXPECT_EQ(solver.solve(x, 0.3, 0.5, Vec3::Zero(), plan), ImpactStatus::kInvalidMeasurement);
    x = kCase1Start;
    x.w.z() = bad;
    EXPECT_EQ(solver.solve(x, 0.3, 0.5, Vec3::Zero(), plan), ImpactStatus::kInvalidMeasurement);
  }
  EXPECT_FALSE(batting::usable(plan.status));
}

TEST(ImpactSolverBadInput, Intervals) {
  auto solver = batting::make_default_impact_solver();
  ImpactPlan plan;
  for (double bad : {0.0, -0.3, 1e-5, 100.0, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    EXPECT_EQ(solver.solve(kCase1Start, bad, 0.5, Vec3::Zero(), plan), ImpactStatus::kInvalidInterval) << bad;
    EXPECT_EQ(solver.solve(kCase1Start, 0.3, bad, Vec3::Zero(), plan), ImpactStatus::kInvalidInterval) << bad;
  }
}

TEST(ImpactSolverBadInput, TargetNotFiniteOrUnphysical) {
  auto solver = batting::make_default_impact_solver();
  ImpactPlan plan;
  EXPECT_EQ(solver.solve(kCase1Start, 0.3, 0.5, Vec3(std::nan(""), 0, 0), plan), ImpactStatus::kInvalidTarget);
  EXPECT_EQ(solver.solve(kCase1Start, 0.3, 0.5, Vec3(30.0, 0, 0), plan), ImpactStatus::kUnphysicalThrow);
  EXPECT_EQ(solver.solve(kCase1Start, 0.3, 0.5, Vec3(0, 0, 1e6), plan), ImpactStatus::kUnphysicalThrow);
}

TEST(ImpactSolverBadInput, ThrowEqualToIncomingHasNoNormal) {
  auto solver = batting::make_default_impact_solver();
  ImpactPlan pre;
  ASSERT_EQ(solver.predict(kCase1Start, 0.3, pre), ImpactStatus::kOk);
  // The target the ball reaches anyway: v+ = v-.
  const ball::BallState pass = accurate_flight(solver.model(), ball::BallState(pre.p_imp, pre.v_minus), 0.2);
  ImpactPlan plan;
  EXPECT_EQ(solver.solve(kCase1Start, 0.3, 0.2, pass.p, plan), ImpactStatus::kNoNormal);
}

TEST(ImpactSolverBadInput, OrientationOutOfRange) {
  ImpactOptions o;
  o.max_tilt = 0.2;  // case 1 needs about 0.52 rad
  auto solver = batting::make_default_impact_solver(o);
  ImpactPlan plan;
  EXPECT_EQ(solver.solve(kCase1Start, 0.3, 0.5, Vec3::Zero(), plan), ImpactStatus::kOrientationOutOfRange);
  o = ImpactOptions();
  o.theta_min = 0.0;  // the paper's theta in [0, pi] cannot send the ball towards -x
  auto paper = batting::make_default_impact_solver(o);
  EXPECT_EQ(paper.solve(kCase1Start, 0.3, 0.5, Vec3::Zero(), plan), ImpactStatus::kOrientationOutOfRange);
  // A throw downwards through the paddle: the ball would not be hit.
  auto solver2 = batting::make_default_impact_solver();
  ImpactPlan pre;
  ASSERT_EQ(solver2.predict(kCase1Start, 0.3, pre), ImpactStatus::kOk);
  const ImpactStatus st = solver2.solve(kCase1Start, 0.3, 0.3, pre.p_imp + Vec3(0.9, 0, -1.5), plan);
  EXPECT_TRUE(st == ImpactStatus::kOrientationOutOfRange || st == ImpactStatus::kNotApproaching)
      << batting::to_string(st);
}

TEST(ImpactSolverBadInput, InvalidOptionsThrowAtSetup) {
  ImpactOptions o;
  o.flight_max_step = -1.0;
  EXPECT_THROW(batting::make_default_impact_solver(o), std::invalid_argument);
  o = ImpactOptions();
  o.max_tilt = 7.0;
  try {
    batting::make_default_impact_solver(o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_tilt"), std::string::npos);
  }
}

// ---- real time: no heap allocation in a solve ------------------------------------------
TEST(ImpactSolverRealTime, SolveDoesNotAllocate) {
  for (auto rule : {OrientationRule::kSpinTarget, OrientationRule::kNormalVelocity}) {
    auto solver = batting::make_default_impact_solver(with_rule(rule));
    ImpactPlan plan;
    ball::BallState spinning = kCase1Start;
    spinning.w = Vec3(10, -20, 5);
    solver.solve(kCase1Start, 0.3, 0.5, Vec3::Zero(), plan);  // warm up
    juggler::test::AllocationCounter counter;
    Eigen::internal::set_is_malloc_allowed(false);
    const ImpactStatus a = solver.solve(kCase1Start, 0.3, 0.5, Vec3::Zero(), plan);
    const ImpactStatus b = solver.solve(spinning, 0.3, 0.5, Vec3::Zero(), plan);
    const ImpactStatus c = solver.solve(kCase1Start, std::nan(""), 0.5, Vec3::Zero(), plan);
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(counter.count(), 0u);
    EXPECT_EQ(a, ImpactStatus::kOk);
    EXPECT_EQ(b, ImpactStatus::kOk);
    EXPECT_EQ(c, ImpactStatus::kInvalidInterval);
  }
}

// ---- bounded work (docs/bad_input.md): every solve stops within its work budget ----------------
namespace {

// The stated bound (ImpactOptions::max_solve_work): the budget, plus the one orientation
// solve that may run past it (charged after it ends).
int work_bound(const ImpactOptions& o) {
  return o.max_solve_work + batting::detail::kOrientationIterationCost * o.orientation_lm.max_iterations;
}

}  // namespace

TEST(ImpactSolverWork, LongIntervalsAndExtremeSpinsStopAtTheWorkLimit) {
  auto solver = batting::make_default_impact_solver();
  ImpactPlan plan;
  // The reproducer: dt_in = 5 ran 486 ms and ended in kPredictionFailed. Its
  // backward mesh needs ~10^5 steps: refused before any flight (only the count is done).
  EXPECT_EQ(solver.solve(kCase1Start, 5.0, 0.5, Vec3::Zero(), plan), ImpactStatus::kWorkLimit);
  EXPECT_LE(plan.flight_work, 2 * solver.options().max_flight_steps / batting::detail::kMeshStepsPerCountUnit + 2);
  EXPECT_EQ(plan.stage1_iterations, 0);
  // A 5 s forward prediction (~6,900 steps) and a 10^4 rad/s spin (~4,400 steps for 0.5 s).
  ImpactOptions forward;
  forward.prediction = batting::PredictionMethod::kForward;
  auto fwd = batting::make_default_impact_solver(forward);
  EXPECT_EQ(fwd.solve(kCase1Start, 5.0, 0.5, Vec3::Zero(), plan), ImpactStatus::kWorkLimit);
  ball::BallState spinning = kCase1Start;
  spinning.w = Vec3(1e4, -1e4, 1e4);
  EXPECT_EQ(solver.solve(spinning, 0.3, 0.5, Vec3::Zero(), plan), ImpactStatus::kWorkLimit);
  // The status names the cause.
  EXPECT_NE(std::string(batting::to_string(ImpactStatus::kWorkLimit)).find("work limit"), std::string::npos);
  // A 1 s least-squares prediction of case 1 needs ~5,800 units: refused by the default
  // limits, solved (to the forward flight) when they are raised, so the limit, not the
  // solver, refused it.
  ImpactOptions generous;
  generous.max_flight_steps = 100000;
  generous.max_solve_work = 100000000;
  auto big = batting::make_default_impact_solver(generous);
  ImpactPlan pre;
  EXPECT_EQ(solver.predict(kCase1Start, 1.0, plan), ImpactStatus::kWorkLimit);
  ASSERT_EQ(big.predict(kCase1Start, 1.0, pre), ImpactStatus::kOk);
  EXPECT_GT(pre.flight_work, solver.options().max_solve_work);
  const ball::BallState forward_1s = accurate_flight(big.model(), kCase1Start, 1.0);
  EXPECT_LT((pre.p_imp - forward_1s.p).norm(), 1e-9);
}

TEST(ImpactSolverWork, ALowBudgetIsHonoured) {
  ImpactOptions o;
  o.max_solve_work = 600;
  auto solver = batting::make_default_impact_solver(o);
  ball::BallState spinning = kCase1Start;
  spinning.w = Vec3(30, -40, 20);   // a spin loop of several passes: ~1,500 units
  ImpactPlan plan;
  const ImpactStatus st = solver.solve(spinning, 0.6, 0.7, Vec3::Zero(), plan);
  EXPECT_TRUE(st == ImpactStatus::kWorkLimit || st == ImpactStatus::kNotConverged) << batting::to_string(st);
  EXPECT_LE(plan.flight_work, work_bound(o));
  auto full = batting::make_default_impact_solver();
  EXPECT_EQ(full.solve(spinning, 0.6, 0.7, Vec3::Zero(), plan), ImpactStatus::kOk);
  EXPECT_GT(plan.flight_work, o.max_solve_work);
}

TEST(ImpactSolverWork, HostileInputsStayWithinTheWorkBoundAndEveryOkPlanLands) {
  // Intervals up to the envelope's 5 s, speeds to 25 m/s, spins to 1.7e4 rad/s, targets
  // near the impact, 3 m away and far out of reach: the work of every solve is within the
  // stated bound (wall-clock free: counted, not timed), the iteration caps hold, and a
  // plan reported kOk lands on its target (independent integrator).
  const double dts[] = {0.0011, 0.3, 0.8, 1.2, 2.0, 5.0};
  const Vec3 vs[] = {Vec3(1.65, -0.2, 0.05), Vec3(20, 0, 15), Vec3(0, 0, 15), Vec3(0, 3, -15)};
  const Vec3 ws[] = {Vec3::Zero(), Vec3(40, -40, 40), Vec3(0, 300, 0), Vec3(1e4, -1e4, 1e4)};
  const Vec3 ds[] = {Vec3(0.02, 0, 0.01), Vec3(3, 1, 2), Vec3(1e3, 0, 0)};
  for (auto rule : {OrientationRule::kSpinTarget, OrientationRule::kNormalVelocity}) {
    auto solver = batting::make_default_impact_solver(with_rule(rule));
    const ImpactOptions& o = solver.options();
    int ok = 0, limited = 0, total = 0, most_work = 0;
    double worst_land = 0.0;
    for (double a : dts)
      for (double b : dts)
        for (const Vec3& v : vs)
          for (const Vec3& w : ws)
            for (const Vec3& d : ds) {
              const ball::BallState x(Vec3(0.25, 0.0, 0.4), v, w);
              ImpactPlan plan;
              const ImpactStatus st = solver.solve(x, a, b, x.p + v * a + d, plan);
              ++total;
              most_work = std::max(most_work, plan.flight_work);
              ASSERT_LE(plan.flight_work, work_bound(o)) << a << " " << b;
              ASSERT_LE(plan.spin_iterations, o.max_spin_iterations);
              ASSERT_LE(plan.stage1_iterations, o.lm.max_iterations);
              ASSERT_LE(plan.stage2_iterations, o.lm.max_iterations * std::max(plan.spin_iterations, 1));
              if (st == ImpactStatus::kWorkLimit) ++limited;
              if (st != ImpactStatus::kOk) continue;
              ++ok;
              ASSERT_TRUE(plan.world_v_paddle.allFinite() && plan.world_R_paddle.allFinite());
              const ball::PostImpact post =
                  solver.rebound().apply(plan.world_R_paddle, plan.world_v_paddle, plan.v_minus, plan.w_minus);
              const ball::BallState land = accurate_flight(solver.model(), ball::BallState(plan.p_imp, post.v, post.w), b);
              worst_land = std::max(worst_land, (land.p - (x.p + v * a + d)).norm());
            }
    std::printf("rule %d: %d hostile inputs, %d ok, %d at the work limit, most work %d units (bound %d), worst "
                "landing of an ok plan %.2e m\n",
                static_cast<int>(rule), total, ok, limited, most_work, work_bound(o), worst_land);
    EXPECT_GT(ok, 0);
    EXPECT_GT(limited, 0);
    EXPECT_LT(worst_land, 1e-8);
  }
}
