// The juggling loop's compiled parts: configuration checks, the default planner's
// re-plan and the default instantiation (see include/juggler/juggling/juggler.h).
#include "juggler/juggling/juggler.h"

#include <string>

#include "juggler/core/so3.h"
#include "juggler/core/validate.h"

namespace juggler::juggling {

std::array<planning::MotionState, 2> default_rest() {
  std::array<planning::MotionState, 2> r;
  r[kRight].position = Vec3(0.0, 0.0, -0.1);
  r[kLeft].position = Vec3(0.7, 0.0, -0.1);
  return r;
}

void JugglerConfig::validate() const {
  schedule.validate();
  const Validator v("JugglerConfig");
  // The loop follows one ball (docs/patterns.md): a pattern of several balls compiles
  // (juggling/siteswap.h) but is refused here until the loop juggles several.
  if (const auto& p = schedule.pattern; p && p->balls > 1) {
    const std::string what = "1: pattern '" + p->name + "' juggles " + std::to_string(p->balls) +
                             " balls, and this loop juggles one (several balls need the multi-ball loop, "
                             "docs/patterns.md)";
    v.fail("schedule.pattern.balls", p->balls, what.c_str());
  }
  for (int k = 0; k < 2; ++k) {
    const auto& s = rest[static_cast<std::size_t>(k)];
    const std::string f = std::string("rest[") + paddle_name(k) + "]";
    if (!s.position.allFinite() || !s.rotation.allFinite()) v.fail(f.c_str(), "not finite");
    if (!juggler::is_rotation<double>(s.rotation, 1e-9)) v.fail((f + ".rotation").c_str(), "not a rotation");
    if (s.linear_velocity.norm() != 0.0 || s.angular_velocity.norm() != 0.0)
      v.fail(f.c_str(), "a rest pose has zero twist");
  }
  v.range("commit_time", commit_time, 0.0, 1.0, "a time in [0, 1] s before the impact");
  v.range("min_lead_time", min_lead_time, 0.0, 1.0, "a time in [0, 1] s");
  v.require(history >= 2 && history <= 1000000, "history", history, "an integer in [2, 1e6]");
}

planning::SegmentResult MinAccelPlanner::replan(planning::PaddleTrajectory& traj, double t,
                                                const planning::MotionState& goal, double duration) const {
  planning::MotionSample now;
  planning::SegmentResult r;
  const planning::PlanStatus s = traj.sample(t, now);
  if (!planning::usable(s)) {
    r.status = s;
    return r;
  }
  planning::MotionState from;
  from.position = now.position;
  from.rotation = now.rotation;
  from.linear_velocity = now.linear_velocity;
  from.angular_velocity = now.angular_velocity;
  const planning::PlanStatus reset = traj.reset(t, from, options.orthonormal_tolerance);
  if (reset != planning::PlanStatus::kOk) {
    r.status = reset;
    return r;
  }
  return traj.append(goal, duration, options);
}

template class BasicJuggler<>;

Juggler make_default_juggler(const JugglerConfig& config, const batting::ImpactOptions& impact,
                             const ball::BallParams& ball, double k_p, double restitution) {
  return Juggler(config, batting::ImpactSolver<>(ball::make_flight_model(ball),
                                                 ball::elastic_racket(k_p, restitution, ball), ball, impact));
}

}  // namespace juggler::juggling
