// The runtime (docs/runtime.md): the executive and the camera pipeline, apart from the
// simulator: no truth reaches them, tick() never waits for the planner nor allocates, a
// control period that is not the CLIK step is refused, and the pipeline's queue is bounded.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <functional>
#include <thread>

#include "malloc_counter.h"

#include <juggler/runtime/camera_pipeline.h>
#include <juggler/runtime/executive.h>
#include <juggler/sim/camera_sensor.h>
#include <juggler/config/scenario.h>

using namespace juggler;
using ::testing::HasSubstr;

namespace {
const std::string kScenarios = std::string(JUGGLER_SOURCE_DIR) + "/examples/scenarios/";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Passes everything to a camera sensor, with every truth label scrambled: the true
/// velocity and spin at each exposure, and the true impact times and states. Only the
/// true position, which is what the camera sees, stays.
class ScramblingSensor final : public sim::BallSensor {
 public:
  explicit ScramblingSensor(std::unique_ptr<sim::BallSensor> inner) : inner_(std::move(inner)) {}
  std::shared_ptr<runtime::BallSource> source() const override { return inner_->source(); }
  void reset(double t0, const ball::BallState& initial) override { inner_->reset(t0, initial); }
  void observe(const sim::SensorView& view) override {
    sim::SensorView v = view;
    v.ball.v = Vec3(1e3, -7.0, 3.0);
    v.ball.w = Vec3(-500.0, 2.0, 9.0);
    inner_->observe(v);
  }
  void on_impact(int j, double t, const ball::BallState& after) override {
    ball::BallState garbage = after;
    garbage.p *= -2.0;
    garbage.v *= -3.0;
    garbage.w.setConstant(77.0);
    inner_->on_impact(j, t + 0.0371, garbage);
  }
  void on_report(const sim::BallReport& r) override { inner_->on_report(r); }
  bool truth(const sim::BallReport& r, ball::BallState& x) const override { return inner_->truth(r, x); }

 private:
  std::unique_ptr<sim::BallSensor> inner_;
};
}  // namespace

TEST(Executive, ScrambledTruthLabelsLeaveItsOutputsBitIdentical) {
  // Case 1 on the robot with the camera: the plant keeps the truth for its metrics; garbage
  // in every label leaves the executive's commands, and so the world's outcome, bit-identical.
  sim::Scenario s = sim::load_scenario(kScenarios + "case1_camera.yaml");
  sim::set_impacts(s, 8);
  auto run = [&](bool scramble) {
    auto robot = sim::make_robot(s);
    std::unique_ptr<sim::BallSensor> sensor = sim::make_sensor(s);
    if (scramble) sensor = std::make_unique<ScramblingSensor>(std::move(sensor));
    sim::Simulator simulator(sim::make_world(s), sim::make_loop(s, robot), sim::make_paddles(s, robot),
                             std::move(sensor), s.options);
    return simulator.run(s.initial);
  };
  const sim::SimResult a = run(false), b = run(true);
  ASSERT_EQ(a.status, sim::SimStatus::kOk) << a.message;
  ASSERT_EQ(a.impacts.size(), b.impacts.size());
  ASSERT_EQ(a.impacts.size(), 8u);
  int labels_changed = 0;
  for (std::size_t i = 0; i < a.impacts.size(); ++i) {
    const sim::ImpactOutcome &x = a.impacts[i], &y = b.impacts[i];
    EXPECT_EQ(x.time, y.time) << i;
    EXPECT_TRUE(x.point == y.point && x.v_plus == y.v_plus) << i;
    EXPECT_EQ(x.planned_time, y.planned_time) << i;
    EXPECT_TRUE(x.planned_point == y.planned_point) << i;
    EXPECT_EQ(x.estimate_time, y.estimate_time) << i;
    EXPECT_EQ(x.replans, y.replans) << i;
    labels_changed += !(x.estimate_velocity_error == y.estimate_velocity_error);
  }
  EXPECT_EQ(a.ticks, b.ticks);
  EXPECT_EQ(a.max_tracking_error, b.max_tracking_error);
  EXPECT_EQ(a.replans, b.replans);
  EXPECT_GE(labels_changed, 1);  // the labels did change, the metrics saw them
}

