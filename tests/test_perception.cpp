// Perception (docs/perception.md): the camera sensor's reports (timing, latency, impact
// detection against the truth, no ground truth in the states), re-planning's effect on
// the error, the acceleration jump at a re-plan against its closed form, the scenario
// keys and bad input. The 100-impact runs are in examples/perception_study.
#define EIGEN_RUNTIME_NO_MALLOC
#include "alloc_counter.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <juggler/ball/dopri5.h>
#include <juggler/juggling/juggler.h>
#include <juggler/sim/camera_sensor.h>
#include <juggler/config/scenario.h>
#include <juggler/sim/simulator.h>

using namespace juggler;
using ::testing::HasSubstr;

namespace {
const std::string kScenarios = std::string(JUGGLER_SOURCE_DIR) + "/examples/scenarios/";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---- a synthetic juggle: the truth the sensor sees, without a loop ---------------------
// Flights of about 0.5 s between two sites 0.7 m apart (as the case studies), spin up to
// 30 rad/s, a fresh random velocity and spin at each impact; the impacts fall on 1 ms
// ticks. The paddle disks sit under the impact points (occlusion near each impact).
struct Juggle {
  std::vector<ball::BallState> x;      // at tick k (after an impact at that tick)
  std::vector<double> impact_time;     // impact j at impact_time[j - 1]
  std::vector<ball::BallState> after;  // the state right after impact j
  std::vector<Vec3> impact_point;
  double dt = 1e-3;
};

Juggle make_juggle(int impacts, std::uint64_t seed, double flight = 0.5) {
  const ball::FlightModel<> model = ball::make_flight_model(ball::BallParams());
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Juggle J;
  ball::BallState x(Vec3(0.25, 0.0, 0.4), Vec3(1.6, -0.2, 0.5), Vec3(u(rng), u(rng), u(rng)) * 15.0);
  const int ticks_per_flight = static_cast<int>(std::lround(flight / J.dt));
  int next_impact = ticks_per_flight;
  Vec3 site(0.0, 0.0, 0.0);
  const Vec3 sites[2] = {Vec3(0.0, 0.0, 0.0), Vec3(0.7, 0.0, 0.0)};
  int j = 0;
  const int total = ticks_per_flight * (impacts + 1);
  for (int k = 0; k <= total; ++k) {
    if (k == next_impact && j < impacts) {
      // an impact: the ball is thrown to the other site in about `flight` s
      ++j;
      J.impact_time.push_back(k * J.dt);
      J.impact_point.push_back(x.p);
      site = sites[j % 2];
      const double T = flight * (1.0 + 0.1 * u(rng));
      x.v = (site - x.p) / T + 0.5 * 9.81 * T * Vec3::UnitZ() + Vec3(u(rng), u(rng), 0.0) * 0.05;
      x.w = Vec3(u(rng), u(rng), u(rng)) * 30.0;
      J.after.push_back(x);
      next_impact = k + static_cast<int>(std::lround(T / J.dt));
    }
    J.x.push_back(x);
    ball::BallState y;
    ball::integrate_dopri5_fixed(model, x, J.dt, 1, y);
    x = y;
  }
  return J;
}

struct Report {
  sim::BallReport r;
  double polled_at = 0.0;
  bool has_truth = false;  // the sensor's label for r (sim::BallSensor::truth)
  ball::BallState truth;
};

/// Drives a sensor through a juggle the way the simulator does (observe, poll, then the
/// tick's impact), emulating a loop that plans each impact at its true time with the true
/// spin after it (a perfect planner: on_plan). `label_noise` corrupts everything the
/// sensor may only use as a label (velocity, spin, impact times and states).
std::vector<Report> drive(sim::CameraSensor& sensor, const Juggle& J, bool label_noise = false,
                          bool plans = true) {
  std::vector<Report> out;
  sensor.reset(0.0, J.x[0]);
  sensor.pipeline().reset(0.0, J.x[0]);  // what the executive does at its start
  auto plan = [&](int j) {
    if (!plans || j > static_cast<int>(J.impact_time.size())) return;
    juggling::ImpactRecord rec;
    rec.index = j;
    rec.planned_time = J.impact_time[static_cast<std::size_t>(j - 1)];
    rec.plan.w_plus = J.after[static_cast<std::size_t>(j - 1)].w;
    sensor.pipeline().on_plan(rec);
  };
  plan(1);
  std::size_t next = 0;
  for (std::size_t k = 0; k + 1 < J.x.size(); ++k) {
    const double t = static_cast<double>(k) * J.dt;
    sim::SensorView view;
    view.t = t;
    view.ball = J.x[k];
    if (label_noise) {
      view.ball.v = Vec3(1e3, -7.0, 3.0);
      view.ball.w = Vec3(-500.0, 2.0, 9.0);
    }
    const Vec3 a = next > 0 ? J.impact_point[next - 1] : J.x[0].p;
    const Vec3 b = next < J.impact_point.size() ? J.impact_point[next] : a;
    view.paddles[0] = {a - Vec3(0, 0, 0.02), Vec3::UnitZ(), 0.15};
    view.paddles[1] = {b - Vec3(0, 0, 0.02), Vec3::UnitZ(), 0.15};
    sensor.observe(view);
    sim::BallReport r;
    while (sensor.pipeline().poll(t + 1e-12, r)) {
      sensor.on_report(r);
      Report x{r, t};
      x.has_truth = sensor.truth(r, x.truth);
      out.push_back(x);
      if (r.kind == sim::BallReport::Kind::kAfterImpact) plan(r.impact + 1);
    }
    // the impact at the end of this tick (on the next tick's start)
    if (next < J.impact_time.size() && std::abs(J.impact_time[next] - (t + J.dt)) < 1e-9) {
      ++next;
      ball::BallState after = J.after[next - 1];
      double t_label = J.impact_time[next - 1];
      if (label_noise) {
        after.v *= -3.0;
        t_label += 0.0;  // the time stays (it is the simulator's clock); the state is garbage
      }
      sensor.on_impact(static_cast<int>(next), t_label, after);
    }
  }
  return out;
}

sim::CameraSensorOptions case_camera() {
  sim::CameraSensorOptions o;
  o.camera.drop_probability = 0.02;
  o.camera.outlier_probability = 0.01;
  o.camera.seed = 11;
  return o;
}
}  // namespace

