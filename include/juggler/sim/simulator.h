#pragma once
// The closed-loop juggling simulator (docs/model.md section 7, docs/runtime.md): a plant
// that drives the runtime's executive through the calls a robot driver makes. Assembled
// from parts:
//
//   sim::Simulator simulator(world, std::move(loop), std::move(paddles), std::move(sensor), options);
//   sim::CsvRecorder csv("out/case1", "case1");          // optional: traces streamed to disk
//   const sim::SimResult r = simulator.run(initial, &csv); // never throws
//
//  - world (sim/world.h): the true ball flight and rubber, the paddle geometry, the floor;
//  - loop (juggling/loop.h): the juggling loop, run by a runtime::Executive that sees
//    only the sensor's source (runtime/ball_source.h) and the measured joints;
//  - paddles (sim/paddles.h): kinematic, or the robot's joints following the executive's
//    commands (the executive runs CLIK);
//  - sensor (sim/sensor.h): what the source learns of the ball, and when.
// config/scenario.h builds all of them from a YAML scenario.
//
// Clock: ticks of options.dt (the CLIK rate, 1 ms; a robot whose CLIK step differs is
// refused). In each tick, as a robot driver would: the sensor sees the world (camera
// frames go to the pipeline); Executive::service (inline: the planner runs on the
// simulator's thread, deterministically, publishing options.planning_latency late);
// Executive::tick with the measured joints, its command to the robot; then the world: the ball is integrated by
// the world's true flight with three events, the floor and, per paddle, the signed
// distance from the ball centre to the paddle plane minus the ball radius (falling),
// evaluated with the paddle pose at that very time. A crossing counts as a contact when
// the ball centre's projection lies on the paddle disk and the ball moves into the
// paddle; otherwise the ball flies on (it passed beside it). At a contact the world's
// rebound is applied with the velocity of the paddle surface at the contact point
// (linear + angular x offset), and the sensor is told.
//
// Drops: the ball reaching the floor, or no contact within miss_window after the planned
// time of the coming impact, ends the run with status kDropped. A run ends at its last
// scheduled impact (or at options.max_impacts).
#include <chrono>
#include <memory>
#include <string>

#include <juggler/ball/dopri5.h>
#include <juggler/juggling/loop.h>
#include <juggler/runtime/executive.h>
#include <juggler/sim/paddles.h>
#include <juggler/sim/recorder.h>
#include <juggler/sim/result.h>
#include <juggler/sim/sensor.h>
#include <juggler/sim/world.h>

namespace juggler::sim {

struct SimOptions {
  double dt = 1e-3;            ///< tick = CLIK period (s), in [1e-4, 1e-2]
  double miss_window = 0.1;    ///< s after the planned impact time, in (0, 1]
  double time_margin = 1.0;    ///< s past the last scheduled impact before giving up, > 0
  /// Stop after this many impacts (0: the schedule's count).
  int max_impacts = 0;
  /// Outcomes and errors kept in SimResult::impacts and ::errors (the most recent; 0:
  /// all); SimResult::error_windows streams every impact's error (docs/soak.md).
  int keep_impacts = 0;
  int log_every = 5;           ///< ticks between trace rows given to the recorder (>= 1); 0 = none
  Envelope envelope;
  /// s, in [0, 0.1]: the executive sends its references this far ahead (ExecutiveOptions::actuation_delay).
  double actuation_delay = 0.0;
  /// s, in [0, 0.5]: the executive's plans are made for, and published at, this much later
  /// (ExecutiveOptions::planning_latency): the planner's time, for results that are not optimistic.
  double planning_latency = 0.0;
  ball::Dopri5Options flight = tight_flight();
  static ball::Dopri5Options tight_flight();
  /// Throws std::invalid_argument naming the bad field and its range.
  void validate() const;
};

class Simulator {
 public:
  /// Setup: validates everything (throws std::invalid_argument naming the bad field; a
  /// robot whose CLIK step is not options.dt is refused).
  Simulator(World world, std::unique_ptr<juggling::Loop> loop, std::unique_ptr<PaddleSource> paddles,
            std::unique_ptr<BallSensor> sensor, const SimOptions& options);
  ~Simulator();
  Simulator(Simulator&&) noexcept;
  Simulator& operator=(Simulator&&) noexcept;

  /// One closed-loop run from the initial ball state at t = 0 (the loop is restarted).
  /// Traces go to `recorder` when given. Never throws.
  SimResult run(const ball::BallState& initial, Recorder* recorder = nullptr, const std::string& name = "run");

  const World& world() const;
  const SimOptions& options() const;
  juggling::Loop& loop();
  const PaddleSource& paddles() const;
  BallSensor& sensor();
  /// The executive the plant drives (the code a robot runs).
  runtime::Executive& executive();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace juggler::sim
