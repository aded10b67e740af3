// The interval chosen online, within the robot's limits, and patterns (docs/timing.md):
// patterns and their validation, the interval choice against closed-form costs and
// constraints, the feasibility preview against a dense 1 kHz CLIK run, the loop reporting
// and refusing infeasible fixed intervals before execution, CLIK within its position and
// velocity bounds, and the allocations of a choice.
#define EIGEN_RUNTIME_NO_MALLOC
#include "alloc_counter.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>

#include "juggler/batting/impact_solver.h"
#include "juggler/juggling/interval_choice.h"
#include "juggler/juggling/pattern.h"
#include "juggler/juggling/timing.h"
#include "juggler/robot/clik.h"
#include "juggler/robot/feasibility.h"
#include "juggler/config/scenario.h"

// malloc counting (NLopt is C: it allocates with malloc, not operator new).
#include "malloc_counter.h"

using namespace juggler;
using ::testing::HasSubstr;
using VecX = Eigen::VectorXd;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string example(const std::string& relative) { return std::string(JUGGLER_SOURCE_DIR) + "/examples/" + relative; }

sim::Scenario scenario(const std::string& relative) {
  sim::Scenario s = sim::load_scenario(example(relative));
  s.output_dir.clear();
  return s;
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {  // std::invalid_argument, or the scenario reader's error
    return e.what();
  }
  return "(no error)";
}

// ---- synthetic candidates: closed-form figures of dt ------------------------------------
struct Synthetic {
  double (*speed)(double) = nullptr;   // joint speed ratio
  double (*margin)(double) = nullptr;  // position margin
  double (*accel)(double) = nullptr;   // paddle acceleration
  bool unusable = false;
  int calls = 0;
  static bool run(void* user, double dt, juggling::CandidateFigures& out) {
    Synthetic& s = *static_cast<Synthetic*>(user);
    ++s.calls;
    out.usable = !s.unusable;
    out.checked = true;
    out.motion.joint_speed_ratio = s.speed ? s.speed(dt) : 0.1;
    out.motion.position_margin = s.margin ? s.margin(dt) : 0.3;
    out.paddle_acceleration = s.accel ? s.accel(dt) : 1.0;
    out.paddle_speed = 1.0;
    return true;
  }
};

juggling::IntervalChoiceOptions options(juggling::IntervalCost cost) {
  juggling::IntervalChoiceOptions o;
  o.cost = cost;
  return o;
}

}  // namespace

// ---- patterns -------------------------------------------------------------------------------

TEST(Pattern, RepeatsItsCycleAndApexGivesTheDragFreeFlightTime) {
  juggling::Pattern p;
  p.throws = {juggling::Throw::fixed_interval(juggling::kLeft, 0.5), juggling::Throw::fixed_interval(juggling::kRight, 0.4),
              juggling::Throw::ranged(juggling::kRight, 0.3, 0.8, 0.6)};
  p.cycle = 2;
  p.impacts = 10;
  ASSERT_NO_THROW(p.validate());
  // Impacts 1-3 do the throws; past them the last two repeat: 4 -> throws[1], 5 -> [2], 6 -> [1].
  EXPECT_EQ(&p.at(1), &p.throws[0]);
  EXPECT_EQ(&p.at(3), &p.throws[2]);
  EXPECT_EQ(&p.at(4), &p.throws[1]);
  EXPECT_EQ(&p.at(5), &p.throws[2]);
  EXPECT_EQ(&p.at(6), &p.throws[1]);
  EXPECT_EQ(p.impact_count(), 10);
  EXPECT_DOUBLE_EQ(p.interval(0), p.first_interval);
  EXPECT_DOUBLE_EQ(p.interval(3), 0.6);          // the desired interval of a range
  EXPECT_DOUBLE_EQ(p.longest_interval(3), 0.8);  // its max
  // Drag-free: from z0 up to h and down to z1 takes sqrt(2(h-z0)/g) + sqrt(2(h-z1)/g).
  const double g = 9.81;
  EXPECT_NEAR(juggling::apex_interval(0.0, 0.0, g / 8.0, g), 1.0, 1e-15);                 // 0.5 s up, 0.5 down
  EXPECT_NEAR(juggling::apex_interval(0.0, g / 8.0 - g / 32.0, g / 8.0, g), 0.75, 1e-15);  // 0.5 up, 0.25 down
  EXPECT_TRUE(std::isnan(juggling::apex_interval(0.2, 0.0, 0.1, g)));                       // apex below the start
}

TEST(Pattern, ValidationNamesThePatternTheThrowAndTheField) {
  auto bad = [](auto edit) {
    juggling::Pattern p;
    p.name = "demo";
    p.throws = {juggling::Throw::fixed_interval(juggling::kLeft, 0.5), juggling::Throw::fixed_interval(juggling::kRight, 0.5)};
    edit(p);
    return error_of([&] { p.validate(); });
  };
  EXPECT_THAT(bad([](juggling::Pattern& p) { p.throws[1].interval = kNaN; }),
              ::testing::AllOf(HasSubstr("Pattern 'demo'"), HasSubstr("throws[1]"), HasSubstr("interval")));
  EXPECT_THAT(bad([](juggling::Pattern& p) { p.throws[0].interval = 0.01; }), HasSubstr("(0.05, 5]"));
  EXPECT_THAT(bad([](juggling::Pattern& p) { p.throws[0] = juggling::Throw::ranged(juggling::kLeft, 0.8, 0.3); }),
              ::testing::AllOf(HasSubstr("throws[0]"), HasSubstr("interval_min")));
  EXPECT_THAT(bad([](juggling::Pattern& p) { p.throws[0] = juggling::Throw::ranged(juggling::kLeft, 0.3, 0.8, 0.9); }),
              ::testing::AllOf(HasSubstr("throws[0]"), HasSubstr("desired interval within")));
  EXPECT_THAT(bad([](juggling::Pattern& p) { p.throws[1].hand = 2; }), ::testing::AllOf(HasSubstr("throws[1]"), HasSubstr("hand")));
  EXPECT_THAT(bad([](juggling::Pattern& p) { p.throws[0].apex = 0.5; }), HasSubstr("no apex with a fixed interval"));
  EXPECT_THAT(bad([](juggling::Pattern& p) {
                p.throws[0] = juggling::Throw::free_interval(juggling::kLeft, 0.5);
                p.throws[0].apex = 0.5;
              }),
              HasSubstr("either a desired interval or an apex height"));
  EXPECT_THAT(bad([](juggling::Pattern& p) { p.cycle = 3; }), HasSubstr("cycle"));
  EXPECT_THAT(bad([](juggling::Pattern& p) { p.throws.clear(); }), HasSubstr("throws"));
  EXPECT_THAT(bad([](juggling::Pattern& p) { p.first_interval = kInf; }), HasSubstr("first_interval"));
  EXPECT_THAT(bad([](juggling::Pattern& p) {
                p.throws[0].has_target = true;
                p.throws[0].target = Vec3(0.0, kNaN, 0.0);
              }),
              ::testing::AllOf(HasSubstr("throws[0]"), HasSubstr("target")));
}

