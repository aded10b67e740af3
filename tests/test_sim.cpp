// The closed-loop simulator's mechanics: contact by geometry, the reset map with the
// actual paddle velocity, the sensor's noise and latency, drops, bad input, the
// recorders, honest outcomes, and a user's own flight model and rubber through the whole
// loop (as the planner's model, templated, and as the world's, through its interface).
// The case-study bounds are in test_case_studies.cpp, the YAML loader in test_scenario.cpp.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include <juggler/juggling/juggler.h>
#include <juggler/sim/recorder.h>
#include <juggler/config/scenario.h>
#include <juggler/sim/simulator.h>

using namespace juggler;
using ::testing::HasSubstr;

namespace {
const std::string kScenarios = std::string(JUGGLER_SOURCE_DIR) + "/examples/scenarios/";

sim::Scenario kinematic(const char* file = "case1.yaml") {
  sim::Scenario s = sim::load_scenario(kScenarios + file);
  s.mode = sim::PaddleMode::kKinematic;
  return s;
}
}  // namespace

TEST(Simulator, KinematicContactIsThePlannedOne) {
  // Kinematic paddles: the geometric contact happens at the planned time and point, and
  // the reset map with the paddle's actual surface velocity gives the planned v+.
  const sim::Scenario s = kinematic();
  sim::MemoryRecorder rec;
  sim::Simulator simulator = sim::make_simulator(s);
  const sim::SimResult r = simulator.run(s.initial, &rec);
  ASSERT_EQ(r.status, sim::SimStatus::kOk) << r.message;
  ASSERT_EQ(r.impact_count, 10);
  ASSERT_EQ(r.impacts.size(), 10u);
  juggling::Juggler j = juggling::make_default_juggler(s.loop);
  j.start(0.0, s.initial);
  const auto& plan = j.record(1)->plan;
  const auto& i1 = r.impacts[0];
  EXPECT_NEAR(i1.time, 0.3, 1e-10);
  EXPECT_LT((i1.point - plan.p_imp).norm(), 1e-10);
  EXPECT_LT((i1.v_plus - plan.v_plus).norm(), 1e-9);
  EXPECT_NEAR(i1.paddle_speed, plan.world_v_paddle.norm(), 1e-9);
  EXPECT_LT(i1.contact_offset, 1e-9);                 // the ball touches the disk centre
  for (const auto& i : r.impacts) {
    EXPECT_EQ(i.paddle, i.planned_paddle);
    EXPECT_LT(i.plan_error, 1e-9) << "impact " << i.index;
    EXPECT_NEAR(i.time, i.planned_time, 1e-9);
  }
  EXPECT_EQ(r.ignored_crossings, 0);
  EXPECT_EQ(r.counts.total(), 0);
  EXPECT_GT(rec.rows().size(), 900u);                 // 4.8 s logged every 5 ms
  EXPECT_EQ(rec.impacts().size(), 10u);
  EXPECT_EQ(sim::result_line("case1", r).rfind("RESULT case1 impacts=10 mean_error_mm=0.0000 max_error_mm=0.0000 "
                                               "drops=0 status=ok tracking_steps=0 limited_steps=0 timing_impacts=0 "
                                               "wrong_paddle=0 target_impacts=0 degraded_plans=0",
                                               0),
            0u);
}

TEST(Simulator, FloorAboveTheImpactIsADrop) {
  sim::Scenario s = kinematic();
  s.world.floor_height = 0.0;  // impact 1 is at z = -0.015: the ball reaches the floor first
  const sim::SimResult r = sim::run(s);
  EXPECT_EQ(r.status, sim::SimStatus::kDropped);
  EXPECT_EQ(r.drop, sim::DropReason::kFloor);
  EXPECT_EQ(r.drops, 1);
  EXPECT_TRUE(r.impacts.empty());
  EXPECT_THAT(r.message, HasSubstr("floor"));
  EXPECT_LT(r.sim_time, 0.3);
}

TEST(Simulator, AWildSensorMakesTheBallMiss) {
  // A sensor whose velocity is off by ~1 m/s: the plan intercepts a flight that does not
  // happen, so the paddle is not where the ball comes down.
  sim::Scenario s = kinematic();
  s.sensor.velocity_sigma = 1.0;
  s.sensor.seed = 3;
  const sim::SimResult r = sim::run(s);
  EXPECT_FALSE(r.completed());
  EXPECT_EQ(r.drops + (r.status == sim::SimStatus::kPlanningFailed ? 1 : 0), 1) << r.message;
  EXPECT_LT(r.impact_count, 10);
  EXPECT_FALSE(r.message.empty());
}

