#pragma once
// Scenarios: everything one run needs, declared as data (and as YAML, so a user defines
// one without recompiling), and assembled into a Simulator:
//
//   sim::Scenario s = sim::load_scenario("examples/scenarios/case1.yaml");   // throws naming file and key
//   sim::Simulator simulator = sim::make_simulator(s);                     // setup: may throw
//   sim::SimResult r = simulator.run(s.initial);
//
// The planner's model (what the impact solver believes: ball, rubber, solver options)
// and the world's truth (ball, rubber per paddle, paddle geometry, floor, delay) are
// separate: the world copies the planner's numbers unless the scenario says otherwise.
//
// YAML: every key, its type, range, unit and meaning are in docs/scenario_keys.md, generated
// from the schema tables of src/config/scenario_schema.cpp (the tables that drive the parser;
// a test fails when the file is stale). Every key is optional except ball and schedule or
// pattern; unknown keys, duplicate keys, a second document, values out of range and text
// with control characters are errors naming the key; paths are relative to the scenario
// file; rotations are rpy in rad, R = Rz Ry Rx. A small one:
//
//   name: case1
//   ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}
//   schedule: {intervals: [0.3, 0.5, 0.5], repeat: 200}
//   paddles: kinematic
//   output: out/case1                 # relative to the working directory; "" = none
#include <array>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <juggler/ball/params.h>
#include <juggler/ball/rebound.h>
#include <juggler/ball/state.h>
#include <juggler/batting/impact_plan.h>
#include <juggler/juggling/interval_choice.h>
#include <juggler/juggling/loop.h>
#include <juggler/planning/min_accel_segment.h>
#include <juggler/robot/feasibility.h>
#include <juggler/robot/juggling_robot.h>
#include <juggler/sim/camera_sensor.h>
#include <juggler/sim/paddles.h>
#include <juggler/sim/result.h>
#include <juggler/sim/sensor.h>
#include <juggler/sim/simulator.h>
#include <juggler/sim/world.h>