TEST(PatternYaml, ShippedPatternsReadAsTheirFilesSay) {
  const sim::Scenario alt = scenario("scenarios/patterns/alternating.yaml");
  ASSERT_TRUE(alt.loop.schedule.pattern);
  const juggling::Pattern& a = *alt.loop.schedule.pattern;
  ASSERT_EQ(a.throws.size(), 2u);
  EXPECT_EQ(a.impact_count(), 100);
  EXPECT_EQ(a.at(1).hand, juggling::kLeft);
  EXPECT_EQ(a.at(100).hand, juggling::kRight);
  EXPECT_TRUE(a.at(7).fixed());
  EXPECT_DOUBLE_EQ(a.at(7).interval, 0.5);

  const sim::Scenario shower = scenario("scenarios/patterns/shower.yaml");
  const sim::Scenario bounce = scenario("scenarios/patterns/one_hand_bounce.yaml");
  const sim::Scenario mixed = scenario("scenarios/patterns/case2_mixed.yaml");
  const juggling::Pattern& sh = *shower.loop.schedule.pattern;
  ASSERT_EQ(sh.throws.size(), 2u);
  EXPECT_TRUE(sh.throws[0].free());
  EXPECT_DOUBLE_EQ(sh.throws[0].apex, 0.15);
  EXPECT_DOUBLE_EQ(sh.throws[1].apex, 0.6);

  const juggling::Pattern& b = *bounce.loop.schedule.pattern;
  EXPECT_EQ(b.at(1).hand, b.at(2).hand);  // the same paddle twice in a row

  const juggling::Pattern& m = *mixed.loop.schedule.pattern;
  EXPECT_EQ(m.cycle, 3);
  EXPECT_EQ(&m.at(static_cast<int>(m.throws.size()) + 1), &m.throws[m.throws.size() - 3]);
  const juggling::Throw& ranged = m.throws[m.throws.size() - 3];
  EXPECT_DOUBLE_EQ(ranged.interval_min, 0.4);
  EXPECT_DOUBLE_EQ(ranged.interval_max, 0.7);
  EXPECT_DOUBLE_EQ(ranged.interval, 0.5);
}

TEST(PatternYaml, BrokenPatternKeysAreNamed) {
  const std::string head =
      "name: broken\nball: {position: [0.25, 0.0, 0.4], velocity: [1.65, -0.2, 0.05]}\npaddles: kinematic\n";
  auto parse = [&](const std::string& body) {
    return error_of([&] { sim::parse_scenario(head + body, example("scenarios")); });
  };
  EXPECT_THAT(parse("pattern: {throws: [{hand: left, interval: [0.3]}]}\ntiming: {mode: chosen}\n"),
              HasSubstr("pattern.throws[0].interval"));
  EXPECT_THAT(parse("pattern: {throws: [{hand: middle, interval: 0.5}]}\n"), HasSubstr("pattern.throws[0].hand"));
  EXPECT_THAT(parse("pattern: {throws: [{hand: left}]}\n"), HasSubstr("missing interval"));
  EXPECT_THAT(parse("pattern: {throws: [{hand: left, interval: 0.5, speed: 3}]}\n"), HasSubstr("speed"));
  EXPECT_THAT(parse("pattern: {throws: [{hand: left, interval: {min: 0.3}}]}\ntiming: {mode: chosen}\n"),
              HasSubstr("give both min and max"));
  EXPECT_THAT(parse("pattern: {impacts: -3, throws: [{hand: left, interval: 0.5}]}\n"), HasSubstr("pattern.impacts"));
  EXPECT_THAT(parse("pattern: {throws: []}\n"), HasSubstr("pattern.throws"));
  EXPECT_THAT(parse("pattern: {throws: [{hand: left, interval: 0.5}]}\ntiming: {mode: sometimes}\n"),
              HasSubstr("timing.mode"));
  EXPECT_THAT(parse("pattern: {throws: [{hand: left, interval: 0.5}]}\ntiming: {mode: chosen, max_evaluations: 0}\n"),
              HasSubstr("max_evaluations"));
}

// ---- the interval choice --------------------------------------------------------------------

TEST(IntervalChooser, MinimisesAClosedFormCostWithinTheRange) {
  // Joint speed ratio (dt - 0.47)^2 + 0.3: minimum 0.3 at dt = 0.47, inside [0.3, 0.8].
  Synthetic s;
  s.speed = [](double dt) { return (dt - 0.47) * (dt - 0.47) + 0.3; };
  juggling::IntervalChoiceOptions o = options(juggling::IntervalCost::kJointSpeed);
  o.max_evaluations = 40;
  o.tolerance = 1e-4;
  juggling::IntervalChooser chooser(o);
  const juggling::IntervalDecision d = chooser.choose(0.3, 0.8, kNaN, &Synthetic::run, &s);
  EXPECT_EQ(d.status, juggling::IntervalStatus::kOk);
  EXPECT_TRUE(d.chosen);
  EXPECT_NEAR(d.interval, 0.47, 2e-3);
  EXPECT_NEAR(d.cost, 0.3, 4e-6);
  EXPECT_LE(d.evaluations, o.max_evaluations + 1);  // + 1: the final evaluation at the chosen interval
  EXPECT_EQ(d.evaluations, s.calls);

  // The default budget (8): never worse than the scan's best point, always in the range.
  Synthetic s2 = s;
  s2.calls = 0;
  juggling::IntervalChooser small(options(juggling::IntervalCost::kJointSpeed));
  const juggling::IntervalDecision e = small.choose(0.3, 0.8, kNaN, &Synthetic::run, &s2);
  EXPECT_GE(e.interval, 0.3);
  EXPECT_LE(e.interval, 0.8);
  EXPECT_LE(e.cost, s.speed(0.55));  // the scan's best (lo, mid, hi): 0.55
  EXPECT_LE(e.evaluations, 9);
  std::printf("joint-speed cost: 40 evaluations dt = %.5f, default budget dt = %.5f (%d evaluations)\n", d.interval,
              e.interval, e.evaluations);

  // A minimum beyond the range: its end.
  Synthetic s3;
  s3.accel = [](double dt) { return 5.0 + 20.0 * dt; };  // increasing: the shortest interval
  const juggling::IntervalDecision f =
      juggling::IntervalChooser(options(juggling::IntervalCost::kPaddleAcceleration)).choose(0.3, 0.8, kNaN, &Synthetic::run, &s3);
  EXPECT_NEAR(f.interval, 0.3, 1e-9);
  EXPECT_NEAR(f.cost, (5.0 + 6.0) / 10.0, 1e-9);  // acceleration_scale 10

  // The weighted sum: tempo ((dt - 0.6) / 0.05)^2 + 4 * margin term (0.5 - margin), margin =
  // 0.2 + 0.1 dt: d/ddt = 2 (dt - 0.6) / 0.0025 - 0.4 = 0 at dt = 0.6 + 0.0005.
  Synthetic s4;
  s4.margin = [](double dt) { return 0.2 + 0.1 * dt; };
  juggling::IntervalChoiceOptions w = options(juggling::IntervalCost::kWeighted);
  w.weight_tempo = 1.0;
  w.weight_margin = 4.0;
  w.max_evaluations = 40;
  w.tolerance = 1e-5;
  const juggling::IntervalDecision g = juggling::IntervalChooser(w).choose(0.3, 0.8, 0.6, &Synthetic::run, &s4);
  EXPECT_NEAR(g.interval, 0.6005, 1e-4);
  const double x = g.interval;
  EXPECT_NEAR(g.cost, ((x - 0.6) / 0.05) * ((x - 0.6) / 0.05) + 4.0 * (0.5 - (0.2 + 0.1 * x)), 1e-12);
}

