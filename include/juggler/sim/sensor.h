#pragma once
// What the juggling loop learns of the ball: a sensor sees the true world and reports
// ball states, late and imperfect. The loop gets only these reports.
//
//  - kAfterImpact: the ball state after impact j (at t_state, the impact instant or
//    later): the loop plans impact j + 1;
//  - kEstimate: a better estimate of the current flight: the loop re-plans the coming
//    impact (re-planning during the flight).
//
// StateSensor is the idealised sensor of the paper's simulations: the exact state right
// after each impact, optionally with Gaussian noise, delivered `latency` seconds later.
// A camera with a ball-state estimator is another sensor (sim/camera.h, estimation/).
#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include <juggler/ball/state.h>
#include <juggler/core/types.h>
#include <juggler/estimation/identification.h>
#include <juggler/sim/camera.h>  // PaddleDisk

namespace juggler::juggling {
struct ImpactRecord;  // juggling/loop.h
}  // namespace juggler::juggling

namespace juggler::sim {

struct BallReport {
  enum class Kind : int { kAfterImpact = 0, kEstimate = 1 };
  Kind kind = Kind::kAfterImpact;
  int impact = 0;            ///< the impact this flight follows (0: the initial flight)
  double t_impact = 0.0;     ///< when that impact happened (s)
  double t_state = 0.0;      ///< time of `state` (s)
  double t_deliver = 0.0;    ///< when the report reaches the loop (s)
  ball::BallState state;
  Mat6 covariance = Mat6::Zero();  ///< of (p, v), when the sensor knows it
  // Perception (docs/perception.md): a label, not a measurement. The true state at t_state, when
  // the sensor knows it, for the simulator's per-impact error of the estimate
  // (ImpactOutcome::estimate_*); the loop never sees it.
  bool has_truth = false;
  ball::BallState truth;
};

/// What the sensor can see of the world at one tick start.
struct SensorView {
  double t = 0.0;
  ball::BallState ball;                 ///< the true ball
  std::array<PaddleDisk, 2> paddles;    ///< the true paddle disks
  const Eigen::Isometry3d* world_T_gaze = nullptr;  ///< the robot's gaze frame, when it has one
};

class BallSensor {
 public:
  virtual ~BallSensor() = default;
  /// Start of a run (the loop is started from `initial` itself at t0).
  virtual void reset(double t0, const ball::BallState& initial) = 0;
  /// Once per tick, at its start: what the world looks like (a camera takes frames here).
  virtual void observe(const SensorView& view) { (void)view; }
  /// Impact j happened at t; `after` is the true state right after it.
  virtual void on_impact(int j, double t, const ball::BallState& after) = 0;
  /// The next report due at or before t_now (in delivery order); false when none.
  virtual bool poll(double t_now, BallReport& out) = 0;
  /// The loop has planned (or re-planned) impact record.index: what it predicts (the
  /// impact time, the spin after it: CameraSensor's next spin prior). Called after
  /// start() and after every usable on_impact_state() and replan().
  virtual void on_plan(const juggling::ImpactRecord& record) { (void)record; }
  /// Online identification (docs/identification.md): the planner's model when the sensor's
  /// identification changed it since the last call (true), else false.
  virtual bool take_model_update(ball::FlightModel<>& flight, ball::ReboundModel& rebound) {
    (void)flight;
    (void)rebound;
    return false;
  }
  /// The identification's estimates, or nullptr when the sensor identifies nothing.
  virtual const estimation::ModelEstimate* identification() const { return nullptr; }
};

struct StateSensorOptions {
  double position_sigma = 0.0;  ///< m, in [0, 0.1]: Gaussian noise on each position component
  double velocity_sigma = 0.0;  ///< m/s, in [0, 1]: Gaussian noise on each velocity component
  double latency = 0.0;         ///< s, in [0, 0.2]: delivery delay after the impact
  std::uint64_t seed = 1;       ///< seed of the noise generator (std::mt19937_64)
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

class StateSensor final : public BallSensor {
 public:
  explicit StateSensor(const StateSensorOptions& options);
  void reset(double t0, const ball::BallState& initial) override;
  void on_impact(int j, double t, const ball::BallState& after) override;
  bool poll(double t_now, BallReport& out) override;
  const StateSensorOptions& options() const { return options_; }

 private:
  StateSensorOptions options_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::vector<BallReport> pending_;  // at most a few (one per impact within the latency)
};

}  // namespace juggler::sim
