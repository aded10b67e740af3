#pragma once
// The simulated world (docs/architecture.md, "Composition"): the true ball flight, the
// true rubber of each paddle, the paddle geometry, the floor. It is not the planner's
// model: a world may differ from what the impact solver plans with (model mismatch).
//
// The world's true models sit behind two small interfaces, called once per flight
// segment (one tick, or up to a contact) and once per impact, never per integration
// step, so that the simulator is compiled once for any ball and rubber:
//
//   sim::World world = sim::matching_world(ball, k_p, e, paddle_radius);   // the planner's own numbers
//   world.flight = sim::make_true_flight(my_flight_model);                  // any ball::FlightModel<Coeffs>
//   world.rebound = sim::make_true_rebound(my_rubber_right, my_rubber_left);// any rebound type
#include <array>
#include <memory>
#include <utility>

#include <Eigen/Geometry>

#include <juggler/ball/aerodynamics.h>
#include <juggler/ball/dopri5.h>
#include <juggler/ball/events.h>
#include <juggler/ball/params.h>
#include <juggler/ball/rebound.h>
#include <juggler/core/types.h>

namespace juggler::sim {

/// The simulator's contact geometry during one flight segment: three event functions,
/// the floor and the two paddle planes (each is the signed clearance, falling at a touch).
struct ContactEvents {
  const void* context = nullptr;
  Eigen::Vector3d (*values)(const void* context, double t, const ball::BallState& x) = nullptr;
};

/// The true ball flight.
class TrueFlight {
 public:
  virtual ~TrueFlight() = default;
  /// Integrates x0 from t0 over dt (> 0), stopping at the first event of `events`
  /// (adaptive Dormand-Prince with event location, options as given).
  virtual ball::FlightResult fly(const ball::BallState& x0, double t0, double dt, const ball::Dopri5Options& options,
                                 const ContactEvents& events) const = 0;
};

/// TrueFlight for any flight model (ball::FlightModel<Coeffs>: the user's aerodynamics).
template <typename Model>
class FlightOf final : public TrueFlight {
 public:
  explicit FlightOf(Model model) : model_(std::move(model)) {}
  const Model& model() const { return model_; }
  ball::FlightResult fly(const ball::BallState& x0, double t0, double dt, const ball::Dopri5Options& options,
                         const ContactEvents& events) const override {
    const auto g = [&events](double t, const ball::BallState& x) { return events.values(events.context, t, x); };
    const auto ev = ball::make_events<3>(
        g, {ball::EventDirection::kFalling, ball::EventDirection::kFalling, ball::EventDirection::kFalling});
    return ball::integrate_dopri5(model_, x0, t0, dt, options, ev);
  }

 private:
  Model model_;
};
template <typename Model>
std::shared_ptr<const TrueFlight> make_true_flight(Model model) {
  return std::make_shared<const FlightOf<Model>>(std::move(model));
}
/// The default: constant coefficients (compiled once in the library).
std::shared_ptr<const TrueFlight> make_true_flight(const ball::BallParams& ball);

/// The true rubber of the two paddles.
class TrueRebound {
 public:
  virtual ~TrueRebound() = default;
  /// The reset map of paddle k (0 right, 1 left): (R, v_contact, v-, w-) -> (v+, w+).
  virtual ball::PostImpact apply(int paddle, const Mat3& world_R_paddle, const Vec3& world_v_contact,
                                 const Vec3& v_minus, const Vec3& w_minus) const = 0;
};

/// TrueRebound for any rebound type with apply(R, v_c, v-, w-) (ball::ReboundModel or the
/// user's own), one per paddle.
template <typename Rebound>
class ReboundOf final : public TrueRebound {
 public:
  ReboundOf(Rebound right, Rebound left) : rebound_{{std::move(right), std::move(left)}} {}
  const Rebound& rebound(int k) const { return rebound_[static_cast<std::size_t>(k)]; }
  ball::PostImpact apply(int paddle, const Mat3& R, const Vec3& v_c, const Vec3& v_minus,
                         const Vec3& w_minus) const override {
    const auto out = rebound_[static_cast<std::size_t>(paddle)].apply(R, v_c, v_minus, w_minus);
    return ball::PostImpact{out.v, out.w};
  }

 private:
  std::array<Rebound, 2> rebound_;
};
template <typename Rebound>
std::shared_ptr<const TrueRebound> make_true_rebound(Rebound right, Rebound left) {
  return std::make_shared<const ReboundOf<Rebound>>(std::move(right), std::move(left));
}
template <typename Rebound>
std::shared_ptr<const TrueRebound> make_true_rebound(const Rebound& both) {
  return make_true_rebound(both, both);
}

struct World {
  std::shared_ptr<const TrueFlight> flight;
  std::shared_ptr<const TrueRebound> rebound;
  double ball_radius = 0.02;                             ///< m: contact geometry
  std::array<double, 2> paddle_radius{{0.15, 0.15}};     ///< m: disk radius of each paddle
  /// The true surface frame of each paddle in its commanded frame (a calibration error
  /// of the paddle on the hand; identity: none).
  std::array<Eigen::Isometry3d, 2> paddle_offset{{Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()}};
  /// The real paddle motion lags the commanded one by this (s, >= 0).
  double paddle_delay = 0.0;
  double floor_height = -0.6;                            ///< m: the ball centre at floor + radius is a drop
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// A world whose ball and rubber are the planner's: the ball, the elastic racket
/// (k_p, e) on both paddles, disks of `paddle_radius`.
World matching_world(const ball::BallParams& ball, double k_p = 1.9e-3, double restitution = 0.8,
                     double paddle_radius = 0.15);

}  // namespace juggler::sim