TEST(Executive, AControlPeriodThatIsNotTheClikStepIsRefused) {
  // A 2 ms tick with a 1 ms CLIK step would integrate half the motion per tick: refused,
  // with the two periods named, by the executive and by the simulator.
  sim::Scenario s = sim::load_scenario(kScenarios + "case1.yaml");
  auto robot = sim::make_robot(s);
  ASSERT_DOUBLE_EQ(robot->clik_options().dt, 1e-3);
  runtime::ExecutiveOptions o;
  o.dt = 2e-3;
  try {
    runtime::Executive e(sim::make_loop(s, robot), std::make_shared<runtime::ReportQueue>(), robot, o);
    ADD_FAILURE() << "a 2 ms executive on a 1 ms CLIK was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("ExecutiveOptions.dt = 0.002"));
    EXPECT_THAT(e.what(), HasSubstr("CLIK step (robot clik.dt = 0.001"));
  }
  s.options.dt = 2e-3;
  try {
    sim::Simulator simulator(sim::make_world(s), sim::make_loop(s, robot), sim::make_paddles(s, robot),
                             sim::make_sensor(s), s.options);
    ADD_FAILURE() << "a 2 ms simulator tick on a 1 ms CLIK was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("SimOptions.dt = 0.002"));
  }
}

namespace {
/// A loop that holds its planner inside on_impact_state until released (a plan that
/// takes long), forwarding everything to the real loop.
class SlowLoop final : public juggling::Loop {
 public:
  explicit SlowLoop(std::unique_ptr<juggling::Loop> inner) : inner_(std::move(inner)) {}
  std::atomic<bool> inside{false}, release{false};
  const juggling::JugglerConfig& config() const override { return inner_->config(); }
  juggling::JugglerStatus start(double t, const ball::BallState& x) override { return inner_->start(t, x); }
  juggling::LoopOutcome on_impact_state(int j, double ti, double ts, const ball::BallState& x, double tn) override {
    inside = true;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!release && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    const juggling::LoopOutcome o = inner_->on_impact_state(j, ti, ts, x, tn);
    inside = false;
    return o;
  }
  juggling::LoopOutcome replan(double ts, const ball::BallState& x, double tn) override { return inner_->replan(ts, x, tn); }
  planning::PlanStatus reference(int k, double t, planning::MotionSample& out) const override {
    return inner_->reference(k, t, out);
  }
  const planning::PaddleTrajectory* paddle_trajectory(int k) const override { return inner_->paddle_trajectory(k); }
  const juggling::ImpactRecord* record(int j) const override { return inner_->record(j); }
  int planned_impacts() const override { return inner_->planned_impacts(); }

 private:
  std::unique_ptr<juggling::Loop> inner_;
};
}  // namespace