// ---- the sensor's reports ---------------------------------------------------------------

TEST(CameraSensor, ReportsComeOnTheFrameGridOneLatencyLateInOrder) {
  const Juggle J = make_juggle(6, 3);
  sim::CameraSensorOptions o = case_camera();
  sim::CameraSensor sensor(o);
  const std::vector<Report> reps = drive(sensor, J);
  ASSERT_GT(reps.size(), 50u);
  double last_estimate = -1.0, last_deliver = -1.0, worst_point = 0.0;
  int last_impact = 0;
  for (const Report& x : reps) {
    const sim::BallReport& r = x.r;
    // an estimate is a fit stamped with its newest frame's exposure, on the 5 ms grid,
    // delivered exactly one latency later; a flight's first report carries that fit at
    // the estimated impact time (the loop takes the impact's position from it); none
    // comes before it is due
    if (r.kind == sim::BallReport::Kind::kEstimate) {
      EXPECT_NEAR(r.t_deliver - r.t_state, o.camera.latency, 1e-9);
      EXPECT_NEAR(std::remainder(r.t_state, 0.005), 0.0, 1e-9);
    } else {
      EXPECT_EQ(r.t_state, r.t_impact);
      EXPECT_NEAR(std::remainder(r.t_deliver - o.camera.latency, 0.005), 0.0, 1e-9);
      // the state is the new flight's at the impact: its position is the impact point,
      // off by the impact time's error along the velocity and the fit's own spread
      const std::size_t j = static_cast<std::size_t>(r.impact - 1);
      const double dt = std::abs(r.t_impact - J.impact_time[j]);
      const double bound = J.after[j].v.norm() * dt + 4.0 * std::sqrt(r.covariance.topLeftCorner<3, 3>().trace());
      EXPECT_LT((r.state.p - J.impact_point[j]).norm(), bound) << "impact " << r.impact;
      worst_point = std::max(worst_point, (r.state.p - J.impact_point[j]).norm());
    }
    EXPECT_LE(r.t_deliver, x.polled_at + 1e-9);
    EXPECT_GT(r.t_deliver, x.polled_at - 1e-3 + 1e-9);  // delivered at the first tick it was due
    EXPECT_GE(r.t_deliver, last_deliver);
    last_deliver = r.t_deliver;
    EXPECT_GE(r.impact, last_impact);
    if (r.kind == sim::BallReport::Kind::kAfterImpact) {
      EXPECT_EQ(r.impact, last_impact + 1);  // one first plan per impact, in order
      last_impact = r.impact;
      last_estimate = r.t_deliver;
    } else {
      // re-plans at most every replan_period (0.02 s) after the flight's previous report
      EXPECT_GE(r.t_deliver - last_estimate, o.replan_period - 1e-9);
      last_estimate = r.t_deliver;
      // only while the coming impact lies ahead
      if (r.impact < static_cast<int>(J.impact_time.size())) {
        EXPECT_LT(r.t_deliver, J.impact_time[static_cast<std::size_t>(r.impact)]);
      }
    }
    EXPECT_TRUE(r.state.is_finite());
    EXPECT_TRUE(x.has_truth);
  }
  EXPECT_EQ(last_impact, 6);
  std::printf("first reports: impact point within %.2f mm\n", 1e3 * worst_point);
}

