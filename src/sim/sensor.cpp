// The idealised post-impact state sensor (see include/juggler/sim/sensor.h).
#include "juggler/sim/sensor.h"

#include <algorithm>

#include "juggler/core/validate.h"

namespace juggler::sim {

void StateSensorOptions::validate() const {
  const Validator v("StateSensorOptions");
  v.range("position_sigma", position_sigma, 0.0, 0.1, "a value in [0, 0.1] m");
  v.range("velocity_sigma", velocity_sigma, 0.0, 1.0, "a value in [0, 1] m/s");
  v.range("latency", latency, 0.0, 0.2, "a value in [0, 0.2] s");
}

StateSensor::StateSensor(const StateSensorOptions& options)
    : options_(options), queue_(std::make_shared<runtime::ReportQueue>()), rng_(options.seed) {
  options_.validate();
}

void StateSensor::reset(double, const ball::BallState&) {
  rng_.seed(options_.seed);
  normal_.reset();
  after_index_.fill(0);
}

void StateSensor::on_impact(int j, double t, const ball::BallState& after) {
  BallReport r;
  r.kind = BallReport::Kind::kAfterImpact;
  r.impact = j;
  r.t_impact = t;
  r.t_impact_sd = 0.0;
  r.t_state = t;
  r.t_deliver = t + options_.latency;
  r.state = after;
  after_[static_cast<std::size_t>(j) % after_.size()] = after;  // a label: the exact state, before the noise
  after_index_[static_cast<std::size_t>(j) % after_.size()] = j;
  if (options_.position_sigma > 0 || options_.velocity_sigma > 0) {
    for (int i = 0; i < 3; ++i) r.state.p[i] += options_.position_sigma * normal_(rng_);
    for (int i = 0; i < 3; ++i) r.state.v[i] += options_.velocity_sigma * normal_(rng_);
  }
  r.covariance.setZero();
  r.covariance.topLeftCorner<3, 3>().diagonal().setConstant(options_.position_sigma * options_.position_sigma);
  r.covariance.bottomRightCorner<3, 3>().diagonal().setConstant(options_.velocity_sigma * options_.velocity_sigma);
  (void)queue_->push(r);  // a full queue is counted by the queue (ReportQueue::overflows)
}

bool StateSensor::truth(const BallReport& report, ball::BallState& x) const {
  const std::size_t i = static_cast<std::size_t>(report.impact) % after_.size();
  if (report.impact < 1 || after_index_[i] != report.impact) return false;
  x = after_[i];
  return true;
}

}  // namespace juggler::sim