TEST(IntervalChooser, TempoKeptWhenFeasibleElseTheConstraintBoundary) {
  // Joint speed 0.45 / dt: within speed_fraction 0.9 for dt >= 0.5.
  Synthetic s;
  s.speed = [](double dt) { return 0.45 / dt; };
  juggling::IntervalChoiceOptions o = options(juggling::IntervalCost::kTempo);
  o.max_evaluations = 30;
  o.tolerance = 1e-5;
  juggling::IntervalChooser chooser(o);
  // A feasible tempo is kept exactly, with one evaluation.
  const juggling::IntervalDecision kept = chooser.choose(0.3, 0.8, 0.6, &Synthetic::run, &s);
  EXPECT_EQ(kept.status, juggling::IntervalStatus::kOk);
  EXPECT_DOUBLE_EQ(kept.interval, 0.6);
  EXPECT_EQ(kept.evaluations, 1);
  // A tempo of 0.35 s needs 1.29 of the speed: the nearest interval within it is 0.5 s.
  const juggling::IntervalDecision bound = chooser.choose(0.3, 0.8, 0.35, &Synthetic::run, &s);
  EXPECT_EQ(bound.status, juggling::IntervalStatus::kOk);
  EXPECT_NEAR(bound.interval, 0.5, 2e-3);
  EXPECT_GE(bound.interval, 0.5 - 1e-9);  // the result is a point within the limits
  EXPECT_LE(bound.joint_speed_ratio, 0.9 + 1e-12);
  EXPECT_LE(bound.violation, 0.0);
}

TEST(IntervalChooser, InfeasibleOnlyBeyondTheLimitsThemselves) {
  juggling::IntervalChooser chooser(options(juggling::IntervalCost::kTempo));
  // Beyond the robot's limits at every interval: the least violating one, kInfeasible.
  Synthetic over;
  over.speed = [](double dt) { return 1.5 / dt; };  // >= 1.875 in [0.3, 0.8]
  const juggling::IntervalDecision d = chooser.choose(0.3, 0.8, 0.4, &Synthetic::run, &over);
  EXPECT_EQ(d.status, juggling::IntervalStatus::kInfeasible);
  EXPECT_NEAR(d.interval, 0.8, 1e-9);
  EXPECT_GT(d.violation, 0.0);
  EXPECT_NEAR(d.joint_speed_ratio, 1.875, 1e-9);
  // Within the limits but inside the choice's margin (0.95 > speed_fraction 0.9): ok, with
  // the margin's violation reported.
  Synthetic margin;
  margin.speed = [](double) { return 0.95; };
  const juggling::IntervalDecision m = chooser.choose(0.3, 0.8, 0.4, &Synthetic::run, &margin);
  EXPECT_EQ(m.status, juggling::IntervalStatus::kOk);
  EXPECT_NEAR(m.violation, 0.05, 1e-12);
  // A position beyond a limit (margin < 0) at a fixed interval: kInfeasible.
  Synthetic beyond;
  beyond.margin = [](double) { return -0.01; };
  EXPECT_EQ(chooser.fixed(0.5, kNaN, &Synthetic::run, &beyond).status, juggling::IntervalStatus::kInfeasible);
  // No usable plan anywhere; bad ranges.
  Synthetic none;
  none.unusable = true;
  EXPECT_EQ(chooser.choose(0.3, 0.8, kNaN, &Synthetic::run, &none).status, juggling::IntervalStatus::kNoPlan);
  EXPECT_EQ(chooser.choose(0.8, 0.3, kNaN, &Synthetic::run, &over).status, juggling::IntervalStatus::kInvalidRange);
  EXPECT_EQ(chooser.choose(kNaN, 0.3, kNaN, &Synthetic::run, &over).status, juggling::IntervalStatus::kInvalidRange);
  EXPECT_EQ(chooser.choose(0.3, kInf, kNaN, &Synthetic::run, &over).status, juggling::IntervalStatus::kInvalidRange);
  EXPECT_EQ(chooser.fixed(-1.0, kNaN, &Synthetic::run, &over).status, juggling::IntervalStatus::kInvalidRange);
  EXPECT_EQ(chooser.choose(0.3, 0.8, kNaN, nullptr, nullptr).status, juggling::IntervalStatus::kInvalidRange);
  EXPECT_STREQ(juggling::to_string(juggling::IntervalStatus::kInfeasible),
               "infeasible: the plan is beyond the robot's limits");
}

