// Scenario checks and the assembly of a simulator from a scenario (see
// include/juggler/config/scenario.h).
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "juggler/batting/impact_solver.h"
#include "juggler/core/validate.h"
#include "juggler/juggling/juggler.h"
#include "juggler/juggling/timing.h"
#include "juggler/robot/feasibility.h"
#include "juggler/config/scenario.h"

namespace juggler::sim {

ball::ReboundModel ReboundSpec::model(const ball::BallParams& ball) const {
  if (matrices) return ball::ReboundModel::from_matrices(Avv, Avw, Awv, Aww);
  return ball::elastic_racket(k_p, restitution, ball);
}

void Scenario::validate() const {
  const Validator v("Scenario");
  v.require(is_plain_name(name), "name", "'" + name + "'",
            "a plain name: letters, digits, '_', '-', '.', not starting with '.' (it names the output files)");
  if (!initial.is_finite()) v.fail("ball", "the initial position, velocity and spin must be finite");
  loop.validate();
  planner.ball.validate();
  planner.impact.validate();
  planner.segment.validate();
  world.ball.validate();
  for (const auto& r : {planner.rebound, world.rebound[0], world.rebound[1]}) {
    if (!r.matrices) {
      v.range("rebound.k_p", r.k_p, 0.0, 1.0, "a tangential impulse gain in [0, 1] kg");
      v.range("rebound.restitution", r.restitution, 0.0, 1.0, "a restitution in [0, 1]");
    }
  }
  try {
    (void)planner.rebound.model(planner.ball);
    for (const auto& r : world.rebound) (void)r.model(world.ball);
  } catch (const std::invalid_argument& e) {
    v.fail("rebound", e.what());
  }
  if (mode == PaddleMode::kRobot) {
    robot.validate();
    robot_paddles.validate();
  }
  if (camera_sensor) camera.validate();  // perception (docs/perception.md)
  if (camera.identification.enabled) {  // online identification (docs/identification.md): the racket's (k_p, e)
    if (!camera_sensor) v.fail("sensor.identification", "needs the camera sensor (sensor: {kind: camera})");
    if (planner.rebound.matrices)
      v.fail("sensor.identification", "identifies the elastic racket's (k_p, e): planner.rebound must be {k_p, restitution}");
  }
  else sensor.validate();
  options.validate();
  // The interval choice and the feasibility check (docs/timing.md).
  if (timing.enabled) {
    timing.options.validate();
    timing.preview.validate();
    timing.limits.validate();
    const Validator t("Scenario.timing");
    const bool chosen = timing.options.mode == juggling::IntervalMode::kChosen;
    if (chosen && loop.schedule.timing == juggling::TimingMode::kPaper)
      t.fail("mode", "chosen", "fixed with the paper's timing (a chosen interval is the flight that follows)");
    if (const auto& p = loop.schedule.pattern; p && !chosen)
      for (std::size_t i = 0; i < p->throws.size(); ++i)
        if (!p->throws[i].fixed())
          t.fail("mode", "fixed", ("chosen: pattern.throws[" + std::to_string(i) +
                                   "] has a ranged or free interval or an apex height").c_str());
    if (timing.check_required && robot.parts.empty())
      t.fail("check", "true", "a robot (the robot: block) to preview the plans on");
  }
  if (loop.schedule.impacts() == juggling::kUntilStopped && options.max_impacts == 0)
    Validator("Scenario.simulator").fail("max_impacts", 0, "a count > 0 for a pattern repeated until stopped");
  // The world: its geometry, and that the ball starts above the floor.
  (void)make_world(*this);
  if (!(world.floor_height + world.ball.radius < initial.p.z())) {
    const std::string expected = "a floor below the initial ball (its centre is at z = " +
                                 std::to_string(initial.p.z()) + " m, radius " + std::to_string(world.ball.radius) +
                                 " m)";
    Validator("Scenario.world").fail("floor_height", world.floor_height, expected.c_str());
  }
  // Bounds relative to the ball (docs/bad_input.md): the rest poses lie in the paddles'
  // workspace around the ball, kinematic paddles included (a robot's reach is checked
  // when its rest pose is solved); an apex height is above the floor.
  for (std::size_t k = 0; k < 2; ++k) {
    const double d = (loop.rest[k].position - initial.p).norm();
    if (!(d <= kMaxRestDistance)) {
      std::ostringstream what;
      what << "is " << d << " m from the initial ball: expected a rest within " << kMaxRestDistance
           << " m of it (the paddles' workspace, docs/bad_input.md)";
      Validator("Scenario.rest").fail(k == 0 ? "right.position" : "left.position", what.str());
    }
  }
  if (const auto& p = loop.schedule.pattern)
    for (std::size_t i = 0; i < p->throws.size(); ++i)
      if (std::isfinite(p->throws[i].apex) && !(p->throws[i].apex > world.floor_height + world.ball.radius)) {
        const std::string field = "pattern.throws[" + std::to_string(i) + "].apex";
        const std::string expected = "a height above the floor (world.floor_height + the ball radius = " +
                                     std::to_string(world.floor_height + world.ball.radius) + " m)";
        Validator("Scenario").fail(field.c_str(), p->throws[i].apex, expected.c_str());
      }
}

World make_world(const Scenario& s) {
  World w;
  w.flight = make_true_flight(s.world.ball);
  w.rebound = make_true_rebound(s.world.rebound[0].model(s.world.ball), s.world.rebound[1].model(s.world.ball));
  w.ball_radius = s.world.ball.radius;
  w.paddle_radius = s.world.paddle_radius;
  w.paddle_offset = s.world.paddle_offset;
  w.paddle_delay = s.world.paddle_delay;
  w.floor_height = s.world.floor_height;
  w.validate();
  return w;
}

std::unique_ptr<juggling::Loop> make_loop(const Scenario& s, std::shared_ptr<const robot::JugglingRobot> robot) {
  const PlannerModel& p = s.planner;
  batting::ImpactSolver<> solver(ball::make_flight_model(p.ball), p.rebound.model(p.ball), p.ball, p.impact);
  juggling::MinAccelPlanner planner;
  planner.options = p.segment;
  if (!s.timing.enabled) return std::make_unique<juggling::Juggler>(s.loop, std::move(solver), planner);
  // Patterns and the interval choice (docs/timing.md): the preview runs on the robot.
  std::shared_ptr<juggling::MotionCheck> check;
  if (s.timing.check && !s.robot.parts.empty()) {
    if (!robot) robot = make_robot(s);
    try {
      check = std::make_shared<robot::FeasibilityPreview>(robot, s.timing.limits.apply(*robot->model()),
                                                          s.timing.preview);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("scenario '" + s.name + "', limits: " + e.what());
    }
  }
  return std::make_unique<juggling::TimedJuggler>(s.loop, std::move(solver), planner,
                                                  juggling::PatternPaddles{s.loop.schedule.pattern},
                                                  juggling::IntervalTiming(s.timing.options, std::move(check)));
}

std::shared_ptr<const robot::JugglingRobot> make_robot(const Scenario& s) {
  std::array<robot::PoseTarget, 2> rest;
  for (int k = 0; k < 2; ++k) {
    rest[static_cast<std::size_t>(k)].world_p = s.loop.rest[static_cast<std::size_t>(k)].position;
    rest[static_cast<std::size_t>(k)].world_q = Quat(s.loop.rest[static_cast<std::size_t>(k)].rotation).normalized();
  }
  try {
    return std::make_shared<const robot::JugglingRobot>(s.robot, rest);
  } catch (const std::exception& e) {
    throw std::runtime_error("scenario '" + s.name + "', robot: " + e.what());
  }
}

std::unique_ptr<PaddleSource> make_paddles(const Scenario& s, std::shared_ptr<const robot::JugglingRobot> robot) {
  if (s.mode == PaddleMode::kKinematic) return std::make_unique<KinematicPaddles>();
  if (!robot) robot = make_robot(s);
  return std::make_unique<RobotPaddles>(std::move(robot), s.robot_paddles);
}

void set_impacts(Scenario& s, int impacts) {
  if (impacts <= 0) return;
  juggling::Schedule& sch = s.loop.schedule;
  if (sch.pattern) {
    if (sch.pattern->impacts != juggling::kUntilStopped && sch.pattern->impact_count() < impacts) {
      juggling::Pattern longer = *sch.pattern;
      longer.impacts = impacts;
      sch.pattern = std::make_shared<const juggling::Pattern>(longer);
    }
  } else if (static_cast<int>(sch.intervals.size()) < impacts) {
    if (sch.rule != juggling::TargetRule::kPreviousImpact || sch.intervals.empty())
      throw std::invalid_argument("impacts = " + std::to_string(impacts) + ": the scenario's schedule has " +
                                  std::to_string(sch.intervals.size()) +
                                  " impacts and explicit targets (only a pattern or a previous-impact schedule is "
                                  "stretched)");
    sch.intervals.resize(static_cast<std::size_t>(impacts), sch.intervals.back());
  }
  s.options.max_impacts = impacts;
}

std::unique_ptr<BallSensor> make_sensor(const Scenario& s) {
  if (s.camera_sensor) {  // perception (docs/perception.md): the estimator believes the planner's ball
    CameraSensorOptions o = s.camera;
    o.estimator.model = ball::make_flight_model(s.planner.ball);
    // the identification's nominal model: the planner's ball and racket (docs/identification.md)
    o.planner_ball = s.planner.ball;
    o.planner_k_p = s.planner.rebound.k_p;
    o.planner_restitution = s.planner.rebound.restitution;
    return std::make_unique<CameraSensor>(o);
  }
  return std::make_unique<StateSensor>(s.sensor);
}

Simulator make_simulator(const Scenario& s) {
  s.validate();
  // One robot for the paddles and the loop's feasibility preview.
  std::shared_ptr<const robot::JugglingRobot> robot;
  if (s.mode == PaddleMode::kRobot || (s.timing.enabled && s.timing.check && !s.robot.parts.empty()))
    robot = make_robot(s);
  return Simulator(make_world(s), make_loop(s, robot), make_paddles(s, robot), make_sensor(s), s.options);
}

SimResult run(const Scenario& s, Recorder* recorder) {
  Simulator simulator = make_simulator(s);
  return simulator.run(s.initial, recorder, s.name);
}

std::string data_file(const std::string& relative) {
  namespace fs = std::filesystem;
  std::vector<fs::path> places;
  if (const char* env = std::getenv("JUGGLER_DATA_DIR")) places.emplace_back(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) places.push_back(exe.parent_path().parent_path() / "share" / "juggler");
#ifdef JUGGLER_SOURCE_EXAMPLES_DIR
  places.emplace_back(JUGGLER_SOURCE_EXAMPLES_DIR);
#endif
  std::string searched;
  for (const auto& p : places) {
    const fs::path f = p / relative;
    if (fs::is_regular_file(f, ec)) return f.lexically_normal().string();
    searched += (searched.empty() ? "" : ", ") + p.string();
  }
  throw std::runtime_error("juggler data file '" + relative + "' not found (searched " + searched +
                           "; set JUGGLER_DATA_DIR to the folder that holds scenarios/ and robot/)");
}

}  // namespace juggler::sim
