#pragma once
// The camera pipeline (docs/runtime.md, docs/perception.md): frames from any camera in,
// ball reports out. It holds the ball-state estimator, the impact and false-break
// detection against the executive's plan, the covariance-weighted impact time, the spin
// priors from on_plan, and the online identification with its model updates.
//
//   runtime::CameraPipelineOptions o;          // replan every 20 ms; the estimator's defaults
//   o.estimator.model = ball::make_flight_model(planner_ball);   // the estimator believes the planner's ball
//   runtime::CameraPipeline pipeline(o);       // validates (throws naming the field)
//   // the camera driver, per frame (any thread: one producer):
//   runtime::Detection d{world_p, covariance};
//   pipeline.add_frame(t_exposure, t_delivery, &d, 1);
//   // the executive polls it (runtime::BallSource), off the control thread.
//
// What it reports (runtime/ball_source.h), at the delivery time of the frame whose fit it is:
//  - kAfterImpact (impact j, t_impact, the fitted state): after an impact *the estimator
//    detected* (a break in the fitted flight, estimation/ball_estimator.h), the first fit
//    of the new flight (replan on), or, with replan off, the fit delivered plan_delay
//    after the impact: the executive then plans impact j + 1 once. The state (and its
//    covariance) is that fit at the estimated impact time (t_state = t_impact). The
//    impact time is where the previous flight's fit and the new one meet
//    (covariance-weighted closest approach, within the frames that bracket the break),
//    with its sd (BallReport::t_impact_sd). A break is an impact when it lies within
//    impact_window of the impact the executive has planned (on_plan); a break elsewhere
//    is a false break: counted, the flight goes on.
//  - kEstimate (impact j = the flight's index): with replan on, the newest fit, at most
//    every replan_period, while the coming impact lies ahead.
// Spin: the estimator's prior for the flight after the coming impact is the spin the
// plan predicts after it (ImpactPlan::w_plus, sd spin_prior_sigma), set by on_plan; the
// first flight's is the initial spin (reset()).
//
// Frames. A frame carries a list of detections (at most kMaxDetections), each a
// position with its covariance in the world frame; with one ball, the detection nearest
// the estimate's prediction is used and the others are counted. Frames wait in a bounded
// queue (options.frame_queue) until their delivery time has come: a frame onto a full
// queue is refused and counted (stats().frames_overflowed), never silent. Delivery times
// must not decrease, and a frame's exposure comes before its delivery.
// Threads: add_frame() (one producer thread) and poll() / on_plan() (one consumer: the
// executive's service thread) may run concurrently; everything but the frame queue
// belongs to the consumer. add_frame() and poll() never allocate and never throw.
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <juggler/core/status.h>
#include <juggler/core/types.h>
#include <juggler/estimation/ball_estimator.h>
#include <juggler/estimation/identification.h>
#include <juggler/runtime/ball_source.h>
#include <juggler/runtime/spsc_ring.h>

namespace juggler::runtime {

/// A ball seen in one frame: its centre and the camera's model of its noise (world frame).
struct Detection {
  Vec3 world_p = Vec3::Zero();          ///< m
  Mat3 covariance = Mat3::Identity();   ///< m^2
};
inline constexpr int kMaxDetections = 4;

/// Outcome of CameraPipeline::add_frame (status pattern, core/status.h).
enum class FrameStatus : int {
  kOk = 0,
  kQueueFull = -1,     ///< the frame queue is full: the frame is refused (counted)
  kInvalidInput = -2,  ///< a non-finite time, position or covariance; delivery before exposure; a delivery time
                       ///< before the previous frame's; a detection count outside [0, kMaxDetections]
};
JUGGLER_STATUS_NAMES(FrameStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kQueueFull, "queue full: the frame was refused"),
    JUGGLER_STATUS_ROW(kInvalidInput, "invalid frame: non-finite values, delivery before exposure or out of order, or too many detections"));

