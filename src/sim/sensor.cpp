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

StateSensor::StateSensor(const StateSensorOptions& options) : options_(options), rng_(options.seed) {
  options_.validate();
  pending_.reserve(8);
}

void StateSensor::reset(double, const ball::BallState&) {
  rng_.seed(options_.seed);
  normal_.reset();
  pending_.clear();
}

void StateSensor::on_impact(int j, double t, const ball::BallState& after) {
  BallReport r;
  r.kind = BallReport::Kind::kAfterImpact;
  r.impact = j;
  r.t_impact = t;
  r.t_state = t;
  r.t_deliver = t + options_.latency;
  r.state = after;
  r.has_truth = true;  // a label (sim/sensor.h): the exact state, before the noise
  r.truth = after;
  if (options_.position_sigma > 0 || options_.velocity_sigma > 0) {
    for (int i = 0; i < 3; ++i) r.state.p[i] += options_.position_sigma * normal_(rng_);
    for (int i = 0; i < 3; ++i) r.state.v[i] += options_.velocity_sigma * normal_(rng_);
  }
  r.covariance.setZero();
  r.covariance.topLeftCorner<3, 3>().diagonal().setConstant(options_.position_sigma * options_.position_sigma);
  r.covariance.bottomRightCorner<3, 3>().diagonal().setConstant(options_.velocity_sigma * options_.velocity_sigma);
  pending_.push_back(r);
}

bool StateSensor::poll(double t_now, BallReport& out) {
  auto it = std::min_element(pending_.begin(), pending_.end(),
                             [](const BallReport& a, const BallReport& b) { return a.t_deliver < b.t_deliver; });
  if (it == pending_.end() || it->t_deliver > t_now) return false;
  out = *it;
  pending_.erase(it);
  return true;
}

}  // namespace juggler::sim
