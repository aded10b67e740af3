// The juggling loop (juggling::BasicJuggler and its collaborators): the schedule, the
// configuration checks, the first plan against the impact solver's own plan, bad input,
// re-planning during the flight (continuity of the paddle reference, commit time),
// bounded memory, and user collaborators (a paddle policy, a solver) plugged in.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <juggler/ball/dopri5.h>
#include <juggler/juggling/juggler.h>

using namespace juggler;
using ::testing::HasSubstr;

namespace {
// Case 1 of docs/model.md section 7, typed in from the table (an independent oracle of
// the scenario files).
juggling::JugglerConfig case1() {
  juggling::JugglerConfig c;
  c.schedule.intervals.assign(10, 0.5);
  c.schedule.intervals[0] = 0.3;
  c.schedule.rule = juggling::TargetRule::kPreviousImpact;
  c.schedule.first_target = Vec3::Zero();
  return c;
}
const ball::BallState kCase1Start(Vec3(0.25, 0.0, 0.4), Vec3(1.65, -0.2, 0.05));

ball::BallState fly(const ball::BallState& x0, double T) {
  ball::Dopri5Options o;
  o.rtol = o.atol = 1e-13;
  return ball::integrate_dopri5(ball::make_flight_model(ball::BallParams()), x0, 0.0, T, o).state;
}
}  // namespace

TEST(Schedule, Case3TimingModes) {
  juggling::Schedule s;
  s.intervals = {0.3, 0.6, 0.55, 0.5, 0.45, 0.4, 0.35, 0.3};
  s.timing = juggling::TimingMode::kPaper;
  ASSERT_EQ(s.impacts(), 8);
  EXPECT_NEAR(s.impact_time(8), 0.3 + 0.6 + 0.55 + 0.5 + 0.45 + 0.4 + 0.35 + 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(s.dt_in(1), 0.3);
  EXPECT_DOUBLE_EQ(s.dt_out(1), 0.6);   // first impact: the interval that follows
  EXPECT_DOUBLE_EQ(s.dt_out(2), 0.6);   // paper: the interval of the same iteration
  EXPECT_DOUBLE_EQ(s.dt_out(3), 0.55);
  EXPECT_DOUBLE_EQ(s.next_interval(3), 0.5);
  s.timing = juggling::TimingMode::kConsistent;
  EXPECT_DOUBLE_EQ(s.dt_out(2), 0.55);
  EXPECT_DOUBLE_EQ(s.dt_out(3), 0.5);
  EXPECT_DOUBLE_EQ(s.dt_out(8), 0.3);   // the last impact reuses the interval before it
}

TEST(Schedule, ValidationNamesTheField) {
  juggling::Schedule s;
  s.intervals = {0.3, 0.5, 0.5, -1.0};
  try {
    s.validate();
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Schedule.intervals[3]"));
  }
  juggling::Schedule e;
  EXPECT_THROW(e.validate(), std::invalid_argument);
}

TEST(JugglerConfig, ValidationNamesTheField) {
  auto expect = [](juggling::JugglerConfig c, const char* field) {
    try {
      c.validate();
      ADD_FAILURE() << "expected an error naming " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(field));
    }
  };
  juggling::JugglerConfig c = case1();
  EXPECT_NO_THROW(c.validate());
  c.rest[juggling::kLeft].position.x() = std::numeric_limits<double>::quiet_NaN();
  expect(c, "JugglerConfig.rest[left]");
  c = case1();
  c.rest[juggling::kRight].rotation(0, 0) = 2.0;
  expect(c, "JugglerConfig.rest[right].rotation");
  c = case1();
  c.rest[juggling::kRight].linear_velocity.x() = 1.0;
  expect(c, "zero twist");
  c = case1();
  c.commit_time = -1;
  expect(c, "JugglerConfig.commit_time = -1");
  c = case1();
  c.history = 1;
  expect(c, "JugglerConfig.history = 1");
}

