// The camera pipeline (see include/juggler/runtime/camera_pipeline.h, docs/runtime.md).
#include "juggler/runtime/camera_pipeline.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "juggler/ball/dopri5.h"
#include "juggler/core/validate.h"
#include "juggler/juggling/loop.h"

namespace juggler::runtime {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
bool finite_covariance(const Mat3& c) { return c.allFinite(); }
}  // namespace

void CameraClockOptions::validate() const {
  const Validator v("CameraClockOptions");
  v.require(mode == Mode::kShared || mode == Mode::kConfigured || mode == Mode::kEstimated, "mode",
            static_cast<int>(mode), "shared, configured or estimated");
  v.finite("offset", offset, "a finite offset (s)");
  v.range("drift", drift, -0.01, 0.01, "a drift in [-0.01, 0.01] (1e-4: 100 ppm)");
  v.range("latency", latency, 0.0, 1.0, "a latency in [0, 1] s");
  v.require(min_frames >= 2 && min_frames <= 100000, "min_frames", min_frames, "a count in [2, 100000]");
}

void CameraPipelineOptions::validate(const char* owner) const {
  estimator.validate();
  clock.validate();
  const Validator v(owner);
  v.range("replan_period", replan_period, 0.0, 1.0, "a period in [0, 1] s (0: every fitted frame)");
  v.range("plan_delay", plan_delay, 0.0, 1.0, "a delay in [0, 1] s after the impact");
  v.require(std::isfinite(spin_prior_sigma) && spin_prior_sigma > 0 && spin_prior_sigma <= 1000, "spin_prior_sigma",
            spin_prior_sigma, "a standard deviation in (0, 1000] rad/s");
  v.require(std::isfinite(impact_window) && impact_window > 0 && impact_window <= 1, "impact_window", impact_window,
            "a window in (0, 1] s");
  v.require(frame_queue >= 1 && frame_queue <= 100000, "frame_queue", frame_queue, "a capacity in [1, 100000] frames");
  if (identification.enabled) identification.validate();
}

CameraPipeline::CameraPipeline(const CameraPipelineOptions& options)
    : options_((options.validate(), options)),
      estimator_(options.estimator),
      frames_(static_cast<std::size_t>(options.frame_queue)),
      t_impact_(kNaN),
      t_impact_sd_(kNaN),
      coming_time_(kNaN) {
  current_prior_ = options_.estimator.default_spin_prior;
  initial_model_ = options_.estimator.model;
  if (options_.clock.mode == CameraClockOptions::Mode::kEstimated)
    held_.resize(static_cast<std::size_t>(options_.clock.min_frames));
  if (options_.identification.enabled)
    identifier_.emplace(options_.identification, options_.planner_ball, options_.planner_k_p,
                        options_.planner_restitution, options_.estimator.model.gravity);
  reset(0.0, ball::BallState());
}

FrameStatus CameraPipeline::add_frame(double t_exposure, double t_delivery, const Detection* detections, int n) {
  bool ok = std::isfinite(t_exposure) && std::isfinite(t_delivery) && t_delivery >= t_exposure &&
            t_delivery >= last_delivery_ && n >= 0 && n <= kMaxDetections && (n == 0 || detections != nullptr);
  for (int i = 0; ok && i < n; ++i)
    ok = detections[i].world_p.allFinite() && finite_covariance(detections[i].covariance);
  if (!ok) {
    invalid_.fetch_add(1, std::memory_order_relaxed);
    return FrameStatus::kInvalidInput;
  }
  last_delivery_ = t_delivery;
  last_input_.store(t_delivery, std::memory_order_relaxed);
  if (n > 0) last_detection_.store(t_exposure, std::memory_order_relaxed);
  if (n == 0) {  // nothing seen: nothing for the estimator
    empty_.fetch_add(1, std::memory_order_relaxed);
    added_.fetch_add(1, std::memory_order_relaxed);
    return FrameStatus::kOk;
  }
  Frame f;
  f.t_exposure = t_exposure;
  f.t_delivery = t_delivery;
  f.n = n;
  for (int i = 0; i < n; ++i) f.d[static_cast<std::size_t>(i)] = detections[i];
  if (!frames_.push(f)) {
    overflowed_.fetch_add(1, std::memory_order_relaxed);
    return FrameStatus::kQueueFull;
  }
  added_.fetch_add(1, std::memory_order_relaxed);
  return FrameStatus::kOk;
}