TEST(IntervalChooser, BadOptionsAreNamed) {
  auto bad = [](auto edit) {
    juggling::TimingOptions t;
    edit(t);
    return error_of([&] { t.validate(); });
  };
  EXPECT_THAT(bad([](juggling::TimingOptions& t) { t.choice.max_evaluations = 0; }),
              HasSubstr("IntervalChoiceOptions.max_evaluations"));
  EXPECT_THAT(bad([](juggling::TimingOptions& t) { t.choice.scan = 9; }), HasSubstr("IntervalChoiceOptions.scan"));
  EXPECT_THAT(bad([](juggling::TimingOptions& t) { t.choice.speed_fraction = kNaN; }), HasSubstr("speed_fraction"));
  EXPECT_THAT(bad([](juggling::TimingOptions& t) { t.choice.cost = juggling::IntervalCost::kWeighted; }),
              HasSubstr("at least one weight"));
  EXPECT_THAT(bad([](juggling::TimingOptions& t) { t.choice.weight_tempo = -1.0; }), HasSubstr("weight_tempo"));
  EXPECT_THAT(bad([](juggling::TimingOptions& t) { t.choice.min_position_margin = 0.5; }),
              HasSubstr("min_position_margin"));
  EXPECT_THAT(bad([](juggling::TimingOptions& t) { t.dt_min = 0.9; }), HasSubstr("TimingOptions.dt_min"));
  EXPECT_THAT(bad([](juggling::TimingOptions& t) { t.paddle_samples = 0; }), HasSubstr("paddle_samples"));
  EXPECT_THROW(juggling::IntervalChooser(options(juggling::IntervalCost::kWeighted)), std::invalid_argument);
}

// ---- the feasibility preview ------------------------------------------------------------------

namespace {
struct Motion {
  std::array<planning::PaddleTrajectory, 2> traj;
  double t_hit = 0.3, t_end = 0.8;
};

/// The right paddle from rest to a hit state and back, the left one at rest.
Motion hit_motion(const sim::Scenario& s, const Vec3& offset, const Vec3& v_hit, double t_hit, double back) {
  Motion m;
  m.t_hit = t_hit;
  m.t_end = t_hit + back;
  juggling::MinAccelPlanner planner;
  planner.options = s.planner.segment;
  for (int k = 0; k < 2; ++k) {
    m.traj[static_cast<std::size_t>(k)].reserve(4);
    planner.hold(m.traj[static_cast<std::size_t>(k)], 0.0, s.loop.rest[static_cast<std::size_t>(k)]);
  }
  planning::MotionState hit = s.loop.rest[0];
  hit.position += offset;
  hit.linear_velocity = v_hit;
  EXPECT_TRUE(planning::usable(planner.append(m.traj[0], hit, t_hit).status));
  EXPECT_TRUE(planning::usable(planner.append(m.traj[0], s.loop.rest[0], back).status));
  EXPECT_TRUE(planning::usable(planner.append(m.traj[1], s.loop.rest[1], m.t_end).status));
  return m;
}

struct Dense {
  double speed = 0.0, margin = 1.0;
};

/// The same motion followed by the robot's CLIK at its own 1 kHz step, from the
/// configuration the preview started from (no gaze task: the preview has none).
Dense dense_clik(const robot::JugglingRobot& robot, const robot::JointLimits& lim, const Motion& m, const VecX& q0) {
  auto clik = robot.make_clik();
  Dense out;
  VecX q = q0, q_next = q0;
  const double dt = clik->options().dt;
  const int steps = static_cast<int>(std::lround(m.t_end / dt));
  std::array<robot::PoseTarget, 2> targets;
  for (int s = 0; s < steps; ++s) {
    const double t = s * dt;
    for (int k = 0; k < 2; ++k) {
      planning::MotionSample x;
      m.traj[static_cast<std::size_t>(k)].sample(t, x);
      robot::PoseTarget& p = targets[static_cast<std::size_t>(k)];
      p.world_p = x.position;
      p.world_q = x.orientation;
      p.world_v = x.linear_velocity;
      p.world_w = x.angular_velocity;
    }
    clik->step(q, targets, robot::GazeTarget(), q_next);
    for (int i = 0; i < q.size(); ++i) {
      out.speed = std::max(out.speed, std::abs(clik->qdot()[i]) / lim.velocity[i]);
      const double r = lim.upper[i] - lim.lower[i];
      if (std::isfinite(r) && r > 0.0 && clik->weights()[i] > 0.0)
        out.margin = std::min(out.margin, std::min(q_next[i] - lim.lower[i], lim.upper[i] - q_next[i]) / r);
    }
    q = q_next;
  }
  return out;
}
}  // namespace

TEST(FeasibilityPreview, AgreesWithADenseClikRun) {
  const sim::Scenario s = scenario("scenarios/patterns/alternating.yaml");
  const auto robot = sim::make_robot(s);
  {
    auto clik = robot->make_clik();
    ASSERT_EQ(clik->num_end_effectors(), 2);
    ASSERT_EQ(clik->end_effector_frame(0), robot->paddle_frame(0));
    ASSERT_EQ(clik->end_effector_frame(1), robot->paddle_frame(1));
  }
  const robot::JointLimits lim = robot::JointLimits::of(*robot->model());
  struct Case {
    Vec3 offset, v;
    double t_hit, back;
  };
  // A case-1-like hit, a faster one, and a demanding one (case 3's paddle speeds).
  const Case cases[] = {{Vec3(0.05, 0.0, 0.1), Vec3(0.3, 0.0, 0.8), 0.3, 0.5},
                        {Vec3(0.1, 0.05, 0.15), Vec3(0.5, 0.0, 1.5), 0.3, 0.4},
                        {Vec3(0.15, -0.05, 0.2), Vec3(0.6, 0.2, 2.0), 0.25, 0.3}};
  double coarse_err = 0.0;
  for (const Case& c : cases) {
    const Motion m = hit_motion(s, c.offset, c.v, c.t_hit, c.back);
    const juggling::MotionWindow windows[2] = {{0.0, m.t_hit}, {m.t_hit, m.t_end}};
    for (int samples : {4, 32}) {
      robot::FeasibilityOptions fo;
      fo.samples = samples;
      robot::FeasibilityPreview preview(robot, lim, fo);
      ASSERT_EQ(preview.begin(0.0, m.traj[0], m.traj[1]), juggling::MotionCheckStatus::kOk);
      juggling::MotionFigures f;
      const juggling::MotionCheckStatus st = preview.check(m.traj[0], m.traj[1], windows, 2, f);
      // kNotReached (> 0) is the coarse predictor's step error before its correction.
      ASSERT_TRUE(juggling::usable(st)) << juggling::to_string(st);
      EXPECT_GE(f.samples, 2 * samples);  // the samples, and the steps it refined
      EXPECT_TRUE(f.accurate);
      const Dense d = dense_clik(*robot, lim, m, preview.configuration());
      const double speed_err = std::abs(f.joint_speed_ratio - d.speed) / d.speed;
      std::printf("hit |v| %.1f m/s, %2d samples per window: preview speed %.4f margin %.4f pose error %.2e; dense CLIK "
                  "speed %.4f margin %.4f (speed error %.1f%%)\n",
                  c.v.norm(), samples, f.joint_speed_ratio, f.position_margin, f.pose_error, d.speed, d.margin,
                  100.0 * speed_err);
      // The accuracy docs/timing.md states: the default 4 samples per window (refined where
      // the interpolation between them moves a figure by more than half the 0.05 tolerance)
      // within 3% of the dense run's peak speed ratio and 0.02 of the range in the position
      // margin; 32 samples within 2% and 0.005.
      EXPECT_LE(speed_err, samples == 4 ? 0.03 : 0.02);
      EXPECT_NEAR(f.position_margin, d.margin, samples == 4 ? 0.02 : 0.005);
      coarse_err = std::max(coarse_err, speed_err);
    }
  }
  EXPECT_LT(coarse_err, 0.03);
}