TEST(Executive, TickNeverWaitsForThePlannerAndNeverAllocates) {
  // The planner (service) runs in a worker thread and is held inside a plan; the control
  // thread ticks on, with CLIK on the robot, 40 times, without a single allocation. Were
  // tick waiting for the planner, the 40 ticks could not happen while the plan is held.
  sim::Scenario s = sim::load_scenario(kScenarios + "case1.yaml");
  auto robot = sim::make_robot(s);
  auto slow = std::make_unique<SlowLoop>(sim::make_loop(s, robot));
  SlowLoop* loop = slow.get();
  auto queue = std::make_shared<runtime::ReportQueue>();
  runtime::ExecutiveOptions o;
  runtime::Executive exec(std::move(slow), queue, robot, o);
  runtime::JointState measured{robot->rest_configuration(), robot::VecX::Zero(robot->rest_configuration().size())};
  ASSERT_EQ(exec.start(0.0, s.initial, &measured), runtime::ExecutiveStatus::kOk);
  runtime::JointCommand command = exec.make_command();
  const juggling::ImpactRecord r1 = *exec.loop().record(1);
  // Follow the plan to just past impact 1.
  long k = 0;
  bool serviced = true;  // the planner side runs inline until the worker takes over
  auto tick = [&] {
    const double t = static_cast<double>(k++) * o.dt;
    if (serviced) (void)exec.service(t);
    const runtime::ExecutiveStatus st = exec.tick(t, measured, command);
    measured.q = command.q;
    return st;
  };
  while (static_cast<double>(k) * o.dt < r1.planned_time + 0.002) ASSERT_EQ(tick(), runtime::ExecutiveStatus::kOk);
  // The ball after impact 1, as planned, arrives: the worker plans impact 2.
  sim::BallReport rep;
  rep.impact = 1;
  rep.t_impact = rep.t_state = r1.planned_time;
  rep.t_deliver = static_cast<double>(k) * o.dt;
  rep.state = ball::BallState(r1.plan.p_imp, r1.plan.v_plus, r1.plan.w_plus);
  ASSERT_TRUE(queue->push(rep));
  const long publications = exec.stats().publications;
  long ticks_seen_inside = -1;
  serviced = false;
  std::thread worker([&] { (void)exec.service(rep.t_deliver); });
  while (!loop->inside) std::this_thread::sleep_for(std::chrono::microseconds(100));
  {
    g_mallocs = 0;
    g_count_malloc = true;
    for (int i = 0; i < 40; ++i) EXPECT_EQ(tick(), runtime::ExecutiveStatus::kOk);
    g_count_malloc = false;
    ticks_seen_inside = loop->inside ? 40 : -1;
  }
  EXPECT_EQ(g_mallocs.load(), 0u);
  loop->release = true;
  worker.join();
  EXPECT_EQ(ticks_seen_inside, 40);  // all 40 ticks ran while the plan was held
  // The plan is published, and the next tick takes it.
  EXPECT_EQ(exec.stats().publications, publications + 1);
  ASSERT_EQ(tick(), runtime::ExecutiveStatus::kOk);
  EXPECT_EQ(exec.loop().planned_impacts(), 2);
  planning::MotionSample a;
  exec.reference(exec.loop().record(2)->paddle, exec.loop().record(2)->planned_time, a);
  EXPECT_LT((a.position - exec.loop().record(2)->plan.world_p_paddle).norm(), 1e-9);
}

TEST(CameraPipeline, ItsQueueIsBoundedAndBadFramesAreCounted) {
  runtime::CameraPipelineOptions o;
  o.frame_queue = 4;
  runtime::CameraPipeline p(o);
  p.reset(0.0, ball::BallState());
  const runtime::Detection d{Vec3(0, 0, 0.5), Mat3::Identity() * 1e-6};
  for (int i = 0; i < 6; ++i) {
    const runtime::FrameStatus s = p.add_frame(0.005 * i, 1.0 + 0.005 * i, &d, 1);  // delivered in a second
    EXPECT_EQ(s, i < 4 ? runtime::FrameStatus::kOk : runtime::FrameStatus::kQueueFull) << i;
  }
  EXPECT_EQ(p.add_frame(kNaN, 2.0, &d, 1), runtime::FrameStatus::kInvalidInput);
  EXPECT_EQ(p.add_frame(2.0, 1.9, &d, 1), runtime::FrameStatus::kInvalidInput);  // delivered before exposure
  EXPECT_EQ(p.add_frame(0.5, 0.9, &d, 1), runtime::FrameStatus::kInvalidInput);  // delivery going back
  EXPECT_EQ(p.add_frame(1.0, 1.05, &d, runtime::kMaxDetections + 1), runtime::FrameStatus::kInvalidInput);
  const runtime::PipelineStats st = p.stats();
  EXPECT_EQ(st.frames_added, 4);
  EXPECT_EQ(st.frames_overflowed, 2);
  EXPECT_EQ(st.frames_invalid, 4);
  // Nothing is delivered before its time; then the four frames reach the estimator.
  runtime::BallReport r;
  EXPECT_FALSE(p.poll(0.99, r));
  EXPECT_EQ(p.stats().frames_fed, 0);
  while (p.poll(1.1, r)) {
  }
  EXPECT_EQ(p.stats().frames_fed, 4);
}

