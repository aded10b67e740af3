// Every status enum of the library, one test each (docs/architecture.md, "Statuses"): the
// name table covers every enumerator (status_name never says "unknown status" for a
// declared value), the C++ names are kCamel, and the outcomes that are neither
// degradations nor failures (converged by a test, stopped at an event, a zero duration,
// collecting, a new window, finished, committed, joints saturated, a dropped frame) have
// no positive code, nor a failure code where they are a normal event. Where the outcome
// can be produced cheaply it is, and its status checked; the loop's finished and
// committed are in test_juggling.cpp, CLIK's saturation in test_timing.cpp.
#include <gtest/gtest.h>

#include <cstddef>
#include <cstring>
#include <string>

#include <juggler/ball/dopri5.h>
#include <juggler/ball/events.h>
#include <juggler/ball/rebound.h>
#include <juggler/batting/impact_plan.h>
#include <juggler/estimation/ball_estimator.h>
#include <juggler/runtime/camera_pipeline.h>
#include <juggler/runtime/executive.h>
#include <juggler/juggling/clearance.h>
#include <juggler/juggling/interval_decision.h>
#include <juggler/juggling/siteswap.h>
#include <juggler/juggling/loop.h>
#include <juggler/nls/levenberg_marquardt.h>
#include <juggler/juggling/motion_check.h>
#include <juggler/planning/status.h>
#include <juggler/robot/clik.h>
#include <juggler/sim/camera.h>
#include <juggler/sim/paddles.h>
#include <juggler/sim/result.h>

using namespace juggler;

namespace {

bool is_kcamel(const char* id) {
  if (id[0] != 'k' || !(id[1] >= 'A' && id[1] <= 'Z')) return false;
  for (const char* c = id; *c; ++c)
    if (!((*c >= 'a' && *c <= 'z') || (*c >= 'A' && *c <= 'Z') || (*c >= '0' && *c <= '9'))) return false;
  return true;
}

// The table has one row per enumerator of `all` (the enum's every value, typed in here),
// each with a text of its own, a kCamel name, and to_string gives the table's text.
template <typename E, std::size_t N, std::size_t M>
void expect_names_cover(const StatusName<E> (&table)[N], const E (&all)[M]) {
  EXPECT_EQ(N, M) << "the table and the enum's list differ in length";
  for (const E e : all) {
    EXPECT_STRNE(status_name(table, e), "unknown status") << static_cast<int>(e);
    EXPECT_STREQ(to_string(e), status_name(table, e)) << static_cast<int>(e);
  }
  for (std::size_t i = 0; i < N; ++i) {
    EXPECT_TRUE(is_kcamel(table[i].id)) << table[i].id;
    EXPECT_GT(std::strlen(table[i].text), 0u) << table[i].id;
    for (std::size_t k = 0; k < i; ++k) EXPECT_STRNE(table[k].text, table[i].text) << table[i].id;
  }
}

// The table has no row named `id` (a member that became a field or a detail).
template <typename E, std::size_t N>
bool has_member(const StatusName<E> (&table)[N], const char* id) {
  for (std::size_t i = 0; i < N; ++i)
    if (std::strcmp(table[i].id, id) == 0) return true;
  return false;
}

TEST(Status, FlightStatus) {
  using S = ball::FlightStatus;
  static_assert(is_status_enum_v<S>);
  const S all[] = {S::kOk, S::kInvalidState, S::kInvalidDuration, S::kInvalidOptions, S::kInvalidModel,
                   S::kStepSizeUnderflow, S::kMaxStepsExceeded, S::kNonFinite};
  expect_names_cover(ball::kFlightStatusNames, all);
  for (const S s : all) EXPECT_LE(static_cast<int>(s), 0) << to_string(s);  // nothing degraded
  // an event and a zero duration are kOk, the event in FlightResult::event_hit()
  const ball::FlightModel<> vacuum = ball::drag_free_model();
  const ball::BallState x0(Vec3(0, 0, 1.0), Vec3::Zero(), Vec3::Zero());
  const ball::FlightResult hit =
      ball::integrate_dopri5(vacuum, x0, 0.0, 2.0, ball::Dopri5Options(), ball::plane_contact_event(Vec3::Zero(), Vec3::UnitZ(), 0.02));
  EXPECT_EQ(hit.status, S::kOk);
  EXPECT_TRUE(hit.event_hit());
  EXPECT_NEAR(hit.state.p.z(), 0.02, 1e-9);
  const ball::FlightResult zero = ball::integrate_dopri5(vacuum, x0, 0.0, 0.0);
  EXPECT_EQ(zero.status, S::kOk);
  EXPECT_FALSE(zero.event_hit());
  EXPECT_FALSE(has_member(ball::kFlightStatusNames, "kEvent") || has_member(ball::kFlightStatusNames, "kZeroDuration"));
}

TEST(Status, ReboundStatus) {
  using S = ball::ReboundStatus;
  static_assert(is_status_enum_v<S>);
  const S all[] = {S::kOk, S::kLeastSquares, S::kNotApproaching, S::kInvalidInput};
  expect_names_cover(ball::kReboundStatusNames, all);
  EXPECT_TRUE(is_degraded(S::kLeastSquares));    // v+ met in least squares only
  EXPECT_TRUE(is_degraded(S::kNotApproaching));  // no rebound returned: the caller must know
  EXPECT_TRUE(is_failure(S::kInvalidInput));
}

// r = (10 (x1 - x0^2), 1 - x0): Rosenbrock, minimum 0 at (1, 1).
struct Rosenbrock {
  static constexpr int NUM_PARAMETERS = 2, NUM_RESIDUALS = 2;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = T(10.0) * (x[1] - x[0] * x[0]);
    r[1] = T(1.0) - x[0];
    return true;
  }
};