TEST(FeasibilityPreview, BadInputAndLimitsAreNamedOrReported) {
  const sim::Scenario s = scenario("scenarios/patterns/alternating.yaml");
  const auto robot = sim::make_robot(s);
  robot::JointLimits lim = robot::JointLimits::of(*robot->model());
  robot::JointLimits short_lim = lim;
  short_lim.velocity.resize(3);
  EXPECT_THAT(error_of([&] { robot::FeasibilityPreview(robot, short_lim); }), HasSubstr("one entry per joint"));
  robot::FeasibilityOptions fo;
  fo.samples = 0;
  EXPECT_THAT(error_of([&] { robot::FeasibilityPreview(robot, lim, fo); }), HasSubstr("FeasibilityOptions.samples"));
  robot::LimitOverrides o;
  o.velocity.emplace_back("no_such_joint", 1.0);
  EXPECT_THAT(error_of([&] { o.apply(*robot->model()); }), HasSubstr("no joint 'no_such_joint'"));
  o.velocity.clear();
  o.velocity_fraction = 0.5;
  o.acceleration = 20.0;
  const robot::JointLimits half = o.apply(*robot->model());
  EXPECT_DOUBLE_EQ(half.velocity[3], 0.5 * lim.velocity[3]);
  EXPECT_DOUBLE_EQ(half.acceleration[3], 20.0);

  robot::FeasibilityPreview preview(robot, lim);
  planning::PaddleTrajectory empty;
  const Motion m = hit_motion(s, Vec3(0.05, 0.0, 0.1), Vec3(0.3, 0.0, 0.8), 0.3, 0.5);
  EXPECT_EQ(preview.begin(0.0, empty, m.traj[1]), juggling::MotionCheckStatus::kInvalidInput);
  EXPECT_EQ(preview.begin(kNaN, m.traj[0], m.traj[1]), juggling::MotionCheckStatus::kInvalidInput);
  ASSERT_EQ(preview.begin(0.0, m.traj[0], m.traj[1]), juggling::MotionCheckStatus::kOk);
  juggling::MotionFigures f;
  const juggling::MotionWindow backwards[1] = {{0.3, 0.1}};
  EXPECT_EQ(preview.check(m.traj[0], m.traj[1], backwards, 1, f), juggling::MotionCheckStatus::kInvalidInput);
  EXPECT_EQ(preview.check(m.traj[0], m.traj[1], nullptr, 1, f), juggling::MotionCheckStatus::kInvalidInput);
  // Half the velocity limits: the same motion needs twice the ratio.
  robot::FeasibilityPreview slow(robot, half);
  ASSERT_EQ(slow.begin(0.0, m.traj[0], m.traj[1]), juggling::MotionCheckStatus::kOk);
  const juggling::MotionWindow windows[2] = {{0.0, 0.3}, {0.3, 0.8}};
  juggling::MotionFigures a, b;
  preview.check(m.traj[0], m.traj[1], windows, 2, a);
  slow.check(m.traj[0], m.traj[1], windows, 2, b);
  EXPECT_NEAR(b.joint_speed_ratio, 2.0 * a.joint_speed_ratio, 1e-9 * a.joint_speed_ratio);
  EXPECT_GT(b.joint_accel_ratio, 0.0);  // acceleration limits given
  EXPECT_EQ(a.joint_accel_ratio, 0.0);  // none
}

// ---- the loop, fixed intervals beyond the limits ----------------------------------------------

TEST(TimedLoop, FixedCase3OnBaxterIsReportedBeforeExecutionAndRefusedOnRequest) {
  sim::Scenario s = scenario("scenarios/baxter_case3_fixed.yaml");
  const sim::SimResult kept = sim::run(s);
  // Reported: the plans the preview found beyond the limits are counted, and the robot
  // really could not follow them (its CLIK was velocity-limited: the independent check).
  ASSERT_EQ(kept.impact_count, 8);
  EXPECT_GT(kept.counts.infeasible_plans, 0);
  EXPECT_GT(kept.counts.limited_steps, 0);
  EXPECT_EQ(kept.status, sim::SimStatus::kOutOfEnvelope);
  int first = 0;
  for (const sim::ImpactOutcome& o : kept.impacts)
    if (o.timing.status == juggling::IntervalStatus::kInfeasible) {
      EXPECT_TRUE(o.timing.checked);
      EXPECT_GT(o.timing.joint_speed_ratio, 1.0);  // beyond the limit itself
      if (first == 0) first = o.index;
    }
  ASSERT_GT(first, 0);
  // Refused: the run ends at that impact's plan, before the robot moves towards it.
  s.timing.options.on_infeasible = juggling::InfeasiblePlan::kRefuse;
  const sim::SimResult refused = sim::run(s);
  EXPECT_EQ(refused.status, sim::SimStatus::kInfeasible);
  EXPECT_EQ(refused.impact_count, first - 1);
  EXPECT_EQ(refused.counts.limited_steps, 0);
  EXPECT_THAT(refused.message, HasSubstr("impact " + std::to_string(first)));
  EXPECT_THAT(refused.message, HasSubstr("refused before execution"));
}