FrameStatus CameraPipeline::add_camera_frame(double t_camera, double t_arrival, const Detection* detections, int n) {
  const CameraClockOptions& c = options_.clock;
  if (!std::isfinite(t_camera) || !std::isfinite(t_arrival)) return add_frame(kNaN, t_arrival, detections, n);
  double offset = clock_offset_.load(std::memory_order_relaxed), drift = clock_drift_.load(std::memory_order_relaxed);
  if (c.mode == CameraClockOptions::Mode::kShared) return add_frame(t_camera, t_arrival, detections, n);
  if (c.mode == CameraClockOptions::Mode::kEstimated) {
    // least squares of the arrival, less the nominal latency, against the camera's time
    if (fit_n_ == 0) x0_ = t_camera;
    const double x = t_camera - x0_, y = t_arrival - c.latency - t_camera;
    ++fit_n_;
    sx_ += x, sy_ += y, sxx_ += x * x, sxy_ += x * y;
    const double nf = static_cast<double>(fit_n_), det = nf * sxx_ - sx_ * sx_;
    bool fitted = false;
    if (fit_n_ >= c.min_frames && det > 1e-300) {
      const double d = (nf * sxy_ - sx_ * sy_) / det, o = (sy_ - d * sx_) / nf - d * x0_;
      if (std::isfinite(d) && std::isfinite(o) && std::abs(d) <= 0.01) {
        drift = d, offset = o, fitted = true;
        clock_offset_.store(offset, std::memory_order_relaxed);
        clock_drift_.store(drift, std::memory_order_relaxed);
        clock_frames_.store(fit_n_, std::memory_order_relaxed);
      }
    }
    if (!fitted && held_count_ < held_.size()) {  // before the fit: held (no allocation: sized at construction)
      Held& h = held_[held_count_++];
      h.t_camera = t_camera, h.t_arrival = t_arrival, h.n = std::clamp(n, 0, kMaxDetections);
      for (int i = 0; i < h.n && detections; ++i) h.d[static_cast<std::size_t>(i)] = detections[i];
      return FrameStatus::kOk;
    }
    for (std::size_t i = 0; i < held_count_; ++i) {  // the fit exists: the held frames first, in order
      const Held& h = held_[i];
      (void)add_frame(std::min((1.0 + drift) * h.t_camera + offset, h.t_arrival), h.t_arrival, h.d.data(), h.n);
    }
    held_count_ = 0;
  }
  // never after its arrival (an estimate that is a little off)
  const double t_exposure = std::min((1.0 + drift) * t_camera + offset, t_arrival);
  return add_frame(t_exposure, t_arrival, detections, n);
}

ClockEstimate CameraPipeline::clock() const {
  ClockEstimate e;
  e.mode = options_.clock.mode;
  e.offset = clock_offset_.load(std::memory_order_relaxed);
  e.drift = clock_drift_.load(std::memory_order_relaxed);
  e.frames = clock_frames_.load(std::memory_order_relaxed);
  e.fitted = e.mode == CameraClockOptions::Mode::kEstimated && e.frames >= options_.clock.min_frames;
  return e;
}

PipelineStats CameraPipeline::stats() const {
  PipelineStats s = stats_;
  s.frames_added = added_.load(std::memory_order_relaxed);
  s.frames_empty = empty_.load(std::memory_order_relaxed);
  s.frames_overflowed = overflowed_.load(std::memory_order_relaxed);
  s.frames_invalid = invalid_.load(std::memory_order_relaxed);
  return s;
}

void CameraPipeline::reset(double t0, const ball::BallState& initial) {
  estimator_.reset();
  // The first flight's spin prior: the initial spin, which the loop is started from.
  current_prior_ = options_.estimator.default_spin_prior;
  if (initial.w.allFinite()) {
    estimation::SpinPrior first;
    first.mean = initial.w;
    first.covariance = Mat3::Identity() * (options_.spin_prior_sigma * options_.spin_prior_sigma);
    if (usable(estimator_.set_spin_prior(first))) current_prior_ = first;
  }
  frames_.clear();
  last_delivery_ = -1e300;
  last_input_ = t0;  // the watchdogs count from the start
  last_detection_ = t0;
  x0_ = sx_ = sy_ = sxx_ = sxy_ = 0.0;
  fit_n_ = 0;
  clock_offset_ = options_.clock.offset;
  clock_drift_ = options_.clock.drift;
  clock_frames_ = 0;
  held_count_ = 0;
  added_ = 0;
  empty_ = 0;
  overflowed_ = 0;
  invalid_ = 0;
  report_head_ = report_count_ = 0;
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
  stats_ = PipelineStats();
  coming_paddle_valid_ = false;
  model_update_ = false;
  if (identifier_) {
    identifier_->reset(t0, initial.w);
    options_.estimator.model = initial_model_;  // the estimator starts from its own model again
    (void)estimator_.set_model(initial_model_);
  }
}

