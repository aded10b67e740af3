// The camera sensor (see include/juggler/sim/camera_sensor.h, docs/perception.md).
#include "juggler/sim/camera_sensor.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "juggler/ball/dopri5.h"
#include "juggler/core/validate.h"
#include "juggler/juggling/loop.h"

namespace juggler::sim {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

void CameraSensorOptions::validate() const {
  camera.validate();
  estimator.validate();
  const Validator v("CameraSensorOptions");
  v.range("replan_period", replan_period, 0.0, 1.0, "a period in [0, 1] s (0: every fitted frame)");
  v.range("plan_delay", plan_delay, 0.0, 1.0, "a delay in [0, 1] s after the impact");
  v.require(std::isfinite(spin_prior_sigma) && spin_prior_sigma > 0 && spin_prior_sigma <= 1000, "spin_prior_sigma",
            spin_prior_sigma, "a standard deviation in (0, 1000] rad/s");
  v.require(std::isfinite(impact_window) && impact_window > 0 && impact_window <= 1, "impact_window", impact_window,
            "a window in (0, 1] s");
  if (identification.enabled) identification.validate();
}

CameraSensor::CameraSensor(const CameraSensorOptions& options)
    : options_((options.validate(), options)),
      camera_(options.camera),
      estimator_(options.estimator),
      t_impact_(kNaN),
      t_impact_sd_(kNaN),
      coming_time_(kNaN) {
  // Frames in flight between exposure and delivery, and the labels of the exposures a
  // fit may be stamped with (the newest fitted frame trails the newest exposure by the
  // latency and by the suspects held): sized once.
  const double rate = options_.camera.frame_rate;
  const std::size_t in_flight = static_cast<std::size_t>(std::ceil(options_.camera.latency * rate)) + 4;
  frames_.resize(in_flight);
  labels_.resize(in_flight + static_cast<std::size_t>(estimation::kMaxPendingFrames) + 8);
  current_prior_ = options_.estimator.default_spin_prior;
  initial_model_ = options_.estimator.model;
  if (options_.identification.enabled)
    identifier_.emplace(options_.identification, options_.planner_ball, options_.planner_k_p,
                        options_.planner_restitution, options_.estimator.model.gravity);
  reset(0.0, ball::BallState());
}

void CameraSensor::reset(double t0, const ball::BallState& initial) {
  camera_.reset(options_.camera.seed);
  estimator_.reset();
  // The first flight's spin prior: the initial spin, which the loop is started from (the
  // loop knows the initial state; no later flight's truth enters).
  current_prior_ = options_.estimator.default_spin_prior;
  if (initial.w.allFinite()) {
    estimation::SpinPrior first;
    first.mean = initial.w;
    first.covariance = Mat3::Identity() * (options_.spin_prior_sigma * options_.spin_prior_sigma);
    if (usable(estimator_.set_spin_prior(first))) current_prior_ = first;
  }
  frame_head_ = frame_count_ = 0;
  label_next_ = label_count_ = 0;
  report_head_ = report_count_ = 0;
  next_exposure_ = camera_.next_exposure_time(t0);
  flight_ = 0;
  t_impact_ = t_impact_sd_ = kNaN;
  reported_ = true;  // the first flight: the loop was started from the initial state
  break_pending_ = false;
  before_valid_ = last_fit_valid_ = false;
  fits_ = 0;
  reported_fit_ = -1;
  last_report_t_ = -std::numeric_limits<double>::infinity();
  coming_index_ = 0;
  coming_time_ = kNaN;
  next_prior_set_ = false;
  true_impacts_ = 0;
  stats_ = CameraSensorStats();
  coming_paddle_valid_ = false;
  model_update_ = false;
  if (identifier_) {
    identifier_->reset(t0, initial.w);
    // the estimator starts from its own model again
    options_.estimator.model = initial_model_;
    (void)estimator_.set_model(initial_model_);
  }
}

void CameraSensor::observe(const SensorView& view) {
  if (!std::isfinite(view.t) || !std::isfinite(next_exposure_)) return;
  // an exposure is due at this tick (the tick at or after the exposure time)
  if (view.t < next_exposure_ - 1e-9 * camera_.period()) return;
  const double t = view.t;
  CameraFrame f;
  const bool delivered = camera_.expose(t, view.ball.p, view.paddles.data(), 2, nullptr, f);
  next_exposure_ = camera_.next_exposure_time(t + 0.5 * camera_.period());
  // label: the true state at this exposure (never fed to the estimator)
  Label& l = labels_[label_next_];
  l.t = t;
  l.x = view.ball;
  label_next_ = (label_next_ + 1) % labels_.size();
  label_count_ = std::min(label_count_ + 1, labels_.size());
  if (!delivered) return;
  if (frame_count_ == frames_.size()) {  // cannot happen with the ring's size; keep the newest
    frame_head_ = (frame_head_ + 1) % frames_.size();
    --frame_count_;
  }
  frames_[(frame_head_ + frame_count_) % frames_.size()] = f;
  ++frame_count_;
}

void CameraSensor::on_impact(int j, double t, const ball::BallState& after) {
  // a label only: detection statistics (CameraSensorStats) and the reports' truth, never
  // a reported state
  true_impacts_ = j;
  stats_.true_impacts = j;
  true_impact_time_[static_cast<std::size_t>(j) % true_impact_time_.size()] = t;
  true_after_[static_cast<std::size_t>(j) % true_after_.size()] = after;
}

void CameraSensor::on_plan(const juggling::ImpactRecord& record) {
  coming_index_ = record.index;
  coming_time_ = record.planned_time;
  if (identifier_ && record.index == flight_ + 1) {
    // the paddle at the coming impact as planned: the contact point's velocity
    const batting::ImpactPlan& pl = record.plan;
    const Vec3 contact = pl.p_imp - options_.planner_ball.radius * pl.normal;
    coming_paddle_.world_R_paddle = pl.world_R_paddle;
    coming_paddle_.world_v_contact = pl.world_v_paddle + pl.world_w_paddle.cross(contact - pl.world_p_paddle);
    coming_paddle_.w_minus = pl.w_minus;
    coming_paddle_.w_plus = pl.w_plus;
    coming_paddle_valid_ = true;
  }
  if (record.index != flight_ + 1 || !record.plan.w_plus.allFinite()) return;
  // the spin after the coming impact, as the plan predicts it: the next window's prior
  next_prior_.mean = record.plan.w_plus;
  next_prior_.covariance = Mat3::Identity() * (options_.spin_prior_sigma * options_.spin_prior_sigma);
  next_prior_set_ = usable(estimator_.set_next_spin_prior(next_prior_));
}

bool CameraSensor::poll(double t_now, BallReport& out) {
  if (report_count_ == 0) {
    while (frame_count_ > 0 && frames_[frame_head_].t_delivery <= t_now && report_count_ == 0) {
      const CameraFrame f = frames_[frame_head_];
      frame_head_ = (frame_head_ + 1) % frames_.size();
      --frame_count_;
      process(f);
    }
  }
  if (report_count_ == 0) return false;
  out = reports_[report_head_];
  report_head_ = (report_head_ + 1) % reports_.size();
  --report_count_;
  return true;
}

void CameraSensor::process(const CameraFrame& f) {
  last_fit_valid_ = estimator_.has_estimate();
  if (last_fit_valid_) last_fit_ = estimator_.estimate();
  ++stats_.frames_fed;
  const estimation::EstimatorStatus s = estimator_.update(f.t_exposure, f.world_p, f.covariance);
  if (is_failure(s)) {
    ++stats_.frames_rejected;
    return;
  }
  if (identifier_) identifier_->add_frame(f.t_exposure, f.world_p, f.covariance);
  if (estimator_.new_window()) {
    before_valid_ = last_fit_valid_;
    if (before_valid_) before_break_ = last_fit_;
    break_pending_ = true;
  }
  // Fitted: kOk or kNotConverged with an estimate (kOk without one: still collecting).
  const bool fitted = (s == estimation::EstimatorStatus::kOk || s == estimation::EstimatorStatus::kNotConverged) &&
                      estimator_.has_estimate();
  if (fitted) ++fits_;
  if (break_pending_ && estimator_.has_estimate() && fitted) on_break();
  if (fitted) maybe_report(f.t_delivery);
}

double CameraSensor::estimate_impact_time(double& sd) const {
  const double lo = estimator_.last_break_before(), hi = estimator_.last_break_after();
  sd = kNaN;
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo)) return hi;
  sd = (hi - lo) / std::sqrt(12.0);  // uniform between the bracketing frames
  if (!before_valid_) return 0.5 * (lo + hi);
  // Where the two fitted flights meet: the previous flight forward from its last fit,
  // the new one backward (state_at). Gauss-Newton on the time of closest approach in the
  // metric of the two position covariances (the new fit's, early, is wide along its own
  // velocity error).
  const ball::FlightModel<>& model = options_.estimator.model;
  const estimation::BallEstimate& a = before_break_;
  double t = 0.5 * (lo + hi);
  for (int it = 0; it < 6; ++it) {
    ball::BallState xa, xb;
    const double span = t - a.t;
    const int steps = std::max(1, static_cast<int>(std::ceil(std::abs(span) / 0.002)));
    if (span != 0.0 && !ball::usable(ball::integrate_dopri5_fixed(model, a.state, span, steps, xa))) break;
    if (span == 0.0) xa = a.state;
    estimation::Mat9 Pb;
    if (!usable(estimator_.state_at(t, xb, &Pb))) break;
    const Mat3 Pa = a.covariance.topLeftCorner<3, 3>() + span * span * a.covariance.block<3, 3>(3, 3);
    const Mat3 S = Pa + Pb.topLeftCorner<3, 3>() + Mat3::Identity() * 1e-12;
    const Eigen::LDLT<Mat3> ldlt(S);
    const Vec3 d = xa.p - xb.p, dv = xa.v - xb.v;
    const Vec3 Wdv = ldlt.solve(dv);
    const double den = dv.dot(Wdv);
    if (!(den > 0) || !std::isfinite(den)) break;
    const double step = -d.dot(Wdv) / den;
    // the crossing time's sd: the position difference's covariance S seen along the
    // relative velocity (the Gauss-Newton normal "matrix" dv^T S^-1 dv)
    sd = 1.0 / std::sqrt(den);
    t = std::clamp(t + step, lo, hi);
    if (std::abs(step) < 1e-7) break;
  }
  return t;
}