TEST(TimedLoop, CandidatesPlanTheImpactTheLoopsSolverPlans) {
  // The candidates are solved with a forward-prediction copy of the loop's solver (stage 1
  // by integration instead of the least-squares inversion): the committed plan is the one
  // the loop's own solver gives at the chosen interval.
  sim::Scenario s = scenario("scenarios/baxter_alternating_free.yaml");
  batting::ImpactSolver<> solver(ball::make_flight_model(s.planner.ball), s.planner.rebound.model(s.planner.ball),
                                 s.planner.ball, s.planner.impact);
  ASSERT_EQ(solver.options().prediction, batting::PredictionMethod::kLeastSquares);
  auto loop = sim::make_loop(s, sim::make_robot(s));
  ASSERT_TRUE(juggling::usable(loop->start(0.0, s.initial)));
  ball::BallState state = s.initial;
  double t_state = 0.0, worst_p = 0.0, worst_v = 0.0;
  int chosen = 0;
  for (int j = 1; j <= 8; ++j) {
    const juggling::ImpactRecord* rec = loop->record(j);
    ASSERT_NE(rec, nullptr);
    batting::ImpactPlan ref;
    solver.solve(state, rec->planned_time - t_state, rec->dt_out, rec->target, ref);
    ASSERT_TRUE(batting::usable(ref.status));
    worst_p = std::max(worst_p, (ref.p_imp - rec->plan.p_imp).norm());
    worst_v = std::max(worst_v, (ref.v_plus - rec->plan.v_plus).norm());
    chosen += rec->timing.chosen && rec->timing.interval != rec->timing.lo;
    state = ball::BallState(rec->plan.p_imp, rec->plan.v_plus, rec->plan.w_plus);
    t_state = rec->planned_time;
    ASSERT_TRUE(juggling::usable(loop->on_impact_state(j, t_state, t_state, state, t_state).status));
  }
  std::printf("%s: committed plans vs the loop's solver at the chosen intervals: |dp_imp| <= %.2e m, |dv+| <= "
              "%.2e m/s (%d chosen)\n",
              s.name.c_str(), worst_p, worst_v, chosen);
  EXPECT_GT(chosen, 0);
  EXPECT_LE(worst_p, 1e-9);
  EXPECT_LE(worst_v, 1e-7);
}

// PR2 (docs/timing.md, "Accuracy"): case 1 with every plan previewed and refused beyond the
// limits runs its 10 impacts (the former preview refused impact 2), and 100 alternating
// impacts with the intervals chosen online stay within the limits, every preview accurate.
TEST(TimedLoop, Pr2RunsCase1CheckedAndTheAlternatingPatternChosenOnline) {
  for (const char* file : {"scenarios/pr2_case1.yaml", "scenarios/pr2_alternating.yaml"}) {
    const sim::Scenario s = scenario(file);
    const sim::SimResult r = sim::run(s);
    EXPECT_EQ(r.status, sim::SimStatus::kOk) << file << ": " << r.message;
    EXPECT_EQ(r.impact_count, r.scheduled_impacts) << file;
    EXPECT_EQ(r.drops, 0) << file;
    EXPECT_EQ(r.counts.limited_steps, 0) << file;   // the robot really followed (the independent check)
    EXPECT_EQ(r.counts.infeasible_plans, 0) << file;
    // The preview's own accuracy flag is conservative: on case 1 it flags 2 of the 10 plans
    // (a correction's leftover read as motion between close samples) where the figures
    // agree with the CLIK run within 0.02 (PreviewAgainstClik.Pr2Case1).
    EXPECT_LE(sim::preview_inaccurate_plans(r), 2) << file;
    EXPECT_LE(r.max_error, 2e-3) << file;
    for (const sim::ImpactOutcome& o : r.impacts) {
      EXPECT_TRUE(o.timing.checked) << file << " impact " << o.index;
      EXPECT_LE(o.timing.joint_speed_ratio, 1.0) << file << " impact " << o.index;
    }
  }
}

TEST(TimedLoop, FreeIntervalsOnBaxterStayWithinTheLimits) {
  sim::Scenario s = scenario("scenarios/baxter_alternating_free.yaml");
  juggling::Pattern p = *s.loop.schedule.pattern;
  p.impacts = 20;
  s.loop.schedule.pattern = std::make_shared<const juggling::Pattern>(p);
  const sim::SimResult r = sim::run(s);
  EXPECT_EQ(r.status, sim::SimStatus::kOk) << r.message;
  EXPECT_EQ(r.impact_count, 20);
  EXPECT_EQ(r.drops, 0);
  EXPECT_EQ(r.counts.limited_steps, 0);
  EXPECT_EQ(r.counts.infeasible_plans, 0);
  EXPECT_LE(r.mean_error, 1e-3);
  for (const sim::ImpactOutcome& o : r.impacts) {
    if (!o.timing.chosen) continue;
    EXPECT_GE(o.timing.interval, 0.3 - 1e-12);
    EXPECT_LE(o.timing.interval, 0.8 + 1e-12);
  }
}

// ---- CLIK within its bounds -------------------------------------------------------------------

TEST(ClikBounds, NeverLeavesPositionOrVelocityBounds) {
  const sim::Scenario s = scenario("scenarios/patterns/alternating.yaml");
  const auto robot = sim::make_robot(s);
  const robot::RobotModel& m = *robot->model();
  auto clik = robot->make_clik();
  VecX q = robot->rest_configuration(), q_next = q;
  const double dt = clik->options().dt;
  const VecX& lo = m.lower_limits();
  const VecX& hi = m.upper_limits();
  const VecX& vmax = m.velocity_limits();
  long limited = 0, saturated = 0, worse = 0;
  double worst_speed = 0.0, worst_excess = 0.0, closest = kInf;  // closest: to a position limit (rad)
  // Targets far too fast (a 0.4 m jump back and forth every 50 ms) and out of reach
  // (pulling the arms to their position limits).
  for (int k = 0; k < 3000; ++k) {
    std::array<robot::PoseTarget, 2> t;
    for (int e = 0; e < 2; ++e) {
      const planning::MotionState& rest = s.loop.rest[static_cast<std::size_t>(e)];
      t[static_cast<std::size_t>(e)].world_p = rest.position;
      t[static_cast<std::size_t>(e)].world_q = Quat(rest.rotation);
    }
    if (k < 1500) {
      const double sgn = (k / 50) % 2 ? 1.0 : -1.0;
      t[0].world_p += Vec3(0.2 * sgn, 0.1, 0.2);
      t[0].world_v = Vec3(8.0 * sgn, 0.0, 0.0);
    } else {
      t[0].world_p = Vec3(-1.5, -1.0, 1.5);
      t[1].world_p = Vec3(2.0, 1.0, -1.5);
    }
    const robot::ClikResult r = clik->step(q, t, robot::GazeTarget(), q_next);
    ASSERT_GE(static_cast<int>(r.status), 0) << robot::to_string(r.status);
    limited += r.status == robot::ClikStatus::kVelocityLimited;
    // saturation (joints at a bound, the task met by the others) is kOk with saturated_joints
    saturated += r.saturated_joints > 0 && r.status != robot::ClikStatus::kVelocityLimited;
    worse += r.status != robot::ClikStatus::kOk || r.saturated_joints > 0;
    for (int i = 0; i < m.nq(); ++i) {
      worst_speed = std::max(worst_speed, std::abs(q_next[i] - q[i]) / dt / vmax[i]);
      if (std::isfinite(lo[i])) worst_excess = std::max(worst_excess, lo[i] - q_next[i]);
      if (std::isfinite(hi[i])) worst_excess = std::max(worst_excess, q_next[i] - hi[i]);
      if (clik->weights()[i] > 0.0 && std::isfinite(hi[i] - lo[i]))
        closest = std::min(closest, std::min(q_next[i] - lo[i], hi[i] - q_next[i]));
    }
    q = q_next;
  }
  std::printf("CLIK on impossible targets: %ld velocity-limited, %ld saturated, %ld not ok or saturated of 3000 steps; peak "
              "|dq|/dt / vmax %.6f, worst excess beyond a position limit %.3g rad, closest approach %.3g rad\n",
              limited, saturated, worse, worst_speed, worst_excess, closest);
  EXPECT_GT(worse, 100);      // the bounds were exercised: the velocity bound
  EXPECT_LT(closest, 1e-3);   // and a position limit reached
  EXPECT_LE(worst_speed, 1.0 + 1e-9);
  EXPECT_LE(worst_excess, 1e-12);
}