TEST(Simulator, SeededSensorNoiseIsReproducible) {
  sim::Scenario s = kinematic();
  s.sensor.position_sigma = 1e-3;
  s.sensor.velocity_sigma = 0.02;
  s.options.envelope.target_error = 0.1;
  sim::Simulator a = sim::make_simulator(s);
  const sim::SimResult r1 = a.run(s.initial), r2 = a.run(s.initial);
  ASSERT_TRUE(r1.completed()) << r1.message;
  ASSERT_EQ(r1.impacts.size(), r2.impacts.size());
  for (std::size_t i = 0; i < r1.impacts.size(); ++i) EXPECT_EQ(r1.impacts[i].point, r2.impacts[i].point);
  s.sensor.seed = 2;
  const sim::SimResult r3 = sim::run(s);
  ASSERT_GE(r3.impacts.size(), 2u);
  EXPECT_NE(r1.impacts[1].point, r3.impacts[1].point);
  // Noise makes errors, but far below a drop: millimetres to centimetres.
  EXPECT_GT(r1.mean_error, 1e-5);
  EXPECT_LT(r1.max_error, 0.1);
}

TEST(Simulator, SensorLatencyStillJuggles) {
  sim::Scenario s = kinematic();
  s.sensor.latency = 0.02;
  const sim::SimResult r = sim::run(s);
  ASSERT_EQ(r.status, sim::SimStatus::kOk) << r.message;
  EXPECT_EQ(r.impact_count, 10);
  EXPECT_LT(r.mean_error, 1e-6);  // the state is time-stamped: a stale state loses nothing
}

TEST(Simulator, BadInputIsReported) {
  sim::Scenario s = kinematic();
  sim::Simulator simulator = sim::make_simulator(s);
  ball::BallState bad = s.initial;
  bad.p.z() = std::numeric_limits<double>::infinity();
  const sim::SimResult r = simulator.run(bad);
  EXPECT_EQ(r.status, sim::SimStatus::kInvalidInput);
  EXPECT_THAT(r.message, HasSubstr("not finite"));

  auto expect_message = [&](const auto& make, const char* field) {
    try {
      make();
      ADD_FAILURE() << "expected std::invalid_argument for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(field));
    }
  };
  sim::SimOptions o = s.options;
  o.dt = 0.5;
  expect_message([&] { sim::Simulator x(sim::make_world(s), sim::make_loop(s), sim::make_paddles(s), sim::make_sensor(s), o); },
                 "SimOptions.dt = 0.5");
  sim::StateSensorOptions so;
  so.position_sigma = -1;
  expect_message([&] { sim::StateSensor x(so); }, "StateSensorOptions.position_sigma = -1");
  sim::World w = sim::make_world(s);
  w.paddle_radius[1] = std::numeric_limits<double>::quiet_NaN();
  expect_message([&] { sim::Simulator x(w, sim::make_loop(s), sim::make_paddles(s), sim::make_sensor(s), s.options); },
                 "World.paddle_radius[left]");
  w = sim::make_world(s);
  w.flight = nullptr;
  expect_message([&] { sim::Simulator x(w, sim::make_loop(s), sim::make_paddles(s), sim::make_sensor(s), s.options); },
                 "World.flight");
  expect_message([&] { sim::Simulator x(sim::make_world(s), nullptr, sim::make_paddles(s), sim::make_sensor(s), s.options); },
                 "no juggling loop");
  EXPECT_STREQ(sim::to_string(sim::SimStatus::kDropped), "dropped");
}

namespace {
/// A recorder whose row() (or end()) fails as a full disk would.
class FailingRecorder final : public sim::Recorder {
 public:
  explicit FailingRecorder(bool at_end) : at_end_(at_end) {}
  void row(const sim::TraceRow&) override {
    if (!at_end_) throw std::runtime_error("disk full");
  }
  void end(const sim::SimResult&) override {
    if (at_end_) throw std::runtime_error("cannot close the file");
  }