void CameraSensor::on_break() {
  break_pending_ = false;
  double sd_i = kNaN;
  const double t_i = estimate_impact_time(sd_i);
  // Is it the impact the loop planned? (The loop's plan, not the world's truth.)
  const bool planned = coming_index_ == flight_ + 1 && std::isfinite(coming_time_);
  if (planned && !(std::abs(t_i - coming_time_) <= options_.impact_window)) {
    // A false break (an outlier run, a poor early window): the flight goes on. The
    // estimator keeps the new window; give it this flight's prior again, and the next
    // flight's prior back.
    ++stats_.false_breaks;
    if (usable(estimator_.set_spin_prior(current_prior_))) (void)estimator_.refit();
    if (next_prior_set_) (void)estimator_.set_next_spin_prior(next_prior_);
    return;
  }
  ++flight_;
  ++stats_.detected_impacts;
  t_impact_ = t_i;
  t_impact_sd_ = sd_i;
  if (identifier_) {
    // the flight that ended, the impact before it; the planner's model within the safeguards
    estimation::PaddleAtImpact paddle = coming_paddle_;
    if (!coming_paddle_valid_) paddle.world_R_paddle(0, 0) = kNaN;  // unknown: the impact is not used
    identifier_->end_flight(t_i, paddle);
    coming_paddle_valid_ = false;
    if (options_.identification.update_model && identifier_->take_update(updated_flight_, updated_rebound_)) {
      // the estimator fits the next frames with the new model; the loop takes it at its next report
      if (usable(estimator_.set_model(updated_flight_))) options_.estimator.model = updated_flight_;
      model_update_ = true;
    }
  }
  reported_ = false;
  reported_fit_ = -1;
  current_prior_ = next_prior_set_ ? next_prior_ : options_.estimator.default_spin_prior;
  next_prior_set_ = false;
  // label: the detection against the simulator's truth
  if (flight_ <= true_impacts_ && true_impacts_ - flight_ < static_cast<int>(true_impact_time_.size())) {
    const double e = std::abs(t_i - true_impact_time_[static_cast<std::size_t>(flight_) % true_impact_time_.size()]);
    ++stats_.matched_impacts;
    stats_.sum_impact_time_error += e;
    stats_.max_impact_time_error = std::max(stats_.max_impact_time_error, e);
    if (sd_i > 0) {
      stats_.max_impact_time_z = std::max(stats_.max_impact_time_z, e / sd_i);
      stats_.sum_impact_time_z2 += (e / sd_i) * (e / sd_i);
    }
  }
}