TEST(CameraSensor, DetectsEveryImpactFromTheFramesAlone) {
  // Detection against the simulator's truth: every impact found once, none invented, the
  // impact time consistent with its reported sd, the first plan's report soon after the
  // impact; 10 runs.
  double worst_time = 0.0, worst_delay = 0.0, worst_z = 0.0, z2 = 0.0;
  int detections = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const Juggle J = make_juggle(5, seed);
    sim::CameraSensorOptions o = case_camera();
    o.camera.seed = seed;
    sim::CameraSensor sensor(o);
    const std::vector<Report> reps = drive(sensor, J);
    const sim::CameraSensorStats& st = sensor.stats();
    EXPECT_EQ(st.detected_impacts, 5) << "seed " << seed;
    EXPECT_EQ(st.true_impacts, 5);
    EXPECT_EQ(st.after_impact_reports, 5);
    int first = 0;
    for (const Report& x : reps) {
      if (x.r.kind != sim::BallReport::Kind::kAfterImpact) continue;
      ++first;
      const double t_true = J.impact_time[static_cast<std::size_t>(x.r.impact - 1)];
      worst_time = std::max(worst_time, std::abs(x.r.t_impact - t_true));
      worst_delay = std::max(worst_delay, x.r.t_deliver - t_true);
      // the sensor's own figure agrees with the reports
      EXPECT_LE(std::abs(x.r.t_impact - t_true), st.max_impact_time_error + 1e-12);
    }
    EXPECT_EQ(first, 5);
    worst_z = std::max(worst_z, st.max_impact_time_z);
    z2 += st.sum_impact_time_z2;
    detections += st.matched_impacts;
  }
  std::printf("impact time error <= %.3f ms (<= %.2f sd, mean z^2 %.2f over %d), first report <= %.1f ms after the impact\n",
              1e3 * worst_time, worst_z, z2 / detections, detections, 1e3 * worst_delay);
  EXPECT_EQ(detections, 50);
  // The impact time is where the two fitted flights cross; its sd is the fits' position
  // sd at the crossing over the velocity change: the new flight's first fit (3-4 frames
  // after the occlusion, extrapolated ~10 ms back) is ~1.5-2 mm wide there and
  // |v+ - v-| ~ 5 m/s, so sd ~ 0.3-0.4 ms, and the worst of 50 detections (~3 sd) lies
  // beyond 1 ms by chance, not by a fault. So the test is statistical: the errors
  // normalised by the sensor's own sd have mean square in the 99 % chi-square band of
  // 50 dof, none beyond 4 sd (p ~ 6e-5 each), and the worst within 4 x 0.4 ms.
  EXPECT_GT(z2 / detections, 0.560);
  EXPECT_LT(z2 / detections, 1.590);
  EXPECT_LT(worst_z, 4.0);
  EXPECT_LT(worst_time, 1.6e-3);
  // occlusion (4 cm at ~3 m/s: ~13 ms), three frames to see the break (10 ms), latency 10 ms
  EXPECT_LT(worst_delay, 0.06);
}

TEST(CameraSensor, OnePlanPerFlightWithoutReplanning) {
  const Juggle J = make_juggle(5, 4);
  sim::CameraSensorOptions o = case_camera();
  o.replan = false;
  sim::CameraSensor sensor(o);
  const std::vector<Report> reps = drive(sensor, J);
  ASSERT_EQ(reps.size(), 5u);
  for (const Report& x : reps) {
    EXPECT_EQ(x.r.kind, sim::BallReport::Kind::kAfterImpact);
    // the first fit delivered at or after 100 ms past the (estimated) impact
    EXPECT_GE(x.r.t_deliver, x.r.t_impact + o.plan_delay - 1e-9);
    EXPECT_LT(x.r.t_deliver, x.r.t_impact + o.plan_delay + 0.02);
  }
}

TEST(CameraSensor, NoGroundTruthInTheReports) {
  // The true velocity, spin and post-impact states are labels: garbage there leaves every
  // reported state, time and covariance bit-identical (only the labels change).
  const Juggle J = make_juggle(4, 5);
  sim::CameraSensor a(case_camera()), b(case_camera());
  const std::vector<Report> ra = drive(a, J, false), rb = drive(b, J, true);
  ASSERT_EQ(ra.size(), rb.size());
  for (std::size_t i = 0; i < ra.size(); ++i) {
    const sim::BallReport &x = ra[i].r, &y = rb[i].r;
    EXPECT_EQ(x.kind, y.kind);
    EXPECT_EQ(x.impact, y.impact);
    EXPECT_EQ(x.t_state, y.t_state);
    EXPECT_EQ(x.t_deliver, y.t_deliver);
    EXPECT_EQ(x.t_impact, y.t_impact);
    EXPECT_TRUE(x.state.p == y.state.p && x.state.v == y.state.v && x.state.w == y.state.w) << i;
    EXPECT_TRUE(x.covariance == y.covariance) << i;
    EXPECT_FALSE(ra[i].truth.v == rb[i].truth.v);  // the labels did change
  }
  // and the reported state is an estimate, not the truth: errors of the size the
  // covariance gives (NEES of (p, v) over all reports near d = 6)
  double nees = 0.0;
  int n = 0;
  for (const Report& x : ra) {
    Vec6 e;
    e << x.r.state.p - x.truth.p, x.r.state.v - x.truth.v;
    EXPECT_GT(e.head<3>().norm(), 0.0);
    nees += e.dot(x.r.covariance.ldlt().solve(e));
    ++n;
  }
  std::printf("mean NEES of the reports %.2f over %d\n", nees / n, n);
  EXPECT_GT(nees / n, 2.0);
  EXPECT_LT(nees / n, 15.0);
}