TEST(Juggler, FirstPlanIsTheSolversPlanAndBadInputIsRefused) {
  juggling::Juggler j = juggling::make_default_juggler(case1());
  ASSERT_TRUE(juggling::usable(j.start(0.0, kCase1Start)));
  ASSERT_EQ(j.planned_impacts(), 1);
  const juggling::ImpactRecord& r = *j.record(1);
  // The same solve done directly: the loop adds nothing to the plan.
  auto solver = batting::make_default_impact_solver();
  batting::ImpactPlan direct;
  ASSERT_TRUE(batting::usable(solver.solve(kCase1Start, 0.3, 0.5, Vec3::Zero(), direct)));
  EXPECT_EQ(r.plan.p_imp, direct.p_imp);
  EXPECT_EQ(r.plan.v_plus, direct.v_plus);
  EXPECT_EQ(r.paddle, juggling::kLeft);              // impact 1 of case 1 is near the left rest pose
  EXPECT_NEAR(r.planned_time, 0.3, 1e-15);
  EXPECT_EQ(r.expected_position, r.plan.p_imp);       // docs/model.md 7: p_expected_1 = stage-1 prediction
  planning::MotionSample m;
  ASSERT_TRUE(planning::usable(j.reference(juggling::kLeft, 0.3, m)));
  EXPECT_LT((m.position - r.plan.world_p_paddle).norm(), 1e-12);
  EXPECT_LT((m.linear_velocity - r.plan.world_v_paddle).norm(), 1e-9);
  ASSERT_TRUE(planning::usable(j.reference(juggling::kRight, 0.3, m)));   // the right paddle holds its rest pose
  EXPECT_LT((m.position - j.config().rest[juggling::kRight].position).norm(), 1e-15);

  ball::BallState after = fly(kCase1Start, 0.3);
  after.v = r.plan.v_plus;
  EXPECT_EQ(j.on_impact_state(2, 0.3, 0.3, after, 0.301).status, juggling::JugglerStatus::kInvalidInput);  // out of order
  ball::BallState nan = after;
  nan.p.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(j.on_impact_state(1, 0.3, 0.3, nan, 0.301).status, juggling::JugglerStatus::kInvalidInput);
  EXPECT_EQ(j.on_impact_state(1, 0.3, 0.3, after, 0.9).status, juggling::JugglerStatus::kTooLate);
  EXPECT_EQ(j.on_impact_state(1, 0.3, 0.31, after, 0.301).status, juggling::JugglerStatus::kInvalidInput);  // t_now < t_state
  ASSERT_TRUE(juggling::usable(j.on_impact_state(1, 0.3, 0.3, after, 0.301).status));
  EXPECT_EQ(j.record(2)->paddle, juggling::kRight);
  EXPECT_EQ(j.record(2)->target, after.p);           // case 1: aimed at the previous impact point
  EXPECT_EQ(j.record(2)->expected_position, r.target);
  EXPECT_EQ(j.record(3), nullptr);
  EXPECT_EQ(j.record(0), nullptr);
}

TEST(Juggler, ReplanKeepsThePaddleContinuousAndCommits) {
  juggling::Juggler j = juggling::make_default_juggler(case1());
  ASSERT_TRUE(juggling::usable(j.start(0.0, kCase1Start)));
  const juggling::ImpactRecord first = *j.record(1);
  // A re-plan at t = 0.1 from the exact state then: the same impact, to solver precision.
  const double t = 0.1;
  const ball::BallState at_t = fly(kCase1Start, t);
  planning::MotionSample before, after;
  j.reference(juggling::kLeft, t, before);
  ASSERT_EQ(j.replan(t, at_t, t).status, juggling::JugglerStatus::kOk);
  j.reference(juggling::kLeft, t, after);
  EXPECT_LT((before.position - after.position).norm(), 1e-12);          // no jump in pose
  EXPECT_LT((before.linear_velocity - after.linear_velocity).norm(), 1e-12);  // nor in twist
  EXPECT_LT((before.rotation - after.rotation).norm(), 1e-12);
  EXPECT_LT((before.angular_velocity - after.angular_velocity).norm(), 1e-12);
  const juggling::ImpactRecord& re = *j.record(1);
  EXPECT_EQ(re.replans, 1);
  EXPECT_EQ(j.planned_impacts(), 1);
  EXPECT_EQ(re.paddle, first.paddle);
  EXPECT_EQ(re.expected_position, first.expected_position);  // the expectation of the first plan
  EXPECT_LT((re.plan.p_imp - first.plan.p_imp).norm(), 1e-9);
  EXPECT_LT((re.plan.v_plus - first.plan.v_plus).norm(), 1e-8);
  j.reference(juggling::kLeft, 0.3, after);
  EXPECT_LT((after.position - re.plan.world_p_paddle).norm(), 1e-12);   // the paddle reaches the new impact state
  // Within commit_time (0.05 s) of the impact nothing changes.
  const ball::BallState late = fly(kCase1Start, 0.26);
  EXPECT_EQ(j.replan(0.26, late, 0.26).action, juggling::LoopAction::kCommitted);
  EXPECT_EQ(j.record(1)->replans, 1);
  // A worse estimate moves the plan, and the other paddle's reference does not change.
  planning::MotionSample right_before, right_after;
  j.reference(juggling::kRight, 0.2, right_before);
  ball::BallState off = fly(kCase1Start, 0.15);
  off.v.x() += 0.05;
  ASSERT_TRUE(juggling::usable(j.replan(0.15, off, 0.15).status));
  EXPECT_GT((j.record(1)->plan.p_imp - first.plan.p_imp).norm(), 1e-3);
  j.reference(juggling::kRight, 0.2, right_after);
  EXPECT_EQ(right_before.position, right_after.position);
  EXPECT_EQ(j.replan(0.2, off, 0.1).status, juggling::JugglerStatus::kInvalidInput);  // delivered before measured
}

