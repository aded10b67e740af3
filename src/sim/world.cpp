// The simulated world's defaults (see include/juggler/sim/world.h).
#include "juggler/sim/world.h"

#include <string>

#include "juggler/core/validate.h"

namespace juggler::sim {

std::shared_ptr<const TrueFlight> make_true_flight(const ball::BallParams& ball) {
  return make_true_flight(ball::make_flight_model(ball));
}

void World::validate() const {
  const Validator v("World");
  v.require(flight != nullptr, "flight", "null", "a true flight model");
  v.require(rebound != nullptr, "rebound", "null", "a true rebound model");
  v.range("ball_radius", ball_radius, 1e-4, 1.0, "a radius in [1e-4, 1] m");
  for (int k = 0; k < 2; ++k) {
    const std::string f = std::string("paddle_radius[") + (k == 0 ? "right" : "left") + "]";
    v.range(f.c_str(), paddle_radius[static_cast<std::size_t>(k)], 1e-3, 1.0, "a radius in [0.001, 1] m");
    const Eigen::Isometry3d& o = paddle_offset[static_cast<std::size_t>(k)];
    const std::string g = std::string("paddle_offset[") + (k == 0 ? "right" : "left") + "]";
    if (!o.matrix().allFinite() || (o.linear().transpose() * o.linear() - Mat3::Identity()).norm() > 1e-9 ||
        o.linear().determinant() < 0.0)
      v.fail(g.c_str(), "expected a finite rigid transform");
  }
  v.range("paddle_delay", paddle_delay, 0.0, 0.2, "a delay in [0, 0.2] s");
  v.finite("floor_height", floor_height, "a finite height (m)");
}

World matching_world(const ball::BallParams& ball, double k_p, double restitution, double paddle_radius) {
  World w;
  w.flight = make_true_flight(ball);
  w.rebound = make_true_rebound(ball::elastic_racket(k_p, restitution, ball));
  w.ball_radius = ball.radius;
  w.paddle_radius = {paddle_radius, paddle_radius};
  return w;
}

}  // namespace juggler::sim