TEST(CameraSensor, FalseBreaksAwayFromThePlanAreNotImpacts) {
  // The loop's plan puts the impacts 0.2 s later than they are: the breaks the estimator
  // finds are then not the planned impacts (counted as false breaks, not reported).
  const Juggle J = make_juggle(3, 6);
  sim::CameraSensor sensor(case_camera());
  sensor.reset(0.0, J.x[0]);
  sensor.pipeline().reset(0.0, J.x[0]);
  juggling::ImpactRecord rec;
  rec.index = 1;
  rec.planned_time = J.impact_time[0] + 0.2;
  sensor.pipeline().on_plan(rec);
  int after = 0;
  for (std::size_t k = 0; k + 1 < J.x.size() && k < 900; ++k) {
    sim::SensorView view;
    view.t = static_cast<double>(k) * J.dt;
    view.ball = J.x[k];
    view.paddles[0] = {Vec3(0, 0, -5), Vec3::UnitZ(), 0.15};
    view.paddles[1] = view.paddles[0];
    sensor.observe(view);
    sim::BallReport r;
    while (sensor.pipeline().poll(view.t + 1e-12, r)) after += r.kind == sim::BallReport::Kind::kAfterImpact;
  }
  EXPECT_EQ(after, 0);
  EXPECT_EQ(sensor.stats().detected_impacts, 0);
  EXPECT_GE(sensor.stats().false_breaks, 1);
  EXPECT_EQ(sensor.pipeline().flight(), 0);
}

TEST(CameraSensor, ObserveAndPollDoNotAllocate) {
  const Juggle J = make_juggle(3, 7);
  sim::CameraSensor sensor(case_camera());
  sensor.reset(0.0, J.x[0]);
  sensor.pipeline().reset(0.0, J.x[0]);
  juggling::ImpactRecord rec;
  rec.index = 1;
  rec.planned_time = J.impact_time[0];
  sensor.pipeline().on_plan(rec);
  int reports = 0;
  {
    test::AllocationCounter counter;
    Eigen::internal::set_is_malloc_allowed(false);
    for (std::size_t k = 0; k + 1 < J.x.size(); ++k) {
      sim::SensorView view;
      view.t = static_cast<double>(k) * J.dt;
      view.ball = J.x[k];
      sensor.observe(view);
      sim::BallReport r;
      while (sensor.pipeline().poll(view.t + 1e-12, r)) ++reports;
    }
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(counter.count(), 0u);
  }
  EXPECT_GT(reports, 20);
}

TEST(CameraSensor, BadInputIsRefusedOrIgnored) {
  sim::CameraSensorOptions o;
  auto bad = [](auto edit, const char* what) {
    sim::CameraSensorOptions x;
    edit(x);
    try {
      sim::CameraSensor s(x);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(what));
    }
  };
  bad([](auto& x) { x.replan_period = -0.01; }, "CameraSensorOptions.replan_period = -0.01");
  bad([](auto& x) { x.plan_delay = 2.0; }, "CameraSensorOptions.plan_delay = 2");
  bad([](auto& x) { x.spin_prior_sigma = 0.0; }, "CameraSensorOptions.spin_prior_sigma = 0");
  bad([](auto& x) { x.impact_window = kNaN; }, "CameraSensorOptions.impact_window = nan");
  bad([](auto& x) { x.camera.frame_rate = 0.0; }, "CameraOptions.frame_rate = 0");
  bad([](auto& x) { x.estimator.min_frames = 1; }, "EstimatorOptions.min_frames = 1");
  // a NaN world, a NaN clock: no frame, no report, no crash; the sensor goes on afterwards
  sim::CameraSensor s(o);
  s.reset(0.0, ball::BallState());
  sim::SensorView v;
  v.t = kNaN;
  s.observe(v);
  v.t = 0.0;
  v.ball.p = Vec3(kNaN, 0, 0);
  s.observe(v);
  sim::BallReport r;
  EXPECT_FALSE(s.pipeline().poll(kNaN, r));
  EXPECT_FALSE(s.pipeline().poll(1.0, r));
  EXPECT_EQ(s.stats().frames_fed, 0);
  EXPECT_EQ(s.camera().counters().invalid, 1);
}