void CameraPipeline::on_plan(const juggling::ImpactRecord& record) {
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

bool CameraPipeline::poll(double t_now, BallReport& out) {
  // frames due now, one at a time, until one gives a report (the executive acts on it,
  // on_plan, before the next frame is fitted)
  while (report_count_ == 0) {
    const Frame* f = frames_.front();
    if (!f || !(f->t_delivery <= t_now)) break;
    const Frame frame = *f;
    frames_.pop();
    process(frame);
  }
  if (report_count_ == 0) return false;
  out = reports_[report_head_];
  report_head_ = (report_head_ + 1) % reports_.size();
  --report_count_;
  return true;
}

int CameraPipeline::choose_detection(const Frame& f) {
  if (f.n <= 1) return 0;
  stats_.extra_detections += f.n - 1;
  ball::BallState x;
  if (!estimator_.has_estimate() || !usable(estimator_.state_at(f.t_exposure, x, nullptr))) return 0;
  int best = 0;
  double d_best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < f.n; ++i) {
    const double d = (f.d[static_cast<std::size_t>(i)].world_p - x.p).squaredNorm();
    if (d < d_best) d_best = d, best = i;
  }
  return best;
}

void CameraPipeline::process(const Frame& f) {
  const Detection& d = f.d[static_cast<std::size_t>(choose_detection(f))];
  last_fit_valid_ = estimator_.has_estimate();
  if (last_fit_valid_) last_fit_ = estimator_.estimate();
  ++stats_.frames_fed;
  const estimation::EstimatorStatus s = estimator_.update(f.t_exposure, d.world_p, d.covariance);
  if (is_failure(s)) {
    ++stats_.frames_rejected;
    return;
  }
  if (identifier_) identifier_->add_frame(f.t_exposure, d.world_p, d.covariance);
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

double CameraPipeline::estimate_impact_time(double& sd) const {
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

void CameraPipeline::on_break() {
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
}

void CameraPipeline::maybe_report(double t_deliver) {
  if (break_pending_ || !estimator_.has_estimate()) return;
  if (!reported_) {
    // the flight's first plan: the first fit (replan on), or the fit plan_delay after the
    // impact (replan off)
    if (!options_.replan && t_deliver < t_impact_ + options_.plan_delay - 1e-9) return;
    push(BallReport::Kind::kAfterImpact, t_deliver);
    reported_ = true;
    ++stats_.after_impact_reports;
    return;
  }
  if (!options_.replan || fits_ == reported_fit_) return;
  // nothing to re-plan once the coming impact's time has passed
  if (coming_index_ == flight_ + 1 && std::isfinite(coming_time_) && t_deliver >= coming_time_) return;
  if (t_deliver - last_report_t_ < options_.replan_period - 1e-9) return;
  push(BallReport::Kind::kEstimate, t_deliver);
  ++stats_.estimate_reports;
}

bool CameraPipeline::take_model_update(ball::FlightModel<>& flight, ball::ReboundModel& rebound) {
  if (!model_update_) return false;
  model_update_ = false;
  flight = updated_flight_;
  rebound = updated_rebound_;
  return true;
}

const estimation::ModelEstimate* CameraPipeline::identification() const {
  return identifier_ ? &identifier_->estimate() : nullptr;
}

void CameraPipeline::push(BallReport::Kind kind, double t_deliver) {
  if (report_count_ == reports_.size()) {  // poll() not called: counted, never silent
    ++stats_.reports_overflowed;
    return;
  }
  const estimation::BallEstimate& e = estimator_.estimate();
  BallReport& r = reports_[(report_head_ + report_count_) % reports_.size()];
  r = BallReport();
  r.kind = kind;
  r.impact = flight_;
  r.t_impact = std::isfinite(t_impact_) ? t_impact_ : 0.0;
  r.t_impact_sd = t_impact_sd_;
  r.t_state = e.t;
  r.t_deliver = t_deliver;
  r.state = e.state;
  r.covariance = e.covariance.topLeftCorner<6, 6>();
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
  }
  ++report_count_;
  reported_fit_ = fits_;
  last_report_t_ = t_deliver;
}

}  // namespace juggler::runtime
