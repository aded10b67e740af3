#pragma once
// Event functions for the adaptive flight integrator: the integration stops where a
// user function g(t, state) changes sign (located on the dense output to a time
// tolerance, default 1e-12 s).
//
//   auto floor = make_event([](double, const BallState& x) { return x.p.z() - 0.02; },
//                           EventDirection::kFalling);
//   auto both  = make_events<2>([&](double t, const BallState& x) {
//                  return Eigen::Vector2d(x.p.z() - r, paddle_gap(t, x)); },
//                  {EventDirection::kFalling, EventDirection::kFalling});
//
// Direction is taken along the integration: `falling` means g goes from > 0 to <= 0 as
// the integrator advances (forward or backward in time). A component whose value is
// exactly 0 at the start of a step does not trigger in that step, so a flight restarted
// at an event does not stop again at its first point.
#include <array>
#include <type_traits>
#include <utility>

#include <Eigen/Core>

#include <juggler/ball/state.h>

namespace juggler::ball {

enum class EventDirection : int { kFalling = -1, kAny = 0, kRising = 1 };

/// No events (the default): compiled out of the integrator.
struct NoEvents {
  static constexpr int size = 0;
};

/// K event functions: g(t, const BallState&) returns double (K = 1) or
/// Eigen::Matrix<double, K, 1>; one direction per component.
template <int K, typename G>
struct EventSet {
  static_assert(K >= 1, "EventSet needs at least one component");
  static constexpr int size = K;
  using Values = Eigen::Matrix<double, K, 1>;
  G g;
  std::array<EventDirection, K> direction{};

  Values values(double t, const BallState& x) const {
    using R = std::decay_t<decltype(g(t, x))>;
    if constexpr (std::is_arithmetic_v<R>) {
      static_assert(K == 1, "a scalar event function needs K = 1");
      Values r;
      r[0] = static_cast<double>(g(t, x));
      return r;
    } else {
      return Values(g(t, x));
    }
  }
};

template <typename G>
EventSet<1, std::decay_t<G>> make_event(G&& g, EventDirection direction = EventDirection::kAny) {
  return EventSet<1, std::decay_t<G>>{std::forward<G>(g), {direction}};
}
template <int K, typename G>
EventSet<K, std::decay_t<G>> make_events(G&& g, const std::array<EventDirection, K>& direction) {
  return EventSet<K, std::decay_t<G>>{std::forward<G>(g), direction};
}

/// Signed clearance between the ball sphere and a fixed plane: n . (p - point) - radius
/// (n unit). Zero when the ball touches the plane from the side n points to.
struct PlaneClearance {
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
  double radius = 0.0;
  double operator()(double, const BallState& x) const { return normal.dot(x.p - point) - radius; }
};

/// "The ball touches the plane", approached from the normal's side (falling clearance).
inline EventSet<1, PlaneClearance> plane_contact_event(const Vec3& point, const Vec3& unit_normal,
                                                       double ball_radius) {
  return make_event(PlaneClearance{point, unit_normal, ball_radius}, EventDirection::kFalling);
}

}  // namespace juggler::ball