TEST(CameraPipeline, SeveralDetectionsTheNearestToThePredictionIsUsed) {
  // One ball in free fall seen with a decoy 0.3 m away in every frame: the pipeline fits the
  // ball, never the decoy (its fit stays within a few mm of the truth).
  runtime::CameraPipelineOptions o;
  runtime::CameraPipeline p(o);
  const ball::BallState x0(Vec3(0, 0, 1.0), Vec3(0.5, 0, 2.0), Vec3::Zero());
  p.reset(0.0, x0);
  runtime::BallReport r;
  int reports = 0;
  double worst = 0.0;
  for (int i = 0; i < 60; ++i) {
    const double t = 0.005 * i;
    const Vec3 ball = x0.p + x0.v * t + 0.5 * t * t * Vec3(0, 0, -kGravity);
    // the decoy first after the first few frames, once the prediction exists
    runtime::Detection d[2] = {{ball, Mat3::Identity() * 1e-6}, {ball + Vec3(0.3, 0, 0), Mat3::Identity() * 1e-6}};
    if (i >= 8) std::swap(d[0], d[1]);
    ASSERT_EQ(p.add_frame(t, t + 0.01, d, i >= 8 ? 2 : 1), runtime::FrameStatus::kOk);
    while (p.poll(t + 0.01, r)) {
      ++reports;
      const Vec3 truth = x0.p + x0.v * r.t_state + 0.5 * r.t_state * r.t_state * Vec3(0, 0, -kGravity);
      worst = std::max(worst, (r.state.p - truth).norm());
    }
  }
  EXPECT_GT(reports, 5);
  EXPECT_LT(worst, 0.01);
  EXPECT_EQ(p.stats().extra_detections, 52);
}

TEST(Executive, APlanningLatencyPlansForAndPublishesAtThatLaterTime) {
  // Inline, deterministic, and not optimistic: with 10 ms of planning latency every plan is
  // made for 10 ms after its report arrived (the state sensor: at the impact's tick), and
  // case 1 still juggles, the paddles on their plans.
  sim::Scenario s = sim::load_scenario(kScenarios + "case1.yaml");
  s.mode = sim::PaddleMode::kKinematic;
  s.options.planning_latency = 0.01;
  sim::Simulator simulator = sim::make_simulator(s);
  const sim::SimResult r = simulator.run(s.initial);
  ASSERT_EQ(r.status, sim::SimStatus::kOk) << r.message;
  EXPECT_LT(r.max_error, 1e-6);
  const juggling::Loop& L = simulator.executive().loop();
  int checked = 0;
  for (int j = 2; j <= L.planned_impacts(); ++j) {
    const juggling::ImpactRecord* rec = L.record(j);
    ASSERT_NE(rec, nullptr);
    // the report of impact j - 1 came at the first tick after it (<= 1 ms); the plan 10 ms later
    EXPECT_GE(rec->plan_time - rec->state_time, 0.01 - 1e-12) << j;
    EXPECT_LE(rec->plan_time - rec->state_time, 0.011 + 1e-12) << j;
    ++checked;
  }
  EXPECT_EQ(checked, 9);
}