 private:
  bool at_end_;
};

/// Kinematic paddles that fail the way an allocation would, at t >= 0.1 s.
class ThrowingPaddles final : public sim::PaddleSource {
 public:
  void reset(const runtime::Executive& exec, double t0, double delay) override { inner_.reset(exec, t0, delay); }
  void apply(const runtime::JointCommand& command, double t0, double dt) override {
    if (t0 >= 0.1) throw std::length_error("trace too long");
    inner_.apply(command, t0, dt);
  }
  void pose(int k, double t, Vec3& p, Mat3& R) const override { inner_.pose(k, t, p, R); }
  void twist(int k, double t, Vec3& v, Vec3& w) const override { inner_.twist(k, t, v, w); }
  const char* name() const override { return "kinematic"; }

 private:
  sim::KinematicPaddles inner_;
};
}  // namespace

TEST(Simulator, AnExceptionIsAnInternalErrorOrAnOutputFailureWithItsMessage) {
  // Neither is a planning failure (docs/architecture.md, "Statuses"): a recorder's error
  // is kOutputFailed, any other exception kInternalError, each with the exception's text.
  sim::Scenario s = kinematic();
  sim::Simulator simulator = sim::make_simulator(s);
  FailingRecorder rows(false);
  const sim::SimResult r = simulator.run(s.initial, &rows);
  EXPECT_EQ(r.status, sim::SimStatus::kOutputFailed);
  EXPECT_THAT(r.message, HasSubstr("output failed: disk full"));
  EXPECT_STREQ(sim::to_string(r.status), "output_failed");
  FailingRecorder end(true);
  const sim::SimResult e = simulator.run(s.initial, &end);  // a completed run whose output failed at the end
  EXPECT_EQ(e.impact_count, 10);
  EXPECT_EQ(e.status, sim::SimStatus::kOutputFailed);
  EXPECT_THAT(e.message, HasSubstr("output failed: cannot close the file"));
  sim::Simulator throwing(sim::make_world(s), sim::make_loop(s), std::make_unique<ThrowingPaddles>(), sim::make_sensor(s),
                          s.options);
  const sim::SimResult i = throwing.run(s.initial);
  EXPECT_EQ(i.status, sim::SimStatus::kInternalError);
  EXPECT_THAT(i.message, HasSubstr("internal error: trace too long"));
  EXPECT_TRUE(sim::is_failure(i.status) && sim::is_failure(r.status));
}

TEST(Recorder, MemoryIsBoundedAndEvenlyThinned) {
  sim::MemoryRecorder rec(100);
  rec.begin({});
  sim::TraceRow row;
  for (int i = 0; i < 1000; ++i) {
    row.t = i;
    rec.row(row);
  }
  EXPECT_LE(rec.rows().size(), 100u);
  EXPECT_GE(rec.rows().size(), 50u);
  const long stride = rec.stride();
  EXPECT_EQ(stride, 16);  // 1000 rows into 100: the stride doubled until 1000 / stride <= 100
  for (std::size_t k = 0; k < rec.rows().size(); ++k) EXPECT_EQ(rec.rows()[k].t, static_cast<double>(k * stride));
}

TEST(Recorder, CsvNamesStayInTheirFolder) {
  const std::string dir = std::string(JUGGLER_BINARY_DIR) + "/test_sim_csv";
  EXPECT_THROW(sim::CsvRecorder(dir, "../../x"), std::invalid_argument);
  EXPECT_THROW(sim::CsvRecorder(dir, ".hidden"), std::invalid_argument);
  EXPECT_THROW(sim::CsvRecorder(dir, "a/b"), std::invalid_argument);
  EXPECT_THROW(sim::CsvRecorder(dir, ""), std::invalid_argument);
  EXPECT_NO_THROW(sim::CsvRecorder(dir, "case1-noise_2.v1"));
}