// ---- the acceleration jump at a re-plan -------------------------------------------------

TEST(Replanning, AccelerationJumpIsTheClosedFormOfTheChangedGoal) {
  // A re-plan keeps the impact time and restarts the hitting paddle's cubic from its own
  // position and velocity at t_now: the new cubic minus the old is the cubic with zero
  // start and end (dp, dv) over tau = T - t_now, so the reference acceleration jumps by
  // exactly 6 dp / tau^2 - 2 dv / tau (docs/perception.md), the other paddle not at all.
  juggling::JugglerConfig config;
  config.schedule.intervals = {0.3, 0.5, 0.5};
  juggling::Juggler loop = juggling::make_default_juggler(config);
  const ball::BallState x0(Vec3(0.25, 0, 0.4), Vec3(1.65, -0.2, 0.05));
  ASSERT_TRUE(juggling::usable(loop.start(0.0, x0)));
  const ball::FlightModel<> model = ball::make_flight_model(ball::BallParams());
  double worst = 0.0;
  for (const double t_now : {0.05, 0.12, 0.2, 0.245}) {
    const juggling::ImpactRecord before = *loop.record(1);
    ball::BallState x;
    ball::integrate_dopri5_fixed(model, x0, t_now, 50, x);
    x.p += Vec3(1e-3, -0.5e-3, 0.8e-3);  // an estimate a millimetre off
    x.v += Vec3(0.01, 0.005, -0.01);
    planning::MotionSample s0[2], s1[2];
    for (int k = 0; k < 2; ++k) loop.reference(k, t_now, s0[k]);
    ASSERT_TRUE(juggling::usable(loop.replan(t_now, x, t_now).status));
    const juggling::ImpactRecord& after = *loop.record(1);
    for (int k = 0; k < 2; ++k) loop.reference(k, t_now, s1[k]);
    const double tau = before.planned_time - t_now;
    const Vec3 dp = after.plan.world_p_paddle - before.plan.world_p_paddle;
    const Vec3 dv = after.plan.world_v_paddle - before.plan.world_v_paddle;
    const Vec3 expected = 6.0 * dp / (tau * tau) - 2.0 * dv / tau;
    const int k = after.paddle;
    const Vec3 jump = s1[k].linear_acceleration - s0[k].linear_acceleration;
    EXPECT_LT((jump - expected).norm(), 1e-6 * (1.0 + expected.norm())) << "t_now " << t_now;
    EXPECT_GT(jump.norm(), 0.0);
    // pose and twist continuous; the other paddle untouched
    EXPECT_LT((s1[k].position - s0[k].position).norm(), 1e-12);
    EXPECT_LT((s1[k].linear_velocity - s0[k].linear_velocity).norm(), 1e-10);
    EXPECT_LT((s1[1 - k].linear_acceleration - s0[1 - k].linear_acceleration).norm(), 1e-12);
    worst = std::max(worst, jump.norm());
  }
  // within the commit time the loop refuses: the jump is bounded by the closed form at tau >= commit_time
  const ball::BallState x = x0;
  const juggling::LoopOutcome committed = loop.replan(0.26, x, 0.26);
  EXPECT_EQ(committed.status, juggling::JugglerStatus::kOk);  // a normal outcome, not a degradation
  EXPECT_EQ(committed.action, juggling::LoopAction::kCommitted);
  std::printf("largest jump %.3f m/s^2\n", worst);
}

namespace {
/// A sensor for the simulator test below: the exact state after each impact, then one
/// re-plan per flight from the true state plus a known offset, 0.15 s into the flight.
class OffsetSensor final : public sim::BallSensor {
 public:
  std::shared_ptr<runtime::BallSource> source() const override { return queue_; }
  void reset(double, const ball::BallState&) override {
    flight_ = 0;
    t_impact_ = 0.0;
    sent_ = false;
  }
  void observe(const sim::SensorView& v) override {
    if (!sent_ && v.t >= t_impact_ + 0.15 - 1e-9) {
      sim::BallReport r;
      r.kind = sim::BallReport::Kind::kEstimate;
      r.impact = flight_;
      r.t_impact = t_impact_;
      r.t_state = r.t_deliver = v.t;
      r.state = v.ball;
      r.state.p += Vec3(2e-3, -1e-3, 1.5e-3);
      r.state.v += Vec3(0.02, 0.01, -0.02);
      queue_->push(r);
      sent_ = true;
    }
  }
  void on_impact(int j, double t, const ball::BallState& after) override {
    sim::BallReport r;
    r.kind = sim::BallReport::Kind::kAfterImpact;
    r.impact = j;
    r.t_impact = r.t_state = r.t_deliver = t;
    r.state = after;
    queue_->push(r);
    flight_ = j;
    t_impact_ = t;
    sent_ = false;
  }
  bool truth(const sim::BallReport&, ball::BallState&) const override { return false; }

