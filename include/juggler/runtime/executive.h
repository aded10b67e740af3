#pragma once
// The executive (docs/runtime.md): the code a robot runs at the control rate, apart from
// any simulator. It holds the juggling loop (the planner), the ball source, and, with a
// robot, CLIK; a driver calls it in the shape of a ros2_control hardware loop:
//
//   runtime::Executive exec(std::move(loop), source, robot, options);  // validates (throws naming the field)
//   exec.start(t0, initial_ball, &measured);     // plans impact 1
//   // off the control thread (a worker, or inline before each tick in a simulation):
//   exec.service(t_now);                        // reports -> model updates -> plans -> publication
//   // the control thread, every options.dt:      read -> update -> write
//   exec.tick(t, measured, command);            // command.q, qd, qdd for the robot's controller
//
// Two sides, one boundary (docs/runtime.md, "What may allocate and where"):
//  - service() is the planner's side: it polls the source (its reports due by t_now),
//    applies the identification's model updates, plans impact j + 1 after a kAfterImpact
//    report of impact j, re-plans the coming impact on a kEstimate, drops stale reports by
//    the source's own impact count (never by any truth), feeds each plan back to the source
//    (on_plan), and publishes the plan: the paddles' trajectories, the coming impact's
//    record and the ball estimate, copied into a back buffer and handed over atomically
//    (a triple buffer). It may allocate (copies of trajectories) and may take milliseconds.
//    With options.planning_latency > 0 a plan is made for, and published at, t_now + latency
//    (a simulation running it inline is then not optimistic about the planner's time).
//  - tick() is the control side: it takes the newest published plan (never waiting: no lock),
//    samples the paddle references options.actuation_delay ahead, points the gaze at the
//    ball estimate (never the truth), runs CLIK from the commanded state and returns the
//    joint command. It never allocates, never throws, never waits; its cost is bounded by
//    one or two CLIK steps (cubic: the node velocity is a second step).
// Thread rules: start() before anything else, with no other call running; service() from one
// thread; tick() and reference() from one thread (they may be the same thread).
#include <array>
#include <atomic>
#include <memory>
#include <string>

#include <juggler/ball/state.h>
#include <juggler/core/status.h>
#include <juggler/core/types.h>
#include <juggler/juggling/loop.h>
#include <juggler/planning/paddle_trajectory.h>
#include <juggler/robot/clik.h>
#include <juggler/robot/juggling_robot.h>
#include <juggler/runtime/ball_source.h>

