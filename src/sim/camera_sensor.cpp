// The simulated camera sensor (see include/juggler/sim/camera_sensor.h, docs/perception.md).
#include "juggler/sim/camera_sensor.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "juggler/ball/dopri5.h"
#include "juggler/core/validate.h"

namespace juggler::sim {

runtime::CameraPipelineOptions CameraSensorOptions::pipeline() const {
  runtime::CameraPipelineOptions o;
  o.estimator = estimator;
  o.replan = replan;
  o.replan_period = replan_period;
  o.plan_delay = plan_delay;
  o.spin_prior_sigma = spin_prior_sigma;
  o.impact_window = impact_window;
  o.identification = identification;
  o.planner_ball = planner_ball;
  o.planner_k_p = planner_k_p;
  o.planner_restitution = planner_restitution;
  o.clock.mode = clock;
  if (clock == runtime::CameraClockOptions::Mode::kConfigured) {
    o.clock.offset = camera.clock_offset;
    o.clock.drift = camera.clock_drift;
  }
  o.clock.latency = camera.latency;
  // the frames in flight between exposure and delivery, with room to spare
  const double in_flight = std::ceil(camera.latency * camera.frame_rate) + 4;
  o.frame_queue = static_cast<int>(std::clamp(in_flight, 1.0, 100000.0));
  return o;
}

void CameraSensorOptions::validate() const {
  camera.validate();
  pipeline().validate("CameraSensorOptions");  // the same fields, named as the user set them
}

CameraSensor::CameraSensor(const CameraSensorOptions& options)
    : options_((options.validate(), options)),
      camera_(options.camera),
      pipeline_(std::make_shared<runtime::CameraPipeline>(options.pipeline())) {
  // labels of the exposures a fit may be stamped with (the newest fitted frame trails the
  // newest exposure by the latency and by the suspects held): sized once
  const std::size_t in_flight = static_cast<std::size_t>(std::ceil(options_.camera.latency * options_.camera.frame_rate)) + 4;
  labels_.resize(in_flight + static_cast<std::size_t>(estimation::kMaxPendingFrames) + 8);
  reset(0.0, ball::BallState());
}

void CameraSensor::reset(double t0, const ball::BallState&) {
  camera_.reset(options_.camera.seed);
  label_next_ = label_count_ = 0;
  next_exposure_ = camera_.next_exposure_time(t0);
  true_impacts_ = 0;
  first_report_of_ = 0;
  labels_stats_ = CameraSensorStats();
}

void CameraSensor::observe(const SensorView& view) {
  if (!std::isfinite(view.t) || !std::isfinite(next_exposure_)) return;
  // an exposure is due at this tick (the tick at or after the exposure time)
  if (view.t < next_exposure_ - 1e-9 * camera_.period()) return;
  const double t = view.t;
  CameraFrame f;
  const bool delivered = camera_.expose(t, view.ball.p, view.paddles.data(), 2, nullptr, f);
  next_exposure_ = camera_.next_exposure_time(t + 0.5 * camera_.period());
  // label: the true state at this exposure (never given to the pipeline)
  Label& l = labels_[label_next_];
  l.t = t;
  l.x = view.ball;
  label_next_ = (label_next_ + 1) % labels_.size();
  label_count_ = std::min(label_count_ + 1, labels_.size());
  // What a camera driver does: the frame, with what it saw (nothing when it lost the ball).
  const runtime::Detection d{f.world_p, f.covariance};
  const double t_delivery = delivered ? f.t_delivery : t + options_.camera.latency;
  // the camera stamps the exposure on its own clock; the frame arrives on the simulator's
  const double t_camera = (t - options_.camera.clock_offset) / (1.0 + options_.camera.clock_drift);
  (void)pipeline_->add_camera_frame(t_camera, t_delivery, &d, delivered ? 1 : 0);  // refusals are counted there
}

void CameraSensor::on_impact(int j, double t, const ball::BallState& after) {
  true_impacts_ = j;
  labels_stats_.true_impacts = j;
  true_impact_time_[static_cast<std::size_t>(j) % true_impact_time_.size()] = t;
  true_after_[static_cast<std::size_t>(j) % true_after_.size()] = after;
}

void CameraSensor::on_report(const BallReport& r) {
  // label: the detection of impact j against the truth, at its first report
  const int j = r.impact;
  if (r.kind != BallReport::Kind::kAfterImpact || j < 1 || j <= first_report_of_) return;
  first_report_of_ = j;
  if (j > true_impacts_ || true_impacts_ - j >= static_cast<int>(true_impact_time_.size())) return;
  const double t_true = true_impact_time_[static_cast<std::size_t>(j) % true_impact_time_.size()];
  const double e = std::abs(r.t_impact - t_true);
  CameraSensorStats& s = labels_stats_;
  ++s.matched_impacts;
  s.sum_impact_time_error += e;
  s.max_impact_time_error = std::max(s.max_impact_time_error, e);
  if (r.t_impact_sd > 0) {
    s.max_impact_time_z = std::max(s.max_impact_time_z, e / r.t_impact_sd);
    s.sum_impact_time_z2 += (e / r.t_impact_sd) * (e / r.t_impact_sd);
  }
  s.max_detection_delay = std::max(s.max_detection_delay, r.t_deliver - t_true);
}

CameraSensorStats CameraSensor::stats() const {
  CameraSensorStats s = labels_stats_;
  const runtime::PipelineStats p = pipeline_->stats();
  s.detected_impacts = p.detected_impacts;
  s.false_breaks = p.false_breaks;
  s.after_impact_reports = p.after_impact_reports;
  s.estimate_reports = p.estimate_reports;
  s.frames_fed = p.frames_fed;
  s.frames_rejected = p.frames_rejected;
  s.frames_overflowed = p.frames_overflowed;
  return s;
}

bool CameraSensor::truth(const BallReport& r, ball::BallState& x) const {
  // A flight's first report is the fit at the estimated impact time: the true flight
  // after that impact, there; any other report is a fit at an exposure.
  if (r.kind == BallReport::Kind::kAfterImpact && r.impact >= 1 && r.t_state == r.t_impact)
    return truth_after_impact(r.impact, r.t_state, x);
  return truth_at(r.t_state, x);
}

bool CameraSensor::truth_at(double t, ball::BallState& x) const {
  for (std::size_t i = 0; i < label_count_; ++i) {
    const Label& l = labels_[(label_next_ + labels_.size() - 1 - i) % labels_.size()];
    if (std::abs(l.t - t) <= 1e-9) {
      x = l.x;
      return true;
    }
    if (l.t < t) break;
  }
  return false;
}

bool CameraSensor::truth_after_impact(int j, double t, ball::BallState& x) const {
  if (j < 1 || j > true_impacts_ || true_impacts_ - j >= static_cast<int>(true_after_.size())) return false;
  const std::size_t i = static_cast<std::size_t>(j) % true_after_.size();
  const double span = t - true_impact_time_[i];
  if (!(std::abs(span) <= 0.05)) return false;
  if (span == 0.0) {
    x = true_after_[i];
    return true;
  }
  // the label extends the true post-impact state with the estimator's model (as before:
  // the figures of docs/perception.md)
  return ball::usable(
      ball::integrate_dopri5_fixed(pipeline_->options().estimator.model, true_after_[i], span, 4, x));
}

}  // namespace juggler::sim