 private:
  std::shared_ptr<runtime::ReportQueue> queue_ = std::make_shared<runtime::ReportQueue>();
  bool sent_ = false;
  int flight_ = 0;
  double t_impact_ = 0.0;
};

/// Forwards to a loop and keeps, for each re-plan, the closed-form jump of the hitting
/// paddle's acceleration from the records before and after.
class JumpLoop final : public juggling::Loop {
 public:
  explicit JumpLoop(std::unique_ptr<juggling::Loop> inner) : inner_(std::move(inner)) {}
  std::vector<double> jumps;
  const juggling::JugglerConfig& config() const override { return inner_->config(); }
  juggling::JugglerStatus start(double t, const ball::BallState& x) override { return inner_->start(t, x); }
  juggling::LoopOutcome on_impact_state(int j, double ti, double ts, const ball::BallState& x, double tn) override {
    return inner_->on_impact_state(j, ti, ts, x, tn);
  }
  juggling::LoopOutcome replan(double ts, const ball::BallState& x, double tn) override {
    const juggling::ImpactRecord before = *inner_->record(inner_->planned_impacts());
    const auto s = inner_->replan(ts, x, tn);
    if (s.action == juggling::LoopAction::kCommitted || !juggling::usable(s.status)) return s;
    const juggling::ImpactRecord& after = *inner_->record(inner_->planned_impacts());
    const double tau = before.planned_time - tn;
    jumps.push_back((6.0 * (after.plan.world_p_paddle - before.plan.world_p_paddle) / (tau * tau) -
                     2.0 * (after.plan.world_v_paddle - before.plan.world_v_paddle) / tau)
                        .norm());
    return s;
  }
  planning::PlanStatus reference(int k, double t, planning::MotionSample& out) const override {
    return inner_->reference(k, t, out);
  }
  const juggling::ImpactRecord* record(int j) const override { return inner_->record(j); }
  int planned_impacts() const override { return inner_->planned_impacts(); }

 private:
  std::unique_ptr<juggling::Loop> inner_;
};
}  // namespace

TEST(Replanning, SimulatorReportsTheLargestJumpOfItsRePlans) {
  sim::Scenario s = sim::load_scenario(kScenarios + "case1.yaml");
  s.mode = sim::PaddleMode::kKinematic;
  auto loop = std::make_unique<JumpLoop>(sim::make_loop(s));
  JumpLoop* jl = loop.get();
  sim::Simulator simulator(sim::make_world(s), std::move(loop), sim::make_paddles(s),
                           std::make_unique<OffsetSensor>(), s.options);
  const sim::SimResult r = simulator.run(s.initial);
  ASSERT_TRUE(r.completed()) << r.message;
  ASSERT_EQ(jl->jumps.size(), 10u);  // one re-plan per flight
  double worst = 0.0;
  for (const double j : jl->jumps) worst = std::max(worst, j);
  EXPECT_GT(worst, 0.1);
  EXPECT_NEAR(r.max_accel_jump, worst, 1e-6 * worst);
  double per_impact = 0.0;
  for (const auto& o : r.impacts) {
    per_impact = std::max(per_impact, o.accel_jump);
    EXPECT_EQ(o.replans, 1);
  }
  EXPECT_EQ(per_impact, r.max_accel_jump);
  EXPECT_GT(r.max_plan_accel_jump, 0.0);  // the after-impact plans replace the provisional return
}

// ---- closed loop on the camera ----------------------------------------------------------

namespace {
sim::Scenario camera_case1(int impacts, bool replan, std::uint64_t seed, bool robot = false) {
  sim::Scenario s = sim::load_scenario(kScenarios + "case1_camera.yaml");
  if (!robot) s.mode = sim::PaddleMode::kKinematic;
  s.options.max_impacts = impacts;
  s.camera.replan = replan;
  s.camera.camera.seed = seed;
  s.output_dir.clear();
  return s;
}
}  // namespace

TEST(Perception, ReplanningBeatsOnePlanOnTheSameFrames) {
  // The same camera seeds, kinematic paddles: re-planning during the flight (the last
  // plan from ~0.4 s of frames) against one plan 100 ms after each impact.
  double sum_replan = 0.0, sum_once = 0.0, est_replan = 0.0, est_once = 0.0;
  int n = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const sim::SimResult a = sim::run(camera_case1(12, true, seed));
    const sim::SimResult b = sim::run(camera_case1(12, false, seed));
    ASSERT_TRUE(a.completed()) << a.message;
    ASSERT_TRUE(b.completed()) << b.message;
    ASSERT_EQ(a.impact_count, 12);
    sum_replan += a.mean_error;
    sum_once += b.mean_error;
    for (std::size_t i = 1; i < a.impacts.size(); ++i) {
      est_replan += a.impacts[i].estimate_position_error;
      est_once += b.impacts[i].estimate_position_error;
      ++n;
      EXPECT_GE(a.impacts[i].replans, 5);
      EXPECT_EQ(b.impacts[i].replans, 0);
    }
    EXPECT_GT(a.max_accel_jump, 0.0);
    EXPECT_EQ(b.max_accel_jump, 0.0);
  }
  std::printf("mean error: re-planning %.3f mm, one plan %.3f mm; estimate error at the plan %.3f / %.3f mm\n",
              1e3 * sum_replan / 3, 1e3 * sum_once / 3, 1e3 * est_replan / n, 1e3 * est_once / n);
  EXPECT_LT(sum_replan, 0.7 * sum_once);
  EXPECT_LT(est_replan, est_once);
}