/// How the pipeline reads a camera's timestamps (docs/runtime.md, "Clocks"): the camera's
/// clock relates to the executive's as t_executive = (1 + drift) t_camera + offset.
struct CameraClockOptions {
  enum class Mode : int {
    kShared = 0,      ///< the timestamps are on the executive's clock
    kConfigured = 1,  ///< offset and drift as given (a calibration)
    kEstimated = 2,   ///< fitted online from the frames' arrival times, less `latency`
  };
  Mode mode = Mode::kShared;
  double offset = 0.0;   ///< s, finite: kConfigured, and kEstimated's start
  double drift = 0.0;    ///< in [-0.01, 0.01] (1e-4: 100 ppm)
  double latency = 0.0;  ///< s, in [0, 1]: kEstimated: exposure to arrival on the executive's clock (nominal)
  /// kEstimated: frames fitted before the fit is used, in [2, 100000]; the frames before it
  /// are held and handed on, mapped by the fit, once it exists.
  int min_frames = 20;
  void validate() const;
};
inline const char* to_string(CameraClockOptions::Mode m) {
  return m == CameraClockOptions::Mode::kShared ? "shared" : m == CameraClockOptions::Mode::kConfigured ? "configured" : "estimated";
}
/// The clock mapping in use: configured or estimated (and from how many frames).
struct ClockEstimate {
  CameraClockOptions::Mode mode = CameraClockOptions::Mode::kShared;
  double offset = 0.0, drift = 0.0;
  long frames = 0;      ///< frames fitted (kEstimated)
  bool fitted = false;  ///< kEstimated: the fit is in use (min_frames reached)
};

struct CameraPipelineOptions {
  estimation::EstimatorOptions estimator;    ///< the estimator (its model: the planner's ball)
  bool replan = true;             ///< kEstimate reports during the flight
  double replan_period = 0.02;    ///< s, in [0, 1]: at most one kEstimate per period (0: every fit)
  double plan_delay = 0.1;        ///< s, in [0, 1]: replan off: the one plan this long after the impact
  /// rad/s, in (0, 1000]: sd of a flight's spin prior about the spin the plan predicts
  /// after the impact (docs/perception.md, "Spin").
  double spin_prior_sigma = 0.5;
  double impact_window = 0.1;     ///< s, in (0, 1]: a break this close to the planned impact is that impact
  int frame_queue = 64;           ///< frames waiting for their delivery time, in [1, 100000]
  CameraClockOptions clock;       ///< how add_camera_frame reads the camera's timestamps
  /// Online identification (docs/identification.md); off unless identification.enabled.
  estimation::IdentificationOptions identification;
  /// The identification's nominal model: the planner's ball and elastic racket.
  ball::BallParams planner_ball;
  double planner_k_p = 1.9e-3;
  double planner_restitution = 0.8;
  /// Throws std::invalid_argument "<owner>.<field> = <value>: expected ..." (owner: the
  /// options struct the user set the fields in, sim::CameraSensorOptions for the simulator's).
  void validate(const char* owner = "CameraPipelineOptions") const;
};

/// What the pipeline did over a run (no truth in it).
struct PipelineStats {
  int detected_impacts = 0;   ///< breaks accepted as impacts
  int false_breaks = 0;       ///< breaks away from a planned impact (not reported as impacts)
  int after_impact_reports = 0;
  int estimate_reports = 0;
  long frames_added = 0;      ///< frames accepted by add_frame
  long frames_empty = 0;      ///< frames with no detection
  long frames_fed = 0;        ///< frames given to the estimator
  long frames_rejected = 0;   ///< frames the estimator refused (failure statuses)
  long frames_overflowed = 0; ///< frames refused: the queue was full
  long frames_invalid = 0;    ///< frames refused: invalid input
  long extra_detections = 0;  ///< detections beyond the one used (one ball)
  long reports_overflowed = 0;///< reports lost to a full report ring (0 unless poll() is not called)
};

class CameraPipeline final : public BallSource {
 public:
  /// Validates the options (throws std::invalid_argument naming the field), allocates
  /// every buffer.
  explicit CameraPipeline(const CameraPipelineOptions& options);

