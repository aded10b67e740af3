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
// YAML (every key optional except ball and schedule or pattern; unknown keys are an
// error; paths are relative to the scenario file; rotations as rpy in rad, R = Rz Ry Rx):
//
//   name: case1                       # RESULT line and file names (letters, digits, _ - .)
//   ball:   {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05], spin: [0, 0, 0]}
//   schedule:
//     intervals: [0.3, 0.5, 0.5]      # s: first flight, then flight after impact j
//     repeat: 200                     # optional: repeat the last interval up to this many impacts
//     rule: previous_impact           # or explicit (then targets: [[x, y, z], ...])
//     first_target: [0, 0, 0]
//     timing: consistent              # or paper (docs/model.md section 7, case 3)
//   pattern:                          # instead of schedule (docs/timing.md)
//     name: shower
//     first_interval: 0.3             # s: initial state to impact 1
//     first_target: [0, 0, 0]         # target of a first throw without one
//     impacts: 100                    # or until_stopped (needs simulator.max_impacts); 0: one pass
//     cycle: 2                        # the last 2 throws repeat (default: all)
//     throws:                         # impact j does throws[j-1]
//       - {hand: left, apex: 0.15, interval: free}            # hand: right, left or any
//       - {hand: right, target: [0.7, 0, 0], interval: [0.3, 0.8]}
//       - {hand: any, interval: 0.5}                         # fixed; or {min, max, desired}
//   timing:                           # the interval choice and the feasibility check (docs/timing.md)
//     mode: chosen                    # or fixed (the schedule's intervals, checked)
//     cost: tempo                     # paddle_acceleration, joint_speed, position_margin, tempo, weighted
//     weights: {acceleration: 0, joint_speed: 1, position_margin: 0, tempo: 0.1}
//     range: [0.3, 0.8]               # s: free intervals (and a plain schedule's when chosen)
//     tempo_scale: 0.05  acceleration_scale: 10
//     speed_fraction: 0.9  acceleration_fraction: 1.0  position_margin: 0.0
//     max_evaluations: 16  scan: 5  tolerance: 0.001  lookahead: true  paddle_samples: 4
//     check: true                     # preview plans against the robot's limits (with a robot)
//     on_infeasible: report           # or refuse (ends the run before execution)
//     preview: {samples: 4, iterations: 1, anchor_iterations: 30, reach_tolerance: 0.02, damping: 0.001}
//   limits:                           # the limits the choice and the check respect (default: URDF)
//     velocity_fraction: 1.0          # of every URDF velocity limit
//     velocity: {right_s0: 1.2}       # rad/s per joint
//     position: {right_e1: [0.0, 2.5]}
//     acceleration: 20.0              # rad/s^2 every joint, or {joint: value}
//     paddle_speed: 5.0  paddle_acceleration: 100.0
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
//            null_space_gain: 2.0, damping: 0.05, respect_velocity_limits: true,
//            respect_position_limits: true, max_saturations: 4}
//     interpolation: cubic            # joint motion between ticks: cubic or linear
//     reference_lead: 0.5
//     gaze_on_ball: true
//   sensor: {position_sigma: 0.001, velocity_sigma: 0.02, latency: 0.0, seed: 7}
//   sensor:                           # or a camera and the ball-state estimator (docs/perception.md)
//     kind: camera                    # (default: state, the keys above)
//     frame_rate: 200  latency: 0.01  noise_sigma: 0.001     # or [x, y, depth] in the camera frame
//     drop_probability: 0.02  burst_probability: 0.0  mean_burst_length: 3
//     outlier_probability: 0.01  outlier_radius: 0.05
//     occlusion_distance: 0.04  occlude_line_of_sight: false
//     field_of_view: none             # rectangular (fov: [h, v] rad) or cone (fov: angle rad)
//     pose: {position: [0.35, -1.5, 0.2], rpy: [-1.5708, 0, 0]}   # the camera in the world (z: optical axis)
//     seed: 1
//     replan: true  replan_period: 0.02  plan_delay: 0.1  spin_prior_sigma: 0.5  impact_window: 0.1
//     estimator: {max_frames: 128, min_frames: 3, max_step: 0.005, loss: huber, loss_scale: 3,
//                 gate: 16.27, break_frames: 3, break_probability: 0.001, covariance_scaling: fit,
//                 scale_prior_dof: 10, max_iterations: 20, update_tolerance: 0.05,
//                 spin_prior_sigma: 30}             # the prior of a flight whose plan gave no spin
//     (the estimator's flight model is the planner's ball; the reaction time is planner.commit_time)
//   simulator: {dt: 0.001, miss_window: 0.1, time_margin: 1.0, log_every: 5, keep_impacts: 0}
//   envelope: {tracking_error: 0.001, timing_error: 0.005, target_error: 0.01}
//   output: out/case1                 # relative to the working directory; "" = none
#include <array>
#include <cstddef>
#include <memory>
#include <string>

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
  /// Perception (issue 12): `sensor: {kind: camera, ...}` makes a CameraSensor of these
  /// options (its estimator's model is set from the planner's ball by make_sensor).
  bool camera_sensor = false;
  CameraSensorOptions camera;
  SimOptions options;
  TimingSpec timing;              ///< interval choice, feasibility check, limits
  std::string output_dir;         ///< "" = no files
  /// Throws std::invalid_argument naming the bad field (values, and the initial ball
  /// above the floor; robot files are checked when the simulator is made).
  void validate() const;
};

/// The largest scenario file read (bytes), checked before reading (docs/bad_input.md).
inline constexpr std::size_t kMaxScenarioFileBytes = std::size_t{1} << 20;   // 1 MiB
/// Parses a scenario file (read by juggler::read_input_file, core/file_io.h: a regular
/// file of at most kMaxScenarioFileBytes). Throws std::runtime_error naming the file and
/// the bad key (or the expected form), std::invalid_argument from the values' validation.
Scenario load_scenario(const std::string& path);
/// The same from YAML text; relative paths resolve against base_dir.
Scenario parse_scenario(const std::string& yaml_text, const std::string& base_dir = ".",
                        const std::string& origin = "<string>");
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