TEST(Perception, RobotInTheLoopOnTheCamera) {
  // A shorter run of examples/perception_study's case 1 (robot in the loop, the camera's
  // 2 % drops and 1 % outliers): every impact detected, within the bounds.
  const sim::Scenario s = camera_case1(12, true, 1, true);
  sim::Simulator simulator = sim::make_simulator(s);
  const sim::SimResult r = simulator.run(s.initial);
  ASSERT_TRUE(r.completed()) << r.message;
  EXPECT_EQ(r.impact_count, 12);
  EXPECT_EQ(r.drops, 0);
  const auto& cam = dynamic_cast<const sim::CameraSensor&>(simulator.sensor());
  EXPECT_EQ(cam.stats().detected_impacts, 11);  // the 12th ends the run before the camera sees it
  EXPECT_EQ(cam.stats().false_breaks, 0);
  EXPECT_LT(r.mean_error, 3e-3);
  EXPECT_LT(r.max_error, 10e-3);
  for (std::size_t i = 1; i < r.impacts.size(); ++i) {
    const sim::ImpactOutcome& o = r.impacts[i];
    EXPECT_TRUE(std::isfinite(o.estimate_position_error));
    EXPECT_GT(o.estimate_position_sd, 0.0);
    EXPECT_LT(o.estimate_position_error, o.first_estimate_position_error + 5e-3);
  }
}

// ---- scenario keys --------------------------------------------------------------------------

namespace {
std::string camera_yaml(const std::string& sensor) {
  return "ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\n"
         "schedule: {intervals: [0.3, 0.5]}\npaddles: kinematic\nsensor: " +
         sensor + "\n";
}
void expect_error(const std::string& sensor, const char* what) {
  try {
    (void)sim::parse_scenario(camera_yaml(sensor));
    ADD_FAILURE() << "accepted: " << sensor;
  } catch (const std::exception& e) {
    EXPECT_THAT(e.what(), HasSubstr(what)) << sensor;
  }
}
}  // namespace