namespace juggler::runtime {

/// The joint motion between control ticks that the command stands for (what the robot's
/// interpolator does between set points): linear (constant joint velocity over each tick)
/// or the C1 cubic Hermite through the set points with the command's velocities.
enum class JointInterpolation : int { kLinear = 0, kCubic = 1 };
inline const char* to_string(JointInterpolation m) { return m == JointInterpolation::kCubic ? "cubic" : "linear"; }

struct JointState {
  robot::VecX q, qd;  ///< rad (m), rad/s
};
/// What tick() asks of the robot's controller for t + dt: position, velocity and (the mean
/// over the tick) acceleration, so that a position, velocity or torque controller can use it.
struct JointCommand {
  robot::VecX q, qd, qdd;
  double t = 0.0;  ///< the time the command is for (s)
};

struct ExecutiveOptions {
  double dt = 1e-3;  ///< the control period (s), in [1e-4, 1e-2]; with a robot, its CLIK step (refused otherwise)
  JointInterpolation interpolation = JointInterpolation::kCubic;
  /// The velocity feed-forward of each CLIK step is sampled at t + reference_lead * dt, in
  /// [0, 1] (0.5: the half-step lead of first-order CLIK, robot/clik.h).
  double reference_lead = 0.5;
  bool gaze = true;                 ///< the gaze task follows the ball estimate (when the robot has a gaze frame)
  double actuation_delay = 0.0;     ///< s, in [0, 0.1]: references sent this far ahead (the robot's lag)
  double planning_latency = 0.0;    ///< s, in [0, 0.5]: a plan is made for, and published at, t_now + this
  double tracking_bound = 1e-3;     ///< m, > 0: CLIK steps with a larger position error are counted
  // Safe failure (docs/runtime.md, "Failures"): the watchdogs and the return to rest.
  /// s, in [0.01, 100]: the ball is lost when the source has not seen it this long, or the
  /// coming impact's planned time is this long past without its report.
  double ball_lost_after = 1.0;
  double source_silent_after = 0.25;  ///< s, in [0.005, 100]: a source with regular input (a camera) sent nothing this long
  double planner_stall_after = 0.25;  ///< s, in [0.005, 100]: tick() saw no service() call this long
  double stop_speed = 0.5;            ///< in (0, 1]: the return to rest runs each joint at most this fraction of its speed limit
  double stop_acceleration = 4.0;     ///< rad/s^2 (m/s^2 for a prismatic joint), in (0, 1000]: and at most this acceleration
  /// Throws std::invalid_argument "ExecutiveOptions.<field> = <value>: expected ...".
  void validate() const;
};

/// Outcome of the executive's calls (status pattern, core/status.h). A failure is sticky:
/// the executive stays failed, message() says why.
enum class ExecutiveStatus : int {
  kOk = 0,
  kInvalidInput = -1,        ///< a non-finite or non-increasing time, a joint state of the wrong size or not finite
  kNotStarted = -2,          ///< service() or tick() before a successful start()
  kPlanningFailed = -3,      ///< the loop could not plan (the message names the impact and why)
  kInfeasibleRefused = -4,   ///< a plan beyond the robot's limits, refused by the timing (docs/timing.md)
  kClikFailed = -5,          ///< a CLIK step failed
  kBallLost = -6,            ///< the ball has not been seen, or its coming impact not reported, for ball_lost_after
  kSourceSilent = -7,        ///< the ball source received nothing for source_silent_after (a silent camera)
  kPlannerStalled = -8,      ///< tick() saw no service() call for planner_stall_after (the watchdog)
  // What tick() returns after a failure (status() keeps the cause): the command is valid.
  kStopping = 1,             ///< returning both paddles to their rest poses, within the joint limits
  kStopped = 2,              ///< at rest after a failure
};
JUGGLER_STATUS_NAMES(ExecutiveStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kInvalidInput, "invalid input: non-finite or non-increasing time, or a bad joint state"),
    JUGGLER_STATUS_ROW(kNotStarted, "not started: start() has not succeeded"),
    JUGGLER_STATUS_ROW(kPlanningFailed, "planning failed"),
    JUGGLER_STATUS_ROW(kInfeasibleRefused, "infeasible, refused: the plan is beyond the robot's limits"),
    JUGGLER_STATUS_ROW(kClikFailed, "CLIK step failed"),
    JUGGLER_STATUS_ROW(kBallLost, "ball lost: not seen, or its impact not reported, for ball_lost_after"),
    JUGGLER_STATUS_ROW(kSourceSilent, "ball source silent: no input for source_silent_after"),
    JUGGLER_STATUS_ROW(kPlannerStalled, "planner stalled: no service() call for planner_stall_after"),
    JUGGLER_STATUS_ROW(kStopping, "stopping: returning to the rest poses after a failure"),
    JUGGLER_STATUS_ROW(kStopped, "stopped: at the rest poses after a failure"));

/// What the executive did over a run.
struct ExecutiveStats {
  long ticks = 0;
  /// CLIK steps per status 0..4 (ok, velocity limited, joint limit slowed, near singular, secondary limited).
  std::array<long, 5> clik_status_counts{};
  long saturated_steps = 0;         ///< CLIK steps with joints saturated at a bound
  long degraded_steps = 0;          ///< CLIK statuses > 0
  long limited_steps = 0;           ///< steps whose primary task was slowed by velocity limits
  long tracking_violations = 0;     ///< steps whose position error exceeded tracking_bound
  double max_tracking_error = 0.0;  ///< m: largest CLIK position error at the step inputs
  double min_velocity_scale = 1.0;  ///< smallest primary-task velocity scale
  int plans = 0;                    ///< usable plans (start and after-impact reports)
  int replans = 0;                  ///< usable re-plans during flights
  int stale_reports = 0;            ///< reports dropped: their impact is not the one the loop waits for
  int model_updates = 0, model_updates_refused = 0;
  int infeasible_plans = 0, degraded_plans = 0;
  long publications = 0;            ///< plans handed to the control side
  double max_plan_accel_jump = 0.0;      ///< m/s^2: reference acceleration jump at a new impact's plan
  double max_accel_jump = 0.0;           ///< m/s^2: at a re-plan
  double max_angular_accel_jump = 0.0;   ///< rad/s^2: at a re-plan
};