TEST(Status, LmStatusAndItsCriterion) {
  using S = nls::LmStatus;
  static_assert(is_status_enum_v<S>);
  static_assert(!is_status_enum_v<nls::LmCriterion>);  // a detail of kOk, not a status
  const S all[] = {S::kOk, S::kMaxIterations, S::kStalled, S::kResidualFailed, S::kNonFinite, S::kInvalidInput};
  expect_names_cover(nls::kLmStatusNames, all);
  const nls::LmCriterion criteria[] = {nls::LmCriterion::kNone, nls::LmCriterion::kGradient, nls::LmCriterion::kFunction,
                                       nls::LmCriterion::kStep};
  expect_names_cover(nls::kLmCriterionNames, criteria);
  EXPECT_FALSE(has_member(nls::kLmStatusNames, "kConvergedFunction") || has_member(nls::kLmStatusNames, "kConvergedStep"));
  // Converged solves are kOk whatever the test that stopped them: not degraded.
  nls::LevenbergMarquardt<Rosenbrock> solver;
  Eigen::Vector2d x(-1.2, 1.0);
  const nls::LmSummary s = solver.solve(Rosenbrock{}, x);
  EXPECT_EQ(s.status, S::kOk) << to_string(s.status);
  EXPECT_NE(s.converged_by, nls::LmCriterion::kNone);
  EXPECT_FALSE(is_degraded(s.status));
  Eigen::Vector2d at(1.0, 1.0);  // the zero residual: the gradient test
  const nls::LmSummary z = solver.solve(Rosenbrock{}, at);
  EXPECT_EQ(z.status, S::kOk);
  EXPECT_EQ(z.converged_by, nls::LmCriterion::kGradient);
  // Degraded means no test was met: the iteration cap.
  nls::LmOptions capped;
  capped.max_iterations = 1;
  nls::LevenbergMarquardt<Rosenbrock> one(capped);
  Eigen::Vector2d y(-1.2, 1.0);
  const nls::LmSummary c = one.solve(Rosenbrock{}, y);
  EXPECT_EQ(c.status, S::kMaxIterations);
  EXPECT_TRUE(is_degraded(c.status));
  EXPECT_EQ(c.converged_by, nls::LmCriterion::kNone);
}

TEST(Status, CovarianceStatus) {
  using S = nls::CovarianceStatus;
  static_assert(is_status_enum_v<S>);
  const S all[] = {S::kOk, S::kPseudoInverse, S::kRankDeficient, S::kNotSolved, S::kNonFinite, S::kTooFewResiduals,
                   S::kInvalidOptions};
  expect_names_cover(nls::kCovarianceStatusNames, all);
  EXPECT_TRUE(is_degraded(S::kPseudoInverse));  // rank deficient: the pseudo-inverse, a lesser answer
}

TEST(Status, PlanStatus) {
  using S = planning::PlanStatus;
  static_assert(is_status_enum_v<S>);
  const S all[] = {S::kOk,          S::kTimeClamped,  S::kToleranceNotReached, S::kInvalidDuration,
                   S::kNonFiniteInput, S::kNotRotation, S::kNotConverged,       S::kNotPlanned};
  expect_names_cover(planning::kPlanStatusNames, all);
  // a clamped time is a genuine degradation: the sample is not at the time asked for
  EXPECT_TRUE(is_degraded(S::kTimeClamped));
}