TEST(PerceptionScenario, CameraKeysAreRead) {
  const sim::Scenario s = sim::parse_scenario(camera_yaml(
      "{kind: camera, frame_rate: 100, latency: 0.02, noise_sigma: [0.001, 0.001, 0.003], drop_probability: 0.05, "
      "burst_probability: 0.01, mean_burst_length: 4, outlier_probability: 0.02, outlier_radius: 0.1, "
      "occlusion_distance: 0.05, occlude_line_of_sight: true, field_of_view: rectangular, fov: [1.0, 0.8], "
      "pose: {position: [0.3, -1.5, 0.2], rpy: [-1.5707963, 0, 0]}, seed: 9, replan: false, replan_period: 0.01, "
      "plan_delay: 0.08, spin_prior_sigma: 5, impact_window: 0.05, "
      "estimator: {max_frames: 100, min_frames: 4, max_step: 0.004, loss: cauchy, loss_scale: 2.5, gate: 20, "
      "break_frames: 4, break_probability: 0.01, covariance_scaling: model, scale_prior_dof: 5, max_iterations: 30, "
      "update_tolerance: 0.1, spin_prior_sigma: 20}}"));
  ASSERT_TRUE(s.camera_sensor);
  const sim::CameraSensorOptions& o = s.camera;
  EXPECT_EQ(o.camera.frame_rate, 100);
  EXPECT_EQ(o.camera.latency, 0.02);
  EXPECT_EQ(o.camera.noise_sigma, Vec3(0.001, 0.001, 0.003));
  EXPECT_EQ(o.camera.drop_probability, 0.05);
  EXPECT_EQ(o.camera.burst_probability, 0.01);
  EXPECT_EQ(o.camera.mean_burst_length, 4);
  EXPECT_EQ(o.camera.outlier_probability, 0.02);
  EXPECT_EQ(o.camera.outlier_radius, 0.1);
  EXPECT_EQ(o.camera.occlusion_distance, 0.05);
  EXPECT_TRUE(o.camera.occlude_line_of_sight);
  EXPECT_EQ(o.camera.field_of_view, sim::FieldOfView::kRectangular);
  EXPECT_EQ(o.camera.fov_horizontal, 1.0);
  EXPECT_EQ(o.camera.fov_vertical, 0.8);
  EXPECT_NEAR(o.camera.world_T_camera.translation().y(), -1.5, 0);
  EXPECT_NEAR((o.camera.world_T_camera.linear() * Vec3::UnitZ()).y(), 1.0, 1e-7);  // looking along +y
  EXPECT_EQ(o.camera.seed, 9u);
  EXPECT_FALSE(o.replan);
  EXPECT_EQ(o.replan_period, 0.01);
  EXPECT_EQ(o.plan_delay, 0.08);
  EXPECT_EQ(o.spin_prior_sigma, 5);
  EXPECT_EQ(o.impact_window, 0.05);
  EXPECT_EQ(o.estimator.max_frames, 100);
  EXPECT_EQ(o.estimator.min_frames, 4);
  EXPECT_EQ(o.estimator.max_step, 0.004);
  EXPECT_EQ(o.estimator.loss, estimation::RobustLossKind::kCauchy);
  EXPECT_EQ(o.estimator.loss_scale, 2.5);
  EXPECT_EQ(o.estimator.gate, 20);
  EXPECT_EQ(o.estimator.break_frames, 4);
  EXPECT_EQ(o.estimator.break_probability, 0.01);
  EXPECT_EQ(o.estimator.covariance_scaling, estimation::CovarianceScaling::kModel);
  EXPECT_EQ(o.estimator.scale_prior_dof, 5);
  EXPECT_EQ(o.estimator.max_iterations, 30);
  EXPECT_EQ(o.estimator.update_tolerance, 0.1);
  EXPECT_EQ(o.estimator.default_spin_prior.covariance(0, 0), 400.0);
  // make_sensor builds the camera sensor, its estimator on the planner's ball
  const std::unique_ptr<sim::BallSensor> sensor = sim::make_sensor(s);
  ASSERT_NE(dynamic_cast<sim::CameraSensor*>(sensor.get()), nullptr);
  // the shipped camera scenarios load
  for (const char* f : {"case1_camera.yaml", "case2_camera.yaml", "case3_consistent_camera.yaml"}) {
    const sim::Scenario c = sim::load_scenario(kScenarios + f);
    EXPECT_TRUE(c.camera_sensor) << f;
    EXPECT_EQ(c.camera.camera.frame_rate, 200) << f;
    EXPECT_EQ(c.loop.commit_time, 0.05) << f;
  }
  EXPECT_EQ(sim::load_scenario(kScenarios + "case1_camera.yaml").loop.schedule.impacts(), 100);
  // without kind: the state sensor, as before
  EXPECT_FALSE(sim::parse_scenario(camera_yaml("{position_sigma: 0.001}")).camera_sensor);
}

TEST(PerceptionScenario, BadKeysAndValuesAreNamed) {
  expect_error("{kind: camera, frame_rat: 200}", "sensor.frame_rat: unknown key");
  expect_error("{kind: radar}", "sensor.kind: 'radar': expected one of state, camera");
  expect_error("{frame_rate: 200}", "sensor.frame_rate: unknown key");         // a camera key without kind: camera
  expect_error("{kind: camera, position_sigma: 0.001}", "sensor.position_sigma: unknown key");
  expect_error("{kind: camera, frame_rate: -5}", "sensor.frame_rate = -5: expected a number in [1, 10000] Hz");
  expect_error("{kind: camera, latency: fast}", "sensor.latency: expected a number, got 'fast'");
  expect_error("{kind: camera, noise_sigma: [0.001, 0.002]}", "sensor.noise_sigma: expected a list of 3 numbers");
  expect_error("{kind: camera, drop_probability: 1.5}", "sensor.drop_probability = 1.5: expected a number in [0, 1)");
  expect_error("{kind: camera, fov: 1.0}", "sensor.fov: needs field_of_view");
  expect_error("{kind: camera, field_of_view: rectangular, fov: 1.0}", "sensor.fov: expected [horizontal, vertical]");
  expect_error("{kind: camera, field_of_view: fisheye}", "sensor.field_of_view: 'fisheye'");
  expect_error("{kind: camera, seed: -1}", "sensor.seed: expected a non-negative integer");
  expect_error("{kind: camera, replan: sometimes}", "sensor.replan: expected true or false");
  expect_error("{kind: camera, replan_period: 5}", "sensor.replan_period = 5: expected a number in [0, 1] s");
  expect_error("{kind: camera, impact_window: 0}", "sensor.impact_window = 0: expected a number in (0, 1] s");
  expect_error("{kind: camera, estimator: {loss: l2}}", "sensor.estimator.loss: 'l2'");
  expect_error("{kind: camera, estimator: {max_frames: 1000}}", "sensor.estimator.max_frames = 1000: expected an integer in [3, 128] frames");
  expect_error("{kind: camera, estimator: {gates: 3}}", "sensor.estimator.gates: unknown key");
  expect_error("{kind: camera, estimator: {spin_prior_sigma: 0}}", "sensor.estimator.spin_prior_sigma");
}
