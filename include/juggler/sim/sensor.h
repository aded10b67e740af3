#pragma once
// The simulated sensors (docs/runtime.md, "The simulator is a plant"): a sensor sees the
// true world and feeds one of the runtime's ball sources (runtime/ball_source.h) through
// the calls a robot's own sensor driver would make. The executive polls that source and
// never sees the world. What a sensor keeps of the truth is a label, for the simulator's
// metrics only (truth(), the per-impact error of the estimates).
//
//  - StateSensor, the idealised sensor of the paper's simulations: the exact state right
//    after each impact, optionally with Gaussian noise, pushed `latency` later into a
//    runtime::ReportQueue (as an external tracker would);
//  - CameraSensor (sim/camera_sensor.h): a simulated camera whose frames go to a
//    runtime::CameraPipeline through add_frame().
#include <array>
#include <cstdint>
#include <memory>
#include <random>

#include <Eigen/Geometry>

#include <juggler/ball/state.h>
#include <juggler/core/types.h>
#include <juggler/estimation/identification.h>
#include <juggler/runtime/ball_source.h>
#include <juggler/sim/camera.h>  // PaddleDisk

namespace juggler::sim {

using BallReport = runtime::BallReport;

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
  /// The source this sensor feeds: what the executive polls.
  virtual std::shared_ptr<runtime::BallSource> source() const = 0;
  /// Start of a run (the device: its random stream, its labels; the executive resets the source).
  virtual void reset(double t0, const ball::BallState& initial) = 0;
  /// Once per tick, at its start: what the world looks like (a camera takes frames here).
  virtual void observe(const SensorView& view) { (void)view; }
  /// Impact j happened at t; `after` is the true state right after it.
  virtual void on_impact(int j, double t, const ball::BallState& after) = 0;
  /// A report the executive polled (labels: detection figures against the truth).
  virtual void on_report(const BallReport& report) { (void)report; }
  /// Label: the true state the report estimates (at report.t_state), when known.
  virtual bool truth(const BallReport& report, ball::BallState& x) const = 0;
  /// The identification's estimates, or nullptr when the source identifies nothing.
  const estimation::ModelEstimate* identification() const { return source()->identification(); }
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
  std::shared_ptr<runtime::BallSource> source() const override { return queue_; }
  void reset(double t0, const ball::BallState& initial) override;
  void on_impact(int j, double t, const ball::BallState& after) override;
  bool truth(const BallReport& report, ball::BallState& x) const override;
  const StateSensorOptions& options() const { return options_; }
  const runtime::ReportQueue& queue() const { return *queue_; }

 private:
  StateSensorOptions options_;
  std::shared_ptr<runtime::ReportQueue> queue_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::array<ball::BallState, 8> after_{};  // label: the exact state after impact j, at j % 8
  std::array<int, 8> after_index_{};
};

}  // namespace juggler::sim
