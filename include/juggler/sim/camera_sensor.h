#pragma once
// A camera sensor (docs/perception.md): the loop learns the ball only from what a camera
// sees. Frames of the true ball centre are taken by sim::Camera at its exposure times,
// delivered `latency` later, and fed to estimation::BallEstimator; the sensor's reports
// are that estimator's fits.
//
//   sim::CameraSensorOptions o;                // 200 Hz, 10 ms, sigma 1 mm; replan every 20 ms
//   o.camera.drop_probability = 0.02;          // sim::CameraOptions
//   o.camera.outlier_probability = 0.01;
//   o.estimator.model = ball::make_flight_model(planner_ball);  // the estimator believes the planner's ball
//   auto sensor = std::make_unique<sim::CameraSensor>(o);       // validates (throws naming the field)
//   sim::Simulator simulator(world, std::move(loop), std::move(paddles), std::move(sensor), options);
//
// What it reports (sim/sensor.h), all at the delivery time of the frame whose fit it is:
//  - kAfterImpact (impact j, t_impact, the fitted state): after an impact *the estimator
//    detected* (a break in the fitted flight, estimation/ball_estimator.h), the first
//    fit of the new flight (replan on), or, with replan off, the fit delivered
//    plan_delay (100 ms) after the impact: the loop then plans impact j + 1 once. The
//    state (and its covariance) is that fit at the estimated impact time (t_state =
//    t_impact): the loop takes the impact's position from it (the next throw's target
//    under the previous_impact rule). The impact time is estimated too: where the
//    previous flight's fit and the new one meet (covariance-weighted closest approach,
//    within the frames that bracket the break), with its sd (impact_time_sd()).
//    A break is an impact when it lies within impact_window of the impact the loop has
//    planned (known from on_plan); a break elsewhere is a false break: counted, the flight
//    goes on (the estimator keeps the new window, with the current flight's spin prior).
//  - kEstimate (impact j = the flight's index): with replan on, the newest fit, at most
//    every replan_period (0: every fitted frame), while the coming impact lies ahead;
//    the loop re-plans the coming impact from it (and refuses within its commit_time).
// Spin: the estimator's prior for the flight after the coming impact is the spin the
// loop's plan predicts after it (ImpactPlan::w_plus, sd spin_prior_sigma), set by
// on_plan every time that impact is (re)planned; the first flight's is the initial spin
// (reset()), with the same sd. The flight's frames see the spin far less well than the
// reset map predicts it, so the spin stays near the prediction (docs/perception.md).
//
// Ground truth: the sensor sees the world only through the camera (the true ball
// *position* at each exposure, and the paddle disks for occlusion). The true state at
// each exposure and the simulator's on_impact() are kept as labels only: the report's
// `truth` (for the simulator's per-impact error of the estimate) and CameraSensorStats'
// detection figures. No label enters a reported state, time or covariance
// (tests/test_perception.cpp checks that garbage labels leave the reports bit-identical).
//
// The camera is fixed (camera.world_T_camera; with a field of view, the ball must stay in
// it). Not done: the camera on the robot's gaze frame (the simulator does not pass
// SensorView::world_T_gaze yet).
// Clock: an exposure is taken at the first tick at or after each exposure time (1 ms
// ticks and 200 Hz frames coincide); observe() and poll() never allocate (fixed rings
// sized at construction) and never throw.
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <juggler/core/types.h>
#include <juggler/estimation/ball_estimator.h>
#include <juggler/estimation/identification.h>
#include <juggler/sim/camera.h>
#include <juggler/sim/sensor.h>

namespace juggler::sim {

struct CameraSensorOptions {
  CameraOptions camera;                      ///< frame rate, latency, noise, drops, outliers, occlusion, view
  estimation::EstimatorOptions estimator;    ///< the estimator (its model: the planner's ball)
  bool replan = true;             ///< kEstimate reports during the flight
  double replan_period = 0.02;    ///< s, in [0, 1]: at most one kEstimate per period (0: every fit)
  double plan_delay = 0.1;        ///< s, in [0, 1]: replan off: the one plan this long after the impact
  /// rad/s, in (0, 1000]: sd of a flight's spin prior about the spin the loop's plan
  /// predicts after the impact (w+; the first flight: the initial spin). 0.5: the reset
  /// map's prediction errs by ~0.1-0.4 rad/s in the case studies, while 0.4 s of 1 mm
  /// frames see the spin only to ~2-4 rad/s (docs/perception.md, "Spin").
  double spin_prior_sigma = 0.5;
  double impact_window = 0.1;     ///< s, in (0, 1]: a break this close to the planned impact is that impact
  /// Online identification of drag, lift, restitution and tangential gain from the frames
  /// and the detected impacts (docs/identification.md); off unless identification.enabled.
  estimation::IdentificationOptions identification;
  /// The identification's nominal model: the planner's ball and elastic racket
  /// (sim::make_sensor sets them from the scenario's planner).
  ball::BallParams planner_ball;
  double planner_k_p = 1.9e-3;
  double planner_restitution = 0.8;
  /// Throws std::invalid_argument "CameraSensorOptions.<field> = <value>: expected ...".
  void validate() const;
};

/// What the sensor did over a run. The figures marked "label" compare with the
/// simulator's truth (on_impact): they are for tests and reports, never for the states.
struct CameraSensorStats {
  int detected_impacts = 0;   ///< breaks accepted as impacts
  int false_breaks = 0;       ///< breaks away from a planned impact (not reported as impacts)
  int after_impact_reports = 0;
  int estimate_reports = 0;
  long frames_fed = 0;        ///< frames given to the estimator
  long frames_rejected = 0;   ///< frames the estimator refused (failure statuses)
  int true_impacts = 0;       ///< label: on_impact() calls
  int matched_impacts = 0;    ///< label: detected impacts whose true time is known
  double max_impact_time_error = 0.0;   ///< label: max |estimated - true impact time| (s)
  double sum_impact_time_error = 0.0;   ///< label: sum of |estimated - true| (s)
  double max_impact_time_z = 0.0;       ///< label: max |estimated - true| / impact_time_sd()
  double sum_impact_time_z2 = 0.0;      ///< label: sum of (|estimated - true| / impact_time_sd())^2
  double max_detection_delay = 0.0;     ///< label: max (first report's delivery - true impact time) (s)
};

class CameraSensor final : public BallSensor {
 public:
  /// Validates the options (throws std::invalid_argument naming the field), allocates
  /// every buffer.
  explicit CameraSensor(const CameraSensorOptions& options);