TEST(Recorder, CsvFilesGetTheirFinalNamesOnlyWhenComplete) {
  // docs/bad_input.md, "Outputs": a run's files are written under temporary names and
  // renamed at end(); an earlier run's files keep their bytes until then.
  const std::string dir = std::string(JUGGLER_BINARY_DIR) + "/test_sim_csv_final";
  std::filesystem::remove_all(dir);
  sim::RunInfo robot;
  robot.joint_names = {"a,b", "c"};
  sim::TraceRow row;
  row.q = Eigen::Vector2d(1.0, 2.0);
  const sim::SimResult result;
  {
    sim::CsvRecorder first(dir, "r");
    first.begin(robot);
    first.row(row);
    first.end(result);
  }
  const sim::OutputFiles f = sim::output_files(dir, "r");
  const auto text = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string first_ball = text(f.ball);
  EXPECT_EQ(text(f.joints), "t,\"a,b\",c\n0,1.000000000e+00,2.000000000e+00\n");  // RFC 4180 header
  {
    sim::CsvRecorder second(dir, "r");
    second.begin({});  // a kinematic run: no joints
    row.t = 0.25;
    for (int i = 0; i < 5000; ++i) second.row(row);
    EXPECT_EQ(text(f.ball), first_ball);  // mid-run: the previous file, whole
    EXPECT_TRUE(std::filesystem::exists(f.joints));
  }  // destroyed before end(): the temporary files go, the previous files stay
  EXPECT_EQ(text(f.ball), first_ball);
  int entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 5);  // ball, paddles, joints, impacts, summary: no temporary left
  {
    sim::CsvRecorder third(dir, "r");
    third.begin({});
    third.row(row);
    third.end(result);
  }
  EXPECT_EQ(text(f.ball).substr(0, 22), "t,x,y,z,vx,vy,vz\n0.25,");  // times: shortest round trip
  EXPECT_FALSE(std::filesystem::exists(f.joints));  // the stale joints file of the robot run
}

namespace {
// A user's ball: drag that grows with speed, k_d(v) = k0 (1 + |v| / 10) (generic over the
// scalar, so flights and Jacobians run on Jets).
struct SpeedDrag {
  double k0;
  template <typename V, typename W>
  auto operator()(const V& v, const W&) const {
    using std::sqrt;
    return k0 * (1.0 + sqrt(v.squaredNorm() + 1e-12) / 10.0);
  }
};
struct NoLift {
  template <typename V, typename W>
  auto operator()(const V&, const W&) const {
    return typename V::Scalar(0.0);
  }
};
// A user's rubber: a frictionless paddle with restitution e (a mirror), as its own type
// with the interface the impact solver and the world ask for.
template <typename S>
struct MirrorT {
  double e = 0.8;
  ball::PostImpactT<S> apply(const Mat3T<S>& R, const Vec3T<S>& v_c, const Vec3T<S>& v_minus,
                             const Vec3T<S>& w_minus) const {
    const Vec3T<S> n = R.col(2);
    const Vec3T<S> u = v_minus - v_c;
    ball::PostImpactT<S> out;
    out.v = v_minus - (S(1.0 + e) * n.dot(u)) * n;
    out.w = w_minus;
    return out;
  }
  /// The paddle velocity (along n; minimum norm) that sends v- to v+ (least squares).
  Vec3T<S> paddle_velocity(const Mat3T<S>& R, const Vec3T<S>& v_minus, const Vec3T<S>& v_plus,
                           const Vec3T<S>&) const {
    const Vec3T<S> n = R.col(2);
    // v+ . n = v- . n - (1 + e)(v- . n - s): s = (v+ . n - v- . n) / (1 + e) + v- . n
    const S s = (v_plus.dot(n) - v_minus.dot(n)) / S(1.0 + e) + v_minus.dot(n);
    return s * n;
  }
  template <typename T>
  MirrorT<T> cast() const {
    return MirrorT<T>{e};
  }
  // The structure the impact solver's fast paths use (probed by the solver at setup).
  bool mirror_law() const { return true; }
  bool symmetric_about_normal() const { return true; }
};
using Mirror = MirrorT<double>;

// The same rubber without the declarations: the solver takes its general paths.
template <typename S>
struct UndeclaredMirrorT {
  MirrorT<S> m;
  ball::PostImpactT<S> apply(const Mat3T<S>& R, const Vec3T<S>& v_c, const Vec3T<S>& v_minus,
                             const Vec3T<S>& w_minus) const {
    return m.apply(R, v_c, v_minus, w_minus);
  }
  Vec3T<S> paddle_velocity(const Mat3T<S>& R, const Vec3T<S>& v_minus, const Vec3T<S>& v_plus,
                           const Vec3T<S>& w_minus) const {
    return m.paddle_velocity(R, v_minus, v_plus, w_minus);
  }
  template <typename T>
  UndeclaredMirrorT<T> cast() const {
    return UndeclaredMirrorT<T>{MirrorT<T>{m.e}};
  }
};

// A rubber that claims the mirror law but spins the ball up on a normal impact.
template <typename S>
struct FalseMirrorT : UndeclaredMirrorT<S> {
  ball::PostImpactT<S> apply(const Mat3T<S>& R, const Vec3T<S>& v_c, const Vec3T<S>& v_minus,
                             const Vec3T<S>& w_minus) const {
    ball::PostImpactT<S> out = this->m.apply(R, v_c, v_minus, w_minus);
    out.w += Vec3T<S>(S(1.0), S(0.0), S(0.0));
    return out;
  }
  template <typename T>
  FalseMirrorT<T> cast() const {
    return FalseMirrorT<T>{{MirrorT<T>{this->m.e}}};
  }
  bool mirror_law() const { return true; }
};
}  // namespace