void CameraSensor::maybe_report(double t_deliver) {
  if (break_pending_ || !estimator_.has_estimate()) return;
  if (!reported_) {
    // the flight's first plan: the first fit (replan on), or the fit plan_delay after the
    // impact (replan off)
    if (!options_.replan && t_deliver < t_impact_ + options_.plan_delay - 1e-9) return;
    push(BallReport::Kind::kAfterImpact, t_deliver);
    reported_ = true;
    ++stats_.after_impact_reports;
    if (flight_ <= true_impacts_ && true_impacts_ - flight_ < static_cast<int>(true_impact_time_.size()))
      stats_.max_detection_delay =
          std::max(stats_.max_detection_delay,
                   t_deliver - true_impact_time_[static_cast<std::size_t>(flight_) % true_impact_time_.size()]);
    return;
  }
  if (!options_.replan || fits_ == reported_fit_) return;
  // nothing to re-plan once the coming impact's time has passed
  if (coming_index_ == flight_ + 1 && std::isfinite(coming_time_) && t_deliver >= coming_time_) return;
  if (t_deliver - last_report_t_ < options_.replan_period - 1e-9) return;
  push(BallReport::Kind::kEstimate, t_deliver);
  ++stats_.estimate_reports;
}

bool CameraSensor::take_model_update(ball::FlightModel<>& flight, ball::ReboundModel& rebound) {
  if (!model_update_) return false;
  model_update_ = false;
  flight = updated_flight_;
  rebound = updated_rebound_;
  return true;
}