TEST(Executive, ReferencesSentAheadCancelTheRobotsLag) {
  // A world whose paddles lag their commands by 5 ms: case 1 misses by centimetres, unless
  // the executive sends its references 5 ms ahead (then it is back to the numerical floor).
  sim::Scenario s = sim::load_scenario(kScenarios + "case1.yaml");
  s.mode = sim::PaddleMode::kKinematic;
  s.world.paddle_delay = 0.005;
  const sim::SimResult late = sim::run(s);
  s.options.actuation_delay = 0.005;
  const sim::SimResult ahead = sim::run(s);
  EXPECT_GT(late.max_error, 1e-3) << late.message;
  ASSERT_EQ(ahead.status, sim::SimStatus::kOk) << ahead.message;
  EXPECT_LT(ahead.max_error, 1e-6);
}

namespace {
/// Runs the executive on the case-study robot from its start for `seconds`, calling
/// service() when `serviced`, feeding `source`; checks that every command stays within
/// the joint limits, and returns the last tick's status and command.
struct StopRun {
  runtime::ExecutiveStatus cause = runtime::ExecutiveStatus::kOk, last = runtime::ExecutiveStatus::kOk;
  std::string message;
  double failed_at = -1.0;
  int stopping_ticks = 0;
  bool within_limits = true;
  double away_at_failure = 0.0;  // m: the farthest paddle from its rest position when the executive failed
  robot::VecX q;
};
StopRun run_until_stopped(const sim::Scenario& s, std::shared_ptr<runtime::BallSource> source, bool serviced,
                          double seconds, const std::function<void(double)>& feed = nullptr,
                          runtime::ExecutiveOptions o = runtime::ExecutiveOptions()) {
  auto robot = sim::make_robot(s);
  runtime::Executive exec(sim::make_loop(s, robot), std::move(source), robot, o);
  runtime::JointState measured{robot->rest_configuration(), robot::VecX::Zero(robot->rest_configuration().size())};
  EXPECT_EQ(exec.start(0.0, s.initial, &measured), runtime::ExecutiveStatus::kOk);
  runtime::JointCommand c = exec.make_command();
  const robot::RobotModel& m = *robot->model();
  robot::KinematicsData kin(m);
  StopRun out;
  for (long k = 0; k * o.dt < seconds; ++k) {
    const double t = static_cast<double>(k) * o.dt;
    if (feed) feed(t);
    if (serviced) (void)exec.service(t);
    out.last = exec.tick(t, measured, c);
    measured.q = c.q;
    measured.qd = c.qd;
    if (out.failed_at < 0 && exec.status() != runtime::ExecutiveStatus::kOk) {
      out.failed_at = t;
      robot::forward_kinematics(m, kin, c.q);
      for (int p = 0; p < 2; ++p)
        out.away_at_failure = std::max(out.away_at_failure,
                                       (kin.world_T_frame[static_cast<std::size_t>(robot->paddle_frame(p))].translation() -
                                        s.loop.rest[static_cast<std::size_t>(p)].position)
                                           .norm());
    }
    out.stopping_ticks += out.last == runtime::ExecutiveStatus::kStopping;
    for (Eigen::Index i = 0; i < c.q.size(); ++i)
      if (c.q[i] < m.lower_limits()[i] - 1e-12 || c.q[i] > m.upper_limits()[i] + 1e-12 ||
          std::abs(c.qd[i]) > m.velocity_limits()[i] * (1.0 + 1e-9))
        out.within_limits = false;
  }
  out.cause = exec.status();
  out.message = exec.message();
  out.q = c.q;
  // the paddles at the end: the rest poses the robot was built with
  robot::forward_kinematics(m, kin, out.q);
  for (int p = 0; p < 2; ++p) {
    const Vec3 at = kin.world_T_frame[static_cast<std::size_t>(robot->paddle_frame(p))].translation();
    EXPECT_LT((at - s.loop.rest[static_cast<std::size_t>(p)].position).norm(), 1e-5) << "paddle " << p;
  }
  return out;
}
}  // namespace