  void reset(double t0, const ball::BallState& initial) override;
  void observe(const SensorView& view) override;
  void on_impact(int j, double t, const ball::BallState& after) override;
  void on_plan(const juggling::ImpactRecord& record) override;
  bool poll(double t_now, BallReport& out) override;
  bool take_model_update(ball::FlightModel<>& flight, ball::ReboundModel& rebound) override;
  const estimation::ModelEstimate* identification() const override;

  const CameraSensorOptions& options() const { return options_; }
  const CameraSensorStats& stats() const { return stats_; }
  const Camera& camera() const { return camera_; }
  const estimation::BallEstimator& estimator() const { return estimator_; }
  /// Detected impacts so far (the index of the current flight).
  int flight() const { return flight_; }
  /// The current flight's estimated impact time (NaN for the first flight).
  double impact_time() const { return t_impact_; }
  /// Its standard deviation (s): the two fits' position covariance at the crossing seen
  /// along the velocity change (NaN for the first flight).
  double impact_time_sd() const { return t_impact_sd_; }

 private:
  struct Label {
    double t = 0.0;
    ball::BallState x;
  };
  void process(const CameraFrame& f);
  void on_break();
  void maybe_report(double t_deliver);
  void push(BallReport::Kind kind, double t_deliver);
  double estimate_impact_time(double& sd) const;
  bool truth_at(double t, ball::BallState& x) const;
  bool truth_after_impact(double t, ball::BallState& x) const;

  CameraSensorOptions options_;
  Camera camera_;
  estimation::BallEstimator estimator_;
  // delivery FIFO (exposure order = delivery order)
  std::vector<CameraFrame> frames_;
  std::size_t frame_head_ = 0, frame_count_ = 0;
  // labels: the true state at the latest exposures
  std::vector<Label> labels_;
  std::size_t label_next_ = 0, label_count_ = 0;
  // outgoing reports
  std::array<BallReport, 4> reports_{};
  std::size_t report_head_ = 0, report_count_ = 0;

  double next_exposure_ = 0.0;
  int flight_ = 0;             // detected impacts
  double t_impact_;            // of the current flight (NaN: the first)
  double t_impact_sd_;         // its standard deviation (s)
  bool reported_ = true;       // the flight's first plan report has been sent
  bool break_pending_ = false; // a break whose new window has no fit yet
  estimation::BallEstimate before_break_;  // the last fit of the flight before the break
  bool before_valid_ = false;
  estimation::BallEstimate last_fit_;      // copy of the newest fit (before each update)
  bool last_fit_valid_ = false;
  long fits_ = 0, reported_fit_ = -1;
  double last_report_t_ = 0.0;
  // the loop's plan of the coming impact
  int coming_index_ = 0;
  double coming_time_;
  estimation::SpinPrior current_prior_, next_prior_;
  bool next_prior_set_ = false;
  // labels of the true impacts (time of impact j at j % size)
  std::array<double, 8> true_impact_time_{};
  std::array<ball::BallState, 8> true_after_{};  // label: the true state right after impact j
  // online identification (docs/identification.md)
  std::optional<estimation::ModelIdentifier> identifier_;
  estimation::PaddleAtImpact coming_paddle_;   // the loop's plan of the coming impact
  bool coming_paddle_valid_ = false;
  bool model_update_ = false;                  // a planner model the loop has not taken yet
  ball::FlightModel<> initial_model_;          // the estimator's model at construction
  ball::FlightModel<> updated_flight_;
  ball::ReboundModel updated_rebound_;
  int true_impacts_ = 0;
  CameraSensorStats stats_;
};

}  // namespace juggler::sim