const estimation::ModelEstimate* CameraSensor::identification() const {
  return identifier_ ? &identifier_->estimate() : nullptr;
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

bool CameraSensor::truth_after_impact(double t, ball::BallState& x) const {
  // label: the true flight after the detected impact (flight_), extended to t
  if (flight_ < 1 || flight_ > true_impacts_ || true_impacts_ - flight_ >= static_cast<int>(true_after_.size()))
    return false;
  const std::size_t i = static_cast<std::size_t>(flight_) % true_after_.size();
  const double span = t - true_impact_time_[i];
  if (!(std::abs(span) <= 0.05)) return false;
  if (span == 0.0) {
    x = true_after_[i];
    return true;
  }
  return ball::usable(ball::integrate_dopri5_fixed(options_.estimator.model, true_after_[i], span, 4, x));
}

void CameraSensor::push(BallReport::Kind kind, double t_deliver) {
  if (report_count_ == reports_.size()) return;  // the simulator polls every tick: cannot fill
  const estimation::BallEstimate& e = estimator_.estimate();
  BallReport& r = reports_[(report_head_ + report_count_) % reports_.size()];
  r = BallReport();
  r.kind = kind;
  r.impact = flight_;
  r.t_impact = std::isfinite(t_impact_) ? t_impact_ : 0.0;
  r.t_state = e.t;
  r.t_deliver = t_deliver;
  r.state = e.state;
  r.covariance = e.covariance.topLeftCorner<6, 6>();
  r.has_truth = truth_at(e.t, r.truth);
  // A flight's first plan gets the new flight's fit at the estimated impact time: the loop
  // takes the planned impact's ball position from the state it is given ("the location
  // of impact j", docs/model.md section 7), so the state must be at the impact, not
  // tens of milliseconds into the flight (the targets would walk along the throws).
  ball::BallState xi;
  estimation::Mat9 Pi;
  if (kind == BallReport::Kind::kAfterImpact && std::isfinite(t_impact_) &&
      usable(estimator_.state_at(t_impact_, xi, &Pi))) {
    r.t_state = t_impact_;
    r.state = xi;
    r.covariance = Pi.topLeftCorner<6, 6>();
    r.has_truth = truth_after_impact(t_impact_, r.truth);
  }
  ++report_count_;
  reported_fit_ = fits_;
  last_report_t_ = t_deliver;
}

}  // namespace juggler::sim