TEST(SafeFailure, ALostBallBringsThePaddlesToRestWithinTheLimits) {
  // Nothing is reported after the start: impact 1 (planned at 0.3 s) is overdue by
  // ball_lost_after (here 50 ms) at 0.35 s, while the right paddle is on its way back;
  // the paddles then return to rest, within the limits.
  const sim::Scenario s = sim::load_scenario(kScenarios + "case1.yaml");
  runtime::ExecutiveOptions o;
  o.ball_lost_after = 0.05;
  const StopRun r = run_until_stopped(s, std::make_shared<runtime::ReportQueue>(), true, 4.0, nullptr, o);
  EXPECT_EQ(r.cause, runtime::ExecutiveStatus::kBallLost);
  EXPECT_THAT(r.message, HasSubstr("ball lost: impact 1 ("));
  EXPECT_THAT(r.message, HasSubstr("planned at t = 0.3 s"));
  EXPECT_NEAR(r.failed_at, 0.35, 2e-3);
  EXPECT_EQ(r.last, runtime::ExecutiveStatus::kStopped);
  EXPECT_GT(r.stopping_ticks, 10);
  EXPECT_TRUE(r.within_limits);
  EXPECT_GT(r.away_at_failure, 0.02);  // the paddles were away from rest: the return is real
}

TEST(SafeFailure, ASilentCameraBringsThePaddlesToRest) {
  // A camera pipeline that receives no frame at all: silent after 0.25 s.
  const sim::Scenario s = sim::load_scenario(kScenarios + "case1.yaml");
  const StopRun r = run_until_stopped(s, std::make_shared<runtime::CameraPipeline>(runtime::CameraPipelineOptions()),
                                      true, 3.0);
  EXPECT_EQ(r.cause, runtime::ExecutiveStatus::kSourceSilent);
  EXPECT_THAT(r.message, HasSubstr("the ball source fell silent"));
  EXPECT_NEAR(r.failed_at, 0.251, 2e-3);
  EXPECT_EQ(r.last, runtime::ExecutiveStatus::kStopped);
  EXPECT_TRUE(r.within_limits);
  EXPECT_GT(r.away_at_failure, 0.02);  // the paddles were away from rest: the return is real
}

TEST(SafeFailure, AFailedPlanBringsThePaddlesToRest) {
  // After impact 1 the ball is reported 30 m/s straight down: no throw reaches the next
  // target, the plan fails, and the paddles return to rest.
  const sim::Scenario s = sim::load_scenario(kScenarios + "case1.yaml");
  auto queue = std::make_shared<runtime::ReportQueue>();
  bool sent = false;
  const StopRun r = run_until_stopped(s, queue, true, 3.0, [&](double t) {
    if (sent || t < 0.301) return;
    runtime::BallReport rep;
    rep.impact = 1;
    rep.t_impact = rep.t_state = 0.3;
    rep.t_deliver = t;
    rep.state = ball::BallState(Vec3(0.0, 0.0, -0.1), Vec3(0.0, 0.0, -30.0), Vec3::Zero());
    sent = queue->push(rep);
  });
  EXPECT_EQ(r.cause, runtime::ExecutiveStatus::kPlanningFailed);
  EXPECT_THAT(r.message, HasSubstr("ball state after impact 1"));
  EXPECT_EQ(r.last, runtime::ExecutiveStatus::kStopped);
  EXPECT_TRUE(r.within_limits);
  EXPECT_GT(r.away_at_failure, 0.02);  // the paddles were away from rest: the return is real
}