TEST(Status, MotionCheckStatus) {
  using S = juggling::MotionCheckStatus;
  static_assert(is_status_enum_v<S>);
  const S all[] = {S::kOk, S::kNotReached, S::kInvalidInput, S::kFailed};
  expect_names_cover(juggling::kMotionCheckStatusNames, all);
}

TEST(Status, ImpactStatus) {
  using S = batting::ImpactStatus;
  static_assert(is_status_enum_v<S>);
  const S all[] = {S::kOk,
                   S::kNotConverged,
                   S::kInvalidMeasurement,
                   S::kInvalidInterval,
                   S::kInvalidTarget,
                   S::kUnphysicalThrow,
                   S::kNoNormal,
                   S::kOrientationOutOfRange,
                   S::kPaddleTooFast,
                   S::kNotApproaching,
                   S::kPredictionFailed,
                   S::kThrowFailed,
                   S::kOrientationFailed,
                   S::kInvalidOptions,
                   S::kWorkLimit};
  expect_names_cover(batting::kImpactStatusNames, all);
}

TEST(Status, ClikStatus) {
  using S = robot::ClikStatus;
  static_assert(is_status_enum_v<S>);
  const S all[] = {S::kOk,           S::kVelocityLimited, S::kJointLimitSlowed, S::kNearSingular,
                   S::kSecondaryLimited, S::kInvalidInput, S::kNumericalFailure};
  expect_names_cover(robot::kClikStatusNames, all);
  // saturation is the designed behaviour: ClikResult::saturated_joints, not a status
  EXPECT_FALSE(has_member(robot::kClikStatusNames, "kJointSaturated"));
  // the executive counts the usable codes 0..4, one slot each
  EXPECT_EQ(runtime::ExecutiveStats().clik_status_counts.size(), static_cast<std::size_t>(S::kSecondaryLimited) + 1);
}

TEST(Status, EstimatorStatus) {
  using S = estimation::EstimatorStatus;
  static_assert(is_status_enum_v<S>);
  const S all[] = {S::kOk,          S::kSuspect,      S::kNotConverged, S::kNonFiniteInput, S::kInvalidCovariance,
                   S::kTimeNotIncreasing, S::kEmptyWindow, S::kWindowTooShort, S::kFitFailed, S::kInvalidQuery};
  expect_names_cover(estimation::kEstimatorStatusNames, all);
  EXPECT_FALSE(has_member(estimation::kEstimatorStatusNames, "kCollecting") ||
               has_member(estimation::kEstimatorStatusNames, "kNewWindow"));
  // collecting (fewer than min_frames frames) is kOk, with no estimate yet
  estimation::BallEstimator e;
  const Mat3 R = Mat3::Identity() * 1e-6;
  EXPECT_EQ(e.update(0.0, Vec3(0, 0, 1), R), S::kOk);
  EXPECT_FALSE(e.has_estimate());
  EXPECT_FALSE(e.new_window());
  EXPECT_EQ(e.update(0.0, Vec3(0, 0, 1), R), S::kTimeNotIncreasing);  // bad input is still a failure
}

TEST(Status, IntervalStatus) {
  using S = juggling::IntervalStatus;
  static_assert(is_status_enum_v<S>);
  const S all[] = {S::kOk, S::kInfeasible, S::kNoPlan, S::kInvalidRange};
  expect_names_cover(juggling::kIntervalStatusNames, all);
}

TEST(Status, SiteswapStatus) {
  using S = juggling::SiteswapStatus;
  static_assert(is_status_enum_v<S>);
  const S all[] = {S::kOk, S::kEmpty, S::kBadCharacter, S::kTooLong, S::kCollision, S::kNonIntegerMean, S::kNoBall};
  expect_names_cover(juggling::kSiteswapStatusNames, all);
  for (const S s : all) EXPECT_LE(static_cast<int>(s), 0) << to_string(s);  // a pattern is valid or refused
  juggling::Siteswap sw;
  EXPECT_EQ(juggling::parse_siteswap("31", sw), S::kOk);
}

