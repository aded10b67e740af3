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
// YAML (every key optional except ball and schedule; unknown keys are an error; paths
// are relative to the scenario file; rotations as rpy in rad, R = Rz Ry Rx):
//
//   name: case1                       # RESULT line and file names (letters, digits, _ - .)
//   ball:   {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05], spin: [0, 0, 0]}
//   schedule:
//     intervals: [0.3, 0.5, 0.5]      # s: first flight, then flight after impact j
//     repeat: 200                     # optional: repeat the last interval up to this many impacts
//     rule: previous_impact           # or explicit (then targets: [[x, y, z], ...])
//     first_target: [0, 0, 0]
//     timing: consistent              # or paper (docs/model.md section 7, case 3)
//   rest:                             # paddle rest poses, world frame
//     right: {position: [0, 0, -0.1], rpy: [0, 0, 0]}
//     left:  {position: [0.7, 0, -0.1]}
//   planner:                          # the planner's model
//     ball: {mass: 2.7e-3, radius: 0.02, air_density: 1.225, drag_coefficient: 0.45,
//            magnus_coefficient: 1.0, inertia_ratio: 0.6667}
//     rebound: {k_p: 1.9e-3, restitution: 0.8}     # or {Avv: [[..],[..],[..]], Avw, Awv, Aww}
//     impact: {prediction: least_squares, orientation: spin_target, placement: surface,
//              initial_guess: linear_drag}
//     commit_time: 0.05
//   world:                            # the truth (defaults: the planner's numbers)
//     ball: {drag_coefficient: 0.54}  # keys as planner.ball; or drag_scale / lift_scale
//     rebound: {restitution: 0.72}    # as planner.rebound; or right: {...}, left: {...}
//     paddle_radius: 0.15             # or [right, left]
//     paddle_offset: {right: {position: [0, 0, 0.002], rpy: [0, 0.01, 0]}}
//     paddle_delay: 0.0
//     floor_height: -0.6
//   paddles: robot                    # or kinematic
//   robot:
//     urdf: ../robot/semi_humanoid.urdf             # or parts: [{urdf, prefix, position, rpy}, ...]
//     position: [0, 0, 0]  rpy: [0, 0, 0]           # the URDF root in the world (single urdf)
//     paddles:                                      # an existing frame, or one attached to a link
//       right: {frame: right_paddle}
//       left:  {frame: left_paddle, link: l_hand, position: [0, 0, 0.05], rpy: [0, 0, 0]}
//     gaze: {frame: gaze_frame, axis: [1, 0, 0]}
//     locked_joints: [base_x, base_y, base_yaw]
//     initial_guess: {r_elbow: -1.45, l_elbow: -1.45}
//     paddle_radius: 0.15
//     clik: {gain_position: 500, gain_orientation: 500, velocity_limit_fraction: 1.0,
//            null_space_gain: 2.0, damping: 0.05, respect_velocity_limits: true}
//     interpolation: cubic            # joint motion between ticks: cubic or linear
//     reference_lead: 0.5
//     gaze_on_ball: true
//   sensor: {position_sigma: 0.001, velocity_sigma: 0.02, latency: 0.0, seed: 7}
//   simulator: {dt: 0.001, miss_window: 0.1, time_margin: 1.0, log_every: 5, keep_impacts: 0}
//   envelope: {tracking_error: 0.001, timing_error: 0.005, target_error: 0.01}
//   output: out/case1                 # relative to the working directory; "" = none
#include <array>
#include <memory>
#include <string>

#include <juggler/ball/params.h>
#include <juggler/ball/rebound.h>
#include <juggler/ball/state.h>
#include <juggler/batting/impact_plan.h>
#include <juggler/juggling/loop.h>
#include <juggler/planning/min_accel_segment.h>
#include <juggler/robot/juggling_robot.h>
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
  SimOptions options;
  std::string output_dir;         ///< "" = no files
  /// Throws std::invalid_argument naming the bad field (values, and the initial ball
  /// above the floor; robot files are checked when the simulator is made).
  void validate() const;
};

/// Parses a scenario file. Throws std::runtime_error naming the file and the bad key
/// (or the expected form), std::invalid_argument from the values' validation.
Scenario load_scenario(const std::string& path);
/// The same from YAML text; relative paths resolve against base_dir.
Scenario parse_scenario(const std::string& yaml_text, const std::string& base_dir = ".",
                        const std::string& origin = "<string>");

// ---- assembly -------------------------------------------------------------------------
/// The world of the scenario (its truth).
World make_world(const Scenario& s);
/// The default juggling loop with the planner's model.
std::unique_ptr<juggling::Loop> make_loop(const Scenario& s);
/// The robot of the scenario (robot mode; loads the URDF parts, solves the rest pose).
std::shared_ptr<const robot::JugglingRobot> make_robot(const Scenario& s);
/// The paddle source: kinematic, or the robot (made here unless given).
std::unique_ptr<PaddleSource> make_paddles(const Scenario& s, std::shared_ptr<const robot::JugglingRobot> robot = nullptr);
/// The post-impact state sensor of the scenario.
std::unique_ptr<BallSensor> make_sensor(const Scenario& s);
/// All of the above, assembled.
Simulator make_simulator(const Scenario& s);
/// make_simulator(s).run(s.initial), traces streamed to s.output_dir when set.
SimResult run(const Scenario& s, Recorder* recorder = nullptr);

/// The browser replay's data (sim/replay.h) of a run of `s` recorded by `rec`: the frames,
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