/// What tick() and service() cost, when timed (Executive::set_timing): wall time per call
/// in 1 us bins up to 2 ms (benchmarks/bench_runtime.cpp prints it).
struct CallTiming {
  long ticks = 0, services = 0;
  double tick_p50_us = 0.0, tick_p99_us = 0.0, tick_worst_us = 0.0;
  double service_p99_us = 0.0, service_worst_us = 0.0;  ///< service() calls that planned
};

/// Told of every report the executive polls and every plan it makes (a simulator's
/// metrics, a logger). Called from service()'s thread.
class ExecutiveObserver {
 public:
  virtual ~ExecutiveObserver() = default;
  /// A report polled from the source (before the stale check).
  virtual void on_report(const BallReport& report) { (void)report; }
  /// Impact `impact` was planned (first) or re-planned from `report`; the reference
  /// acceleration jumped by accel_jump (m/s^2) and angular_jump (rad/s^2) at that instant.
  virtual void on_plan(const BallReport& report, int impact, bool first, double accel_jump, double angular_jump) {
    (void)report, (void)impact, (void)first, (void)accel_jump, (void)angular_jump;
  }
};

class Executive {
 public:
  /// `robot` may be null (kinematic paddles: the published references are the command).
  /// Throws std::invalid_argument naming the bad part (no loop, no source, options, a
  /// control period that is not the robot's CLIK step).
  Executive(std::unique_ptr<juggling::Loop> loop, std::shared_ptr<BallSource> source,
            std::shared_ptr<const robot::JugglingRobot> robot, const ExecutiveOptions& options);
  ~Executive();
  Executive(Executive&&) noexcept;
  Executive& operator=(Executive&&) noexcept;

  /// Plans impact 1 from the initial ball state at t0, resets the source, and sets the
  /// commanded joint state from `measured` (null: the robot's rest configuration).
  ExecutiveStatus start(double t0, const ball::BallState& initial, const JointState* measured = nullptr);
  /// The planner's side (see above). Returns the executive's status.
  ExecutiveStatus service(double t_now);
  /// The control side (see above): the command for t + dt. No allocation, no throw, no wait.
  /// Without a robot the command is left empty and only the references move on. After a
  /// failure (status() < 0; the watchdog of a stalled planner is tick's own) tick brings the
  /// joints to the rest configuration, each at most stop_speed of its limit and
  /// stop_acceleration, clamped to its position limits, and returns kStopping, then kStopped.
  ExecutiveStatus tick(double t, const JointState& measured, JointCommand& command);

  /// The published references (the plan tick() follows): paddle k at t. Control side.
  planning::PlanStatus reference(int k, double t, planning::MotionSample& out) const;
  /// What is commanded at t: reference(k, t + actuation_delay). Control side.
  planning::PlanStatus command_reference(int k, double t, planning::MotionSample& out) const;
  /// The ball estimate the gaze follows at t (the newest report, flown ballistically; after
  /// the coming impact's planned time, the plan's outgoing state). Control side.
  bool ball_estimate(double t, Vec3& p, Vec3& v) const;
  /// A command sized for the robot (allocates: call at setup).
  JointCommand make_command() const;

  ExecutiveStatus status() const;
  /// Why the executive failed ("" while it has not). Allocates: not for the control path.
  std::string message() const;
  const ExecutiveStats& stats() const;
  const ExecutiveOptions& options() const;
  /// The planner (service side; not while service() runs in another thread).
  juggling::Loop& loop();
  const juggling::Loop& loop() const;
  BallSource& source();
  const robot::JugglingRobot* robot() const;
  void set_observer(ExecutiveObserver* observer);
  /// Times every tick() and every planning service() call (two clock reads each; off by default).
  void set_timing(bool on);
  CallTiming timing() const;

 private:
  ExecutiveStatus tick_untimed(double t, const JointState& measured, JointCommand& command);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace juggler::runtime