TEST(SafeFailure, AStalledPlannerIsCaughtByTheWatchdog) {
  // service() is never called after the start: tick's own watchdog fires after 0.25 s.
  const sim::Scenario s = sim::load_scenario(kScenarios + "case1.yaml");
  const StopRun r = run_until_stopped(s, std::make_shared<runtime::ReportQueue>(), false, 3.0);
  EXPECT_EQ(r.cause, runtime::ExecutiveStatus::kPlannerStalled);
  EXPECT_THAT(r.message, HasSubstr("the planner stalled: no service() call for"));
  EXPECT_NEAR(r.failed_at, 0.251, 2e-3);
  EXPECT_EQ(r.last, runtime::ExecutiveStatus::kStopped);
  EXPECT_TRUE(r.within_limits);
  EXPECT_GT(r.away_at_failure, 0.02);  // the paddles were away from rest: the return is real
}

TEST(Clocks, ACameraClockOffBy30msDrifting100ppmIsEstimatedFromTheArrivals) {
  // Case 1 on the robot with the camera, whose clock runs 30 ms behind the simulator's and
  // 100 ppm fast. Read as the executive's clock, its timestamps are 30 ms wrong, and the
  // loop fails; the offset and drift estimated online from the arrival times (less the
  // nominal 10 ms latency) put it back on the shared clock's figures.
  sim::Scenario s = sim::load_scenario(kScenarios + "case1_camera.yaml");
  sim::set_impacts(s, 20);
  const sim::SimResult shared = sim::run(s);
  ASSERT_EQ(shared.status, sim::SimStatus::kOk) << shared.message;
  s.camera.camera.clock_offset = 0.03;
  s.camera.camera.clock_drift = 1e-4;
  const sim::SimResult naive = sim::run(s);  // timestamps taken as they come
  s.camera.clock = runtime::CameraClockOptions::Mode::kEstimated;
  sim::Simulator simulator = sim::make_simulator(s);
  const sim::SimResult estimated = simulator.run(s.initial);
  ASSERT_EQ(estimated.status, sim::SimStatus::kOk) << estimated.message;
  const auto& camera = dynamic_cast<const sim::CameraSensor&>(simulator.sensor());
  const runtime::ClockEstimate c = camera.pipeline().clock();
  std::printf("RESULT clock offset_ms=%.6f drift_ppm=%.4f frames=%ld mean_error_mm=%.4f max_error_mm=%.4f shared_mean_mm=%.4f "
              "shared_max_mm=%.4f naive_status=%s\n",
              1e3 * c.offset, 1e6 * c.drift, c.frames, 1e3 * estimated.mean_error, 1e3 * estimated.max_error,
              1e3 * shared.mean_error, 1e3 * shared.max_error, sim::to_string(naive.status));
  EXPECT_TRUE(c.fitted);
  EXPECT_EQ(c.mode, runtime::CameraClockOptions::Mode::kEstimated);
  // t_sim = (1 + d) t_cam + o with t_cam = (t_sim - 0.03) / (1 + 1e-4): o = 0.03, d = 1e-4
  EXPECT_NEAR(c.offset, 0.03, 1e-9);
  EXPECT_NEAR(c.drift, 1e-4, 1e-10);
  // The same figures but for the first 0.1 s (min_frames = 20 frames), whose frames wait for
  // the fit: a few per cent.
  EXPECT_NEAR(estimated.mean_error, shared.mean_error, 0.05 * shared.mean_error);
  EXPECT_NEAR(estimated.max_error, shared.max_error, 0.2 * shared.max_error);
  // Configured (a calibration gave the offset and drift): the shared clock's run, but for
  // the rounding of the mapping.
  s.camera.clock = runtime::CameraClockOptions::Mode::kConfigured;
  const sim::SimResult configured = sim::run(s);
  ASSERT_EQ(configured.status, sim::SimStatus::kOk) << configured.message;
  EXPECT_NEAR(configured.mean_error, shared.mean_error, 1e-6);
  EXPECT_TRUE(naive.status != sim::SimStatus::kOk || naive.mean_error > 10 * shared.mean_error)
      << sim::to_string(naive.status) << " " << naive.mean_error;
}