// ---- allocations --------------------------------------------------------------------------------

TEST(TimingRealTime, ChoiceAllocatesOnlyInsideNlopt) {
#ifdef JUGGLER_TEST_ASAN
  GTEST_SKIP() << "malloc counting is off for this test under the address sanitizer (test_clik covers the hook)";
#else
  {  // positive control: the counter sees a malloc
    g_mallocs = 0;
    g_count_malloc = true;
    void* volatile p = std::malloc(24);
    g_count_malloc = false;
    std::free(p);
    ASSERT_EQ(g_mallocs.load(), 1u);
  }
  auto count = [](auto&& f, unsigned long& news) {
    juggler::test::AllocationCounter counter;
    g_mallocs = 0;
    g_count_malloc = true;
    f();
    g_count_malloc = false;
    news = counter.count();
    return g_mallocs.load();
  };
  Synthetic s;
  s.speed = [](double dt) { return (dt - 0.47) * (dt - 0.47) + 0.3; };
  juggling::IntervalChooser speed(options(juggling::IntervalCost::kJointSpeed));
  juggling::IntervalChooser tempo(options(juggling::IntervalCost::kTempo));
  speed.choose(0.3, 0.8, kNaN, &Synthetic::run, &s);  // warm-up
  unsigned long news = 0;
  // The fixed check and a kept tempo do not reach NLopt: nothing at all.
  EXPECT_EQ(count([&] { tempo.fixed(0.5, kNaN, &Synthetic::run, &s); }, news), 0u);
  EXPECT_EQ(news, 0u);
  EXPECT_EQ(count([&] { tempo.choose(0.3, 0.8, 0.6, &Synthetic::run, &s); }, news), 0u);
  EXPECT_EQ(news, 0u);
  // A search: NLopt's workspace (malloc, C), no operator new; the same count for another
  // cost function and range (NLopt's per-call blocks, not the chooser's).
  const unsigned long nlopt = count([&] { speed.choose(0.3, 0.8, kNaN, &Synthetic::run, &s); }, news);
  EXPECT_EQ(news, 0u);
  Synthetic other;
  other.speed = [](double dt) { return 1.0 / dt; };
  juggling::IntervalChooser speed2(options(juggling::IntervalCost::kJointSpeed));
  speed2.choose(0.25, 1.0, kNaN, &Synthetic::run, &other);
  const unsigned long nlopt2 = count([&] { speed2.choose(0.25, 1.0, kNaN, &Synthetic::run, &other); }, news);
  std::printf("NLopt allocations per search: %lu and %lu\n", nlopt, nlopt2);
  EXPECT_GT(nlopt, 0u);
  EXPECT_EQ(nlopt, nlopt2);

  // The loop's own evaluations (impact solve, lookahead, segments, preview on the
  // case-study robot): a fixed checked pattern allocates nothing per impact; the case-3
  // tempo choice nothing beyond NLopt's blocks.
  for (const char* f : {"scenarios/patterns/alternating.yaml", "scenarios/case3_auto.yaml"}) {
    const sim::Scenario sc = scenario(f);
    auto loop = sim::make_loop(sc, sim::make_robot(sc));
    ASSERT_TRUE(juggling::usable(loop->start(0.0, sc.initial)));
    const int n = loop->config().schedule.impacts();
    for (int j = 1; j < n && j < 8; ++j) {
      const juggling::ImpactRecord* rec = loop->record(j);
      ASSERT_NE(rec, nullptr);
      const ball::BallState after(rec->plan.p_imp, rec->plan.v_plus, rec->plan.w_plus);
      const double t = rec->planned_time;
      juggling::JugglerStatus st = juggling::JugglerStatus::kOk;
      Eigen::internal::set_is_malloc_allowed(j < 3);  // warm-up on the first two
      const unsigned long mallocs = count([&] { st = loop->on_impact_state(j, t, t, after, t).status; }, news);
      Eigen::internal::set_is_malloc_allowed(true);
      ASSERT_TRUE(juggling::usable(st)) << f << " impact " << j + 1 << ": " << juggling::to_string(st);
      if (j < 3) continue;
      const juggling::IntervalDecision& d = loop->record(j + 1)->timing;
      EXPECT_EQ(news, 0u) << f << " impact " << j + 1;
      const bool searched = d.chosen && d.evaluations > 1;
      if (!searched) EXPECT_EQ(mallocs, 0u) << f << " impact " << j + 1;
      else EXPECT_EQ(mallocs, nlopt) << f << " impact " << j + 1;
    }
  }
#endif
}

// ---- the preview against the motion that really runs ----------------------------------------