TEST(Juggler, TheLastImpactIsFinishedNotAStatus) {
  // After the last impact nothing is left to plan: kOk (a normal outcome, not a
  // degradation), the detail in LoopOutcome::action (docs/architecture.md, "Statuses").
  juggling::JugglerConfig c = case1();
  c.schedule.intervals.assign(2, 0.5);
  c.schedule.intervals[0] = 0.3;
  juggling::Juggler j = juggling::make_default_juggler(c);
  ASSERT_TRUE(juggling::usable(j.start(0.0, kCase1Start)));
  double t = 0.3;
  for (int k = 1; k <= 2; ++k) {
    const juggling::ImpactRecord r = *j.record(k);
    const ball::BallState after(r.plan.p_imp, r.plan.v_plus, r.plan.w_plus);
    const juggling::LoopOutcome o = j.on_impact_state(k, t, t, after, t);
    ASSERT_TRUE(juggling::usable(o.status)) << k << ": " << juggling::to_string(o.status);
    if (k == 2) {
      EXPECT_EQ(o.status, juggling::JugglerStatus::kOk);
    }
    EXPECT_EQ(o.action, k < 2 ? juggling::LoopAction::kPlanned : juggling::LoopAction::kFinished) << k;
    t += 0.5;
  }
  EXPECT_EQ(j.planned_impacts(), 2);  // nothing planned after the last impact
  EXPECT_STREQ(juggling::to_string(juggling::LoopAction::kFinished), "finished: last impact reached");
}

TEST(Juggler, HistoryIsBounded) {
  // 2,000 impacts with a history of 8 records: only the last 8 are kept (memory does not
  // grow with the run), and they are the right ones.
  juggling::JugglerConfig c = case1();
  c.schedule.intervals.assign(2000, 0.5);
  c.schedule.intervals[0] = 0.3;
  c.history = 8;
  juggling::Juggler j = juggling::make_default_juggler(c);
  ASSERT_TRUE(juggling::usable(j.start(0.0, kCase1Start)));
  double t = 0.3;
  for (int k = 1; k < 40; ++k) {
    const juggling::ImpactRecord r = *j.record(k);
    ball::BallState after(r.plan.p_imp, r.plan.v_plus, r.plan.w_plus);
    ASSERT_TRUE(juggling::usable(j.on_impact_state(k, t, t, after, t).status)) << k;
    t += 0.5;
  }
  EXPECT_EQ(j.planned_impacts(), 40);
  EXPECT_EQ(j.record(32), nullptr);
  for (int k = 33; k <= 40; ++k) ASSERT_NE(j.record(k), nullptr) << k;
  EXPECT_EQ(j.record(40)->index, 40);
  EXPECT_NEAR(j.record(40)->planned_time, 0.3 + 39 * 0.5, 1e-9);
}

namespace {
// A user's paddle policy: always the right paddle (a one-hand bounce).
struct RightOnly {
  int choose(int, const batting::ImpactPlan&, const std::array<planning::MotionState, 2>&, int) const {
    return juggling::kRight;
  }
};
// A user's solver wrapping the default one, counting its calls.
struct CountingSolver {
  batting::ImpactSolver<> inner = batting::make_default_impact_solver();
  int calls = 0;
  batting::ImpactStatus solve(const ball::BallState& m, double dt_in, double dt_out, const Vec3& target,
                              batting::ImpactPlan& plan) {
    ++calls;
    return inner.solve(m, dt_in, dt_out, target, plan);
  }
};
}  // namespace

TEST(Juggler, TakesTheUsersCollaborators) {
  juggling::BasicJuggler<CountingSolver, juggling::MinAccelPlanner, RightOnly> j(case1(), CountingSolver{});
  ASSERT_TRUE(juggling::usable(j.start(0.0, kCase1Start)));
  EXPECT_EQ(j.record(1)->paddle, juggling::kRight);   // the default policy would pick the left one
  EXPECT_EQ(j.solver().calls, 1);
  planning::MotionSample m;
  j.reference(juggling::kRight, 0.3, m);
  EXPECT_LT((m.position - j.record(1)->plan.world_p_paddle).norm(), 1e-12);
  j.reference(juggling::kLeft, 0.3, m);
  EXPECT_LT((m.position - j.config().rest[juggling::kLeft].position).norm(), 1e-15);
}