TEST(Status, ClearanceStatus) {
  using S = juggling::ClearanceStatus;
  static_assert(is_status_enum_v<S>);
  const S all[] = {S::kOk, S::kInvalidInput, S::kFlightFailed, S::kPaddleFailed};
  expect_names_cover(juggling::kClearanceStatusNames, all);
  // A margin violated is a finding (ClearanceResult::violates), not a status.
  EXPECT_FALSE(has_member(juggling::kClearanceStatusNames, "kViolated"));
  const juggling::BallFlight a{ball::BallState(Vec3(0, 0, 1), Vec3::Zero()), 0.0, 0.02};
  const juggling::BallFlight b{ball::BallState(Vec3(0.01, 0, 1), Vec3::Zero()), 0.0, 0.02};
  juggling::ClearanceOptions o;
  o.margin = 0.1;
  const juggling::ClearanceResult r = juggling::ball_clearance(ball::drag_free_model(), a, b, 0.0, 0.1, o);
  EXPECT_EQ(r.status, S::kOk);
  EXPECT_TRUE(r.violates);
}

TEST(Status, JugglerStatusAndLoopAction) {
  using S = juggling::JugglerStatus;
  static_assert(is_status_enum_v<S>);
  static_assert(!is_status_enum_v<juggling::LoopAction>);  // the detail of a kOk, not a status
  const S all[] = {S::kOk, S::kDegraded, S::kInfeasible, S::kInvalidInput, S::kImpactFailed, S::kPlanningFailed,
                   S::kTooLate, S::kInfeasibleRefused};
  expect_names_cover(juggling::kJugglerStatusNames, all);
  const juggling::LoopAction actions[] = {juggling::LoopAction::kPlanned, juggling::LoopAction::kFinished,
                                          juggling::LoopAction::kCommitted};
  expect_names_cover(juggling::kLoopActionNames, actions);
  EXPECT_FALSE(has_member(juggling::kJugglerStatusNames, "kFinished") ||
               has_member(juggling::kJugglerStatusNames, "kCommitted"));
  const juggling::LoopOutcome o;
  EXPECT_EQ(o.status, S::kOk);
  EXPECT_EQ(o.action, juggling::LoopAction::kPlanned);
}

TEST(Status, ExecutiveStatus) {
  using S = runtime::ExecutiveStatus;
  static_assert(is_status_enum_v<S>);
  const S all[] = {S::kOk,          S::kInvalidInput,  S::kNotStarted,      S::kPlanningFailed, S::kInfeasibleRefused,
                   S::kClikFailed,  S::kBallLost,      S::kSourceSilent,    S::kPlannerStalled, S::kStopping,
                   S::kStopped};
  expect_names_cover(runtime::kExecutiveStatusNames, all);
  EXPECT_TRUE(is_failure(S::kClikFailed));
  // after a failure tick's command is valid: the return to rest is usable, degraded
  EXPECT_TRUE(usable(S::kStopping) && is_degraded(S::kStopping) && is_degraded(S::kStopped));
}

TEST(Status, FrameStatus) {
  using S = runtime::FrameStatus;
  static_assert(is_status_enum_v<S>);
  const S all[] = {S::kOk, S::kQueueFull, S::kInvalidInput};
  expect_names_cover(runtime::kFrameStatusNames, all);
  EXPECT_TRUE(is_failure(S::kQueueFull));
}

TEST(Status, SimStatus) {
  using S = sim::SimStatus;
  static_assert(is_status_enum_v<S>);
  const S all[] = {S::kOk,          S::kOutOfEnvelope, S::kDropped,       S::kPlanningFailed, S::kRobotFailed,
                   S::kFlightFailed, S::kInvalidInput, S::kInfeasible, S::kInternalError, S::kOutputFailed};
  expect_names_cover(sim::kSimStatusNames, all);
  // the RESULT line's status=... is one word
  for (const S s : all) EXPECT_EQ(std::string(to_string(s)).find(' '), std::string::npos) << to_string(s);
  EXPECT_TRUE(is_failure(S::kInternalError) && is_failure(S::kOutputFailed));
}

TEST(Status, FrameFateIsAFateNotAStatus) {
  using F = sim::FrameFate;
  static_assert(!is_status_enum_v<F>);  // no usable / is_failure: a dropped frame is no failure
  const F all[] = {F::kSeen, F::kOutlier, F::kDropped, F::kBurst, F::kOccluded, F::kOutOfView, F::kInvalidInput};
  expect_names_cover(sim::kFrameFateNames, all);
  for (const F f : all) EXPECT_GE(static_cast<int>(f), 0) << to_string(f);  // no failure code for a camera event
  EXPECT_TRUE(sim::delivered(F::kSeen) && sim::delivered(F::kOutlier));
  for (const F f : {F::kDropped, F::kBurst, F::kOccluded, F::kOutOfView, F::kInvalidInput})
    EXPECT_FALSE(sim::delivered(f)) << to_string(f);
}

}  // namespace