namespace {
/// One segment of a run between two plans (a plan instant to the coming impact): the
/// preview's figures over it (started as the loop starts it: from its own committed state)
/// and the robot's CLIK at 1 kHz along the same references.
struct SegmentFigures {
  double t0 = 0.0, t1 = 0.0;
  juggling::MotionFigures preview;
  double clik_speed = 0.0, clik_margin = kInf;
  int clik_speed_joint = -1, clik_margin_joint = -1;
  bool saturated = false;  ///< a CLIK step of the segment ran a joint at a bound or was limited
};

const planning::PaddleTrajectory& loop_trajectory(const juggling::Loop& loop, int k) {
  if (const auto* t = dynamic_cast<const juggling::TimedJuggler*>(&loop)) return t->trajectory(k);
  return dynamic_cast<const juggling::Juggler&>(loop).trajectory(k);
}

/// Drives the scenario's loop in a world where every impact happens as planned (the ball
/// leaves each impact with the planned state), the robot's CLIK stepping at its own 1 kHz
/// along the loop's references, and a preview (options `fo`) checking each segment.
std::vector<SegmentFigures> preview_against_clik(const sim::Scenario& s, const robot::FeasibilityOptions& fo,
                                                 int impacts) {
  const auto robot = sim::make_robot(s);
  const robot::JointLimits lim = s.timing.limits.apply(*robot->model());
  auto loop = sim::make_loop(s, robot);
  robot::FeasibilityPreview preview(robot, lim, fo);
  auto clik = robot->make_clik();
  const double dt = clik->options().dt;
  VecX q = robot->rest_configuration(), q_next = q;
  std::vector<SegmentFigures> out;
  if (!juggling::usable(loop->start(0.0, s.initial))) return out;
  const int n = std::min(impacts, loop->total_impacts());
  auto begin_segment = [&](double t0, int j) {
    const juggling::ImpactRecord* r = loop->record(j);
    SegmentFigures seg;
    seg.t0 = t0;
    seg.t1 = r->planned_time;
    const juggling::MotionWindow w[1] = {{seg.t0, seg.t1}};
    const auto& R = loop_trajectory(*loop, 0);
    const auto& L = loop_trajectory(*loop, 1);
    if (juggling::usable(preview.begin(t0, R, L)) && juggling::usable(preview.check(R, L, w, 1, seg.preview)))
      preview.commit();
    out.push_back(seg);
  };
  begin_segment(0.0, 1);
  int j = 1;
  std::array<robot::PoseTarget, 2> targets;
  planning::MotionSample x;
  for (long tick = 0;; ++tick) {
    const double t = tick * dt;
    if (t >= out.back().t1 - 1e-12) {  // impact j happens as planned
      if (j >= n) break;
      const juggling::ImpactRecord* r = loop->record(j);
      const ball::BallState after(r->plan.p_imp, r->plan.v_plus, r->plan.w_plus);
      const double ti = r->planned_time;
      if (!juggling::usable(loop->on_impact_state(j, ti, ti, after, ti).status)) break;
      ++j;
      begin_segment(ti, j);
    }
    for (int k = 0; k < 2; ++k) {
      loop->reference(k, t, x);
      robot::PoseTarget& p = targets[static_cast<std::size_t>(k)];
      p.world_p = x.position;
      p.world_q = x.orientation;
      p.world_v = x.linear_velocity;
      p.world_w = x.angular_velocity;
    }
    const robot::ClikResult r = clik->step(q, targets, robot::GazeTarget(), q_next);
    SegmentFigures& seg = out.back();
    if (r.saturated_joints > 0 || r.velocity_scale < 1.0 || r.status != robot::ClikStatus::kOk) seg.saturated = true;
    for (int i = 0; i < q.size(); ++i) {
      if (!(clik->weights()[i] > 0.0)) continue;
      const double speed = std::abs(clik->qdot()[i]) / lim.velocity[i];
      if (speed > seg.clik_speed) {
        seg.clik_speed = speed;
        seg.clik_speed_joint = i;
      }
      const double range = lim.upper[i] - lim.lower[i];
      const double margin = std::min(q_next[i] - lim.lower[i], lim.upper[i] - q_next[i]) / range;
      if (std::isfinite(range) && range > 0.0 && margin < seg.clik_margin) {
        seg.clik_margin = margin;
        seg.clik_margin_joint = i;
      }
    }
    q = q_next;
  }
  return out;
}

struct Agreement {
  int segments = 0, unsaturated = 0;
  double speed_error = 0.0, margin_error = 0.0;  ///< largest absolute differences, unsaturated segments
};

Agreement agreement(const std::vector<SegmentFigures>& segs, bool print) {
  Agreement a;
  for (const SegmentFigures& g : segs) {
    ++a.segments;
    if (print)
      std::printf("  [%.3f, %.3f] preview speed %.4f (%d) margin %.4f (%d) err %.1e | clik speed %.4f (%d) margin %.4f (%d)%s\n",
                  g.t0, g.t1, g.preview.joint_speed_ratio, g.preview.speed_joint, g.preview.position_margin,
                  g.preview.margin_joint, g.preview.pose_error, g.clik_speed, g.clik_speed_joint, g.clik_margin,
                  g.clik_margin_joint, g.saturated ? " saturated" : "");
    if (g.saturated) continue;
    ++a.unsaturated;
    a.speed_error = std::max(a.speed_error, std::abs(g.preview.joint_speed_ratio - g.clik_speed));
    if (std::isfinite(g.clik_margin)) a.margin_error = std::max(a.margin_error, std::abs(g.preview.position_margin - g.clik_margin));
  }
  return a;
}
}  // namespace

/// The preview (the scenario's options) against the CLIK run along the loop's references,
/// over `impacts` impacts: on the segments where the CLIK never saturates, the peak joint
/// speed ratio and the position margin within 0.05 (docs/timing.md, "Accuracy").
void expect_preview_agrees(const char* name, const char* file, int impacts) {
  const sim::Scenario s = scenario(file);
  const std::vector<SegmentFigures> segs = preview_against_clik(s, s.timing.preview, impacts);
  const Agreement a = agreement(segs, std::getenv("JUGGLER_PRINT") != nullptr);
  int inaccurate = 0;
  for (const SegmentFigures& g : segs) inaccurate += g.preview.accurate ? 0 : 1;
  std::printf("RESULT preview_accuracy robot=%s segments=%d unsaturated=%d speed_error=%.4f margin_error=%.4f "
              "inaccurate=%d\n", name, a.segments, a.unsaturated, a.speed_error, a.margin_error, inaccurate);
  EXPECT_GE(a.segments, std::min(impacts, 10));
  EXPECT_GE(a.unsaturated, a.segments / 2);
  EXPECT_LE(a.speed_error, 0.05);
  EXPECT_LE(a.margin_error, 0.05);
  EXPECT_EQ(inaccurate, 0);
}

TEST(PreviewAgainstClik, CaseStudyRobot) { expect_preview_agrees("case_study", "scenarios/patterns/alternating.yaml", 100); }
TEST(PreviewAgainstClik, Baxter) { expect_preview_agrees("baxter", "scenarios/baxter_alternating_free.yaml", 100); }
TEST(PreviewAgainstClik, TwoUr5) { expect_preview_agrees("dual_ur5", "scenarios/dual_ur5_case1.yaml", 10); }
// The PR2 of docs/timing.md's accuracy table: case 1, and 100 alternating impacts with the
// intervals chosen online (the old preview reported its torso 37 times over its limit).
TEST(PreviewAgainstClik, Pr2Case1) { expect_preview_agrees("pr2", "scenarios/pr2_case1.yaml", 10); }
TEST(PreviewAgainstClik, Pr2Alternating) { expect_preview_agrees("pr2_alternating", "scenarios/pr2_alternating.yaml", 100); }