  /// A frame from any camera: exposure and delivery times (s, the executive's clock) and
  /// the detections (n in [0, kMaxDetections]). Producer side: no allocation, no throw.
  FrameStatus add_frame(double t_exposure, double t_delivery, const Detection* detections, int n);
  /// The same with the exposure on the camera's own clock and the arrival on the
  /// executive's: the exposure is mapped by options().clock (shared, configured or
  /// estimated online; clock() says which, with the values). Producer side.
  FrameStatus add_camera_frame(double t_camera_exposure, double t_arrival, const Detection* detections, int n);
  ClockEstimate clock() const;

  void reset(double t0, const ball::BallState& initial) override;
  bool poll(double t_now, BallReport& out) override;
  void on_plan(const juggling::ImpactRecord& record) override;
  bool take_model_update(ball::FlightModel<>& flight, ball::ReboundModel& rebound) override;
  const estimation::ModelEstimate* identification() const override;
  double last_input_time() const override { return last_input_.load(std::memory_order_relaxed); }
  double last_detection_time() const override { return last_detection_.load(std::memory_order_relaxed); }

  const CameraPipelineOptions& options() const { return options_; }
  /// Consumer side (the producer's counters are atomics folded in here).
  PipelineStats stats() const;
  const estimation::BallEstimator& estimator() const { return estimator_; }
  /// Detected impacts so far (the index of the current flight).
  int flight() const { return flight_; }
  /// The current flight's estimated impact time and its sd (NaN for the first flight).
  double impact_time() const { return t_impact_; }
  double impact_time_sd() const { return t_impact_sd_; }

 private:
  struct Frame {
    double t_exposure = 0.0, t_delivery = 0.0;
    int n = 0;
    std::array<Detection, kMaxDetections> d;
  };
  void process(const Frame& f);
  void on_break();
  void maybe_report(double t_deliver);
  void push(BallReport::Kind kind, double t_deliver);
  double estimate_impact_time(double& sd) const;
  int choose_detection(const Frame& f);

  CameraPipelineOptions options_;
  estimation::BallEstimator estimator_;
  SpscRing<Frame> frames_;
  double last_delivery_ = -1e300;           // producer side
  std::atomic<long> added_{0}, empty_{0}, overflowed_{0}, invalid_{0};
  std::atomic<double> last_input_{0.0}, last_detection_{0.0};
  // the clock fit (producer side): y = t_arrival - latency - t_camera = offset + drift t_camera,
  // in x = t_camera - x0; the values in use as atomics for clock()
  double x0_ = 0.0, sx_ = 0.0, sy_ = 0.0, sxx_ = 0.0, sxy_ = 0.0;
  long fit_n_ = 0;
  std::atomic<double> clock_offset_{0.0}, clock_drift_{0.0};
  std::atomic<long> clock_frames_{0};
  struct Held {  // kEstimated: the frames before the fit, mapped once it exists
    double t_camera = 0.0, t_arrival = 0.0;
    int n = 0;
    std::array<Detection, kMaxDetections> d;
  };
  std::vector<Held> held_;
  std::size_t held_count_ = 0;  // delivery of the newest frame; exposure of the newest detection
  std::array<BallReport, 4> reports_{};
  std::size_t report_head_ = 0, report_count_ = 0;

  int flight_ = 0;             // detected impacts
  double t_impact_;            // of the current flight (NaN: the first)
  double t_impact_sd_;
  bool reported_ = true;       // the flight's first plan report has been sent
  bool break_pending_ = false; // a break whose new window has no fit yet
  estimation::BallEstimate before_break_;
  bool before_valid_ = false;
  estimation::BallEstimate last_fit_;
  bool last_fit_valid_ = false;
  long fits_ = 0, reported_fit_ = -1;
  double last_report_t_ = 0.0;
  int coming_index_ = 0;
  double coming_time_;
  estimation::SpinPrior current_prior_, next_prior_;
  bool next_prior_set_ = false;
  std::optional<estimation::ModelIdentifier> identifier_;
  estimation::PaddleAtImpact coming_paddle_;
  bool coming_paddle_valid_ = false;
  bool model_update_ = false;
  ball::FlightModel<> initial_model_;
  ball::FlightModel<> updated_flight_;
  ball::ReboundModel updated_rebound_;
  PipelineStats stats_;
};

}  // namespace juggler::runtime