namespace juggler::sim {

/// A rubber: the elastic racket (k_p, e), or any constant matrices.
struct ReboundSpec {
  double k_p = 1.9e-3;       ///< kg, tangential impulse gain
  double restitution = 0.8;  ///< normal restitution
  bool matrices = false;     ///< true: use Avv, Avw, Awv, Aww below
  Mat3 Avv = Mat3::Identity(), Avw = Mat3::Zero(), Awv = Mat3::Zero(), Aww = Mat3::Identity();
  /// The reset map for `ball` (throws std::invalid_argument on bad numbers).
  ball::ReboundModel model(const ball::BallParams& ball) const;
};

/// What the planner believes.
struct PlannerModel {
  ball::BallParams ball;
  ReboundSpec rebound;
  batting::ImpactOptions impact;
  planning::SegmentOptions segment;
};

/// The world's truth (see sim/world.h).
struct WorldSpec {
  ball::BallParams ball;
  std::array<ReboundSpec, 2> rebound;
  std::array<double, 2> paddle_radius{{0.15, 0.15}};
  std::array<Eigen::Isometry3d, 2> paddle_offset{{Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()}};
  double paddle_delay = 0.0;
  double floor_height = -0.6;
};

/// The interval choice and the feasibility check (docs/timing.md): the `timing:` and
/// `limits:` keys.
struct TimingSpec {
  /// A `timing:` block or a pattern was given: the loop is a juggling::TimedJuggler.
  bool enabled = false;
  juggling::TimingOptions options;   ///< mode, cost, range, constraints, budget
  /// Preview plans against the robot's limits when the scenario has a robot.
  bool check = true;
  bool check_required = false;       ///< `check: true` given: a robot is required
  robot::FeasibilityOptions preview;
  robot::LimitOverrides limits;      ///< changes to the URDF's limits
};

struct Scenario {
  std::string name = "scenario";  ///< RESULT line and output file names (a plain name)
  ball::BallState initial;
  juggling::JugglerConfig loop;   ///< schedule, rest poses, commit time
  PlannerModel planner;
  WorldSpec world;
  PaddleMode mode = PaddleMode::kRobot;
  robot::JugglingRobotDescription robot;  ///< robot mode
  RobotPaddleOptions robot_paddles;       ///< robot mode: interpolation, lead, gaze
  StateSensorOptions sensor;
  /// Perception (docs/perception.md): `sensor: {kind: camera, ...}` makes a CameraSensor of these
  /// options (its estimator's model is set from the planner's ball by make_sensor).
  bool camera_sensor = false;
  CameraSensorOptions camera;
  SimOptions options;
  TimingSpec timing;              ///< interval choice, feasibility check, limits
  std::string output_dir;         ///< "" = no files
  /// What the parse accepted but doubts (an rpy that looks like degrees), for the user.
  std::vector<std::string> warnings;
  /// Throws std::invalid_argument naming the bad field (values, and the initial ball
  /// above the floor, the rest poses within kMaxRestDistance of the initial ball, an
  /// apex above the floor; robot files are checked when the simulator is made).
  void validate() const;
  /// The paddles' workspace around the ball (m): a rest pose farther from the initial
  /// ball is refused (docs/bad_input.md).
  static constexpr double kMaxRestDistance = 3.0;
};

/// The largest scenario file read (bytes), checked before reading (docs/bad_input.md).
inline constexpr std::size_t kMaxScenarioFileBytes = std::size_t{1} << 20;   // 1 MiB
/// Parses a scenario file (read by juggler::read_input_file, core/file_io.h: a regular
/// file of at most kMaxScenarioFileBytes). Throws std::runtime_error naming the file and
/// the bad key (or the expected form), std::invalid_argument "<file>: <key> = <value>:
/// expected ..." for a number outside its key's range, and from the values' validation.
Scenario load_scenario(const std::string& path);
/// The same from YAML text; relative paths resolve against base_dir.
Scenario parse_scenario(const std::string& yaml_text, const std::string& base_dir = ".",
                        const std::string& origin = "<string>");
/// The key reference (docs/scenario_keys.md, markdown): every key the parser accepts, its
/// type, range, unit and meaning, generated from the schema tables that drive the parser.
std::string scenario_key_reference();
/// A run of `impacts` impacts (long runs, docs/soak.md): a pattern with fewer repeats for
/// longer, a previous-impact schedule repeats its last interval; SimOptions::max_impacts
/// stops the run there. Throws std::invalid_argument "impacts = N: ..." for an explicit
/// target list that is shorter (it is not stretched). impacts <= 0: no change.
void set_impacts(Scenario& s, int impacts);

// ---- assembly -------------------------------------------------------------------------
/// The world of the scenario (its truth).
World make_world(const Scenario& s);
/// The juggling loop with the planner's model: the default loop, or a
/// juggling::TimedJuggler when the scenario has a pattern or a `timing:` block (its
/// feasibility preview on `robot`, made here when null and the scenario has one).
std::unique_ptr<juggling::Loop> make_loop(const Scenario& s, std::shared_ptr<const robot::JugglingRobot> robot = nullptr);
/// The robot of the scenario (robot mode; loads the URDF parts, solves the rest pose).
std::shared_ptr<const robot::JugglingRobot> make_robot(const Scenario& s);
/// The paddle source: kinematic, or the robot (made here unless given).
std::unique_ptr<PaddleSource> make_paddles(const Scenario& s, std::shared_ptr<const robot::JugglingRobot> robot = nullptr);
/// The scenario's sensor: the post-impact state sensor, or the camera sensor.
std::unique_ptr<BallSensor> make_sensor(const Scenario& s);
/// All of the above, assembled.
Simulator make_simulator(const Scenario& s);
/// make_simulator(s).run(s.initial), traces streamed to s.output_dir when set.
SimResult run(const Scenario& s, Recorder* recorder = nullptr);

/// The browser replay's data (replay/replay.h) of a run of `s` recorded by `rec`: the frames,
/// the impacts and, for a one-part robot, its URDF placed in the world. A robot of
/// several URDF parts is not drawn (the page shows the paddles and the ball).
struct ReplayData;
ReplayData make_replay_data(const Scenario& s, const MemoryRecorder& rec);

/// A shipped data file: `relative` (e.g. "scenarios/case1.yaml", "robot/semi_humanoid.urdf")
/// under the first of $JUGGLER_DATA_DIR, <the executable's folder>/../share/juggler, the
/// source tree's examples/ folder (build trees). Throws std::runtime_error listing the
/// places searched when none has it.
std::string data_file(const std::string& relative);

}  // namespace juggler::sim