TEST(Simulator, AUsersRubberKeepsTheFastPathsItDeclares) {
  const ball::BallParams b;
  const auto model = ball::make_flight_model(SpeedDrag{b.kd()}, NoLift{});
  using Model = std::decay_t<decltype(model)>;
  batting::ImpactSolver<Model, Mirror> declared(model, Mirror{0.75}, b);
  batting::ImpactSolver<Model, UndeclaredMirrorT<double>> general(model, UndeclaredMirrorT<double>{Mirror{0.75}}, b);
  EXPECT_TRUE(declared.mirror_law());
  EXPECT_FALSE(general.mirror_law());
  // The fast paths give the general paths' plan: the closed-form mirror normal and one
  // spin pass instead of the orientation solve and the coarse passes.
  const sim::Scenario s = kinematic();
  const juggling::Schedule& sch = s.loop.schedule;
  const Vec3 target = sch.target(1, s.initial.p);
  batting::ImpactPlan fast, slow;
  ASSERT_EQ(declared.solve(s.initial, sch.dt_in(1), sch.dt_out(1), target, fast), batting::ImpactStatus::kOk);
  ASSERT_EQ(general.solve(s.initial, sch.dt_in(1), sch.dt_out(1), target, slow), batting::ImpactStatus::kOk);
  EXPECT_LT((fast.normal - slow.normal).norm(), 1e-8);
  EXPECT_LT((fast.world_v_paddle - slow.world_v_paddle).norm(), 1e-8);
  EXPECT_LT((fast.v_plus - slow.v_plus).norm(), 1e-9);
  EXPECT_LE(fast.spin_iterations, slow.spin_iterations);
  // A false declaration is refused at setup, naming it.
  try {
    batting::ImpactSolver<Model, FalseMirrorT<double>> liar(model, FalseMirrorT<double>{{Mirror{0.75}}}, b);
    ADD_FAILURE() << "a false mirror_law() declaration was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mirror_law()"), std::string::npos) << e.what();
  }
}

TEST(Simulator, AUsersBallAndRubberGoThroughTheWholeLoop) {
  const ball::BallParams b;
  const auto model = ball::make_flight_model(SpeedDrag{b.kd()}, NoLift{});
  const Mirror rubber{0.75};
  sim::Scenario s = kinematic();
  // The planner plans with the user's types (templated)...
  batting::ImpactSolver<std::decay_t<decltype(model)>, Mirror> solver(model, rubber, b);
  auto loop = std::make_unique<juggling::BasicJuggler<decltype(solver)>>(s.loop, solver);
  // ...and the world flies and bounces the ball with the same types (through its interface).
  sim::World world = sim::make_world(s);
  world.flight = sim::make_true_flight(model);
  world.rebound = sim::make_true_rebound(rubber);
  sim::Simulator simulator(world, std::move(loop), sim::make_paddles(s), sim::make_sensor(s), s.options);
  const sim::SimResult r = simulator.run(s.initial);
  ASSERT_EQ(r.status, sim::SimStatus::kOk) << r.message;
  EXPECT_EQ(r.impact_count, 10);
  EXPECT_LT(r.max_error, 1e-8);  // matched models, kinematic paddles: only the numerics
  // The same world with the default ball and rubber in the planner: a model mismatch.
  sim::Simulator mismatched(world, sim::make_loop(s), sim::make_paddles(s), sim::make_sensor(s), s.options);
  const sim::SimResult m = mismatched.run(s.initial);
  EXPECT_GT(m.impact_count > 0 ? m.errors.front() : 1.0, 1e-3) << m.message;  // the first throw already misses
}
