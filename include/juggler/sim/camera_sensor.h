#pragma once
// The simulated camera sensor (docs/perception.md, docs/runtime.md): a sim::Camera looks
// at the true ball at its exposure times and hands each frame to a
// runtime::CameraPipeline through add_frame(), as a real camera's driver would; the
// executive polls that pipeline. The sensor keeps of the truth only labels, for the
// simulator's metrics: the true state at each exposure and after each impact (truth()),
// and the detection figures of CameraSensorStats marked "label".
//
//   sim::CameraSensorOptions o;                // 200 Hz, 10 ms, sigma 1 mm; replan every 20 ms
//   o.camera.drop_probability = 0.02;          // sim::CameraOptions
//   o.estimator.model = ball::make_flight_model(planner_ball);  // the estimator believes the planner's ball
//   auto sensor = std::make_unique<sim::CameraSensor>(o);       // validates (throws naming the field)
//   sim::Simulator simulator(world, std::move(loop), std::move(paddles), std::move(sensor), options);
//
// What the pipeline reports, and how it detects impacts: runtime/camera_pipeline.h.
// Clock: an exposure is taken at the first tick at or after each exposure time (1 ms
// ticks and 200 Hz frames coincide); a frame that is lost (dropped, occluded, out of
// view) is delivered as a frame with no detection. observe() never allocates and never throws.
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <juggler/core/types.h>
#include <juggler/estimation/ball_estimator.h>
#include <juggler/estimation/identification.h>
#include <juggler/runtime/camera_pipeline.h>
#include <juggler/sim/camera.h>
#include <juggler/sim/sensor.h>

namespace juggler::sim {

struct CameraSensorOptions {
  CameraOptions camera;                      ///< frame rate, latency, noise, drops, outliers, occlusion, view
  estimation::EstimatorOptions estimator;    ///< the estimator (its model: the planner's ball)
  bool replan = true;             ///< kEstimate reports during the flight
  double replan_period = 0.02;    ///< s, in [0, 1]: at most one kEstimate per period (0: every fit)
  double plan_delay = 0.1;        ///< s, in [0, 1]: replan off: the one plan this long after the impact
  double spin_prior_sigma = 0.5;  ///< rad/s, in (0, 1000] (runtime/camera_pipeline.h)
  double impact_window = 0.1;     ///< s, in (0, 1]: a break this close to the planned impact is that impact
  /// How the pipeline reads the camera's timestamps (camera.clock_offset, clock_drift):
  /// shared (as they come), configured (the camera's true offset and drift, as a
  /// calibration gives them) or estimated online (the nominal latency: camera.latency).
  runtime::CameraClockOptions::Mode clock = runtime::CameraClockOptions::Mode::kShared;
  /// Online identification (docs/identification.md); off unless identification.enabled.
  estimation::IdentificationOptions identification;
  /// The identification's nominal model: the planner's ball and elastic racket
  /// (sim::make_sensor sets them from the scenario's planner).
  ball::BallParams planner_ball;
  double planner_k_p = 1.9e-3;
  double planner_restitution = 0.8;
  /// The pipeline's options (its frame queue holds the frames in flight).
  runtime::CameraPipelineOptions pipeline() const;
  /// Throws std::invalid_argument "CameraSensorOptions.<field> = <value>: expected ...".
  void validate() const;
};

/// What the camera and its pipeline did over a run. The figures marked "label" compare
/// with the simulator's truth: they are for tests and reports, never for the states.
struct CameraSensorStats {
  int detected_impacts = 0;   ///< breaks accepted as impacts
  int false_breaks = 0;       ///< breaks away from a planned impact (not reported as impacts)
  int after_impact_reports = 0;
  int estimate_reports = 0;
  long frames_fed = 0;        ///< frames given to the estimator
  long frames_rejected = 0;   ///< frames the estimator refused (failure statuses)
  long frames_overflowed = 0; ///< frames the pipeline's queue refused
  int true_impacts = 0;       ///< label: on_impact() calls
  int matched_impacts = 0;    ///< label: detected impacts whose true time is known
  double max_impact_time_error = 0.0;   ///< label: max |estimated - true impact time| (s)
  double sum_impact_time_error = 0.0;   ///< label: sum of |estimated - true| (s)
  double max_impact_time_z = 0.0;       ///< label: max |estimated - true| / impact time sd
  double sum_impact_time_z2 = 0.0;      ///< label: sum of (|estimated - true| / sd)^2
  double max_detection_delay = 0.0;     ///< label: max (first report's delivery - true impact time) (s)
};

class CameraSensor final : public BallSensor {
 public:
  /// Validates the options (throws std::invalid_argument naming the field), allocates
  /// every buffer.
  explicit CameraSensor(const CameraSensorOptions& options);

  std::shared_ptr<runtime::BallSource> source() const override { return pipeline_; }
  void reset(double t0, const ball::BallState& initial) override;
  void observe(const SensorView& view) override;
  void on_impact(int j, double t, const ball::BallState& after) override;
  void on_report(const BallReport& report) override;
  bool truth(const BallReport& report, ball::BallState& x) const override;

  const CameraSensorOptions& options() const { return options_; }
  CameraSensorStats stats() const;
  const Camera& camera() const { return camera_; }
  runtime::CameraPipeline& pipeline() { return *pipeline_; }
  const runtime::CameraPipeline& pipeline() const { return *pipeline_; }
  const estimation::BallEstimator& estimator() const { return pipeline_->estimator(); }

 private:
  struct Label {
    double t = 0.0;
    ball::BallState x;
  };
  bool truth_at(double t, ball::BallState& x) const;
  bool truth_after_impact(int j, double t, ball::BallState& x) const;

  CameraSensorOptions options_;
  Camera camera_;
  std::shared_ptr<runtime::CameraPipeline> pipeline_;
  double next_exposure_ = 0.0;
  // labels: the true state at the latest exposures; the true impacts (j at j % size)
  std::vector<Label> labels_;
  std::size_t label_next_ = 0, label_count_ = 0;
  std::array<double, 8> true_impact_time_{};
  std::array<ball::BallState, 8> true_after_{};
  int true_impacts_ = 0;
  int first_report_of_ = 0;  // the newest impact whose first report was seen
  CameraSensorStats labels_stats_;
};

}  // namespace juggler::sim
