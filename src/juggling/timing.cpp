// The interval chosen online (see include/juggler/juggling/timing.h, docs/timing.md): the
// timing's compiled parts and the instantiation of juggling::TimedJuggler.
#include "juggler/juggling/timing.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "juggler/core/validate.h"

namespace juggler::juggling {

void TimingOptions::validate() const {
  const Validator v("TimingOptions");
  v.require(mode == IntervalMode::kFixed || mode == IntervalMode::kChosen, "mode", static_cast<int>(mode),
            "fixed or chosen");
  v.require(std::isfinite(dt_min) && std::isfinite(dt_max) && dt_min > 0.05 && dt_max <= 5.0 && dt_min < dt_max,
            "dt_min", dt_min, "a range dt_min < dt_max within (0.05, 5] s");
  v.require(on_infeasible == InfeasiblePlan::kReport || on_infeasible == InfeasiblePlan::kRefuse, "on_infeasible",
            static_cast<int>(on_infeasible), "report or refuse");
  v.require(paddle_samples >= 1 && paddle_samples <= 64, "paddle_samples", paddle_samples, "an integer in [1, 64]");
  choice.validate();
}

IntervalTiming::IntervalTiming(const TimingOptions& options, std::shared_ptr<juggling::MotionCheck> check)
    : options_((options.validate(), options)), check_(std::move(check)), chooser_(options.choice) {
  for (auto& t : scratch_) t.reserve(4);
}

bool IntervalTiming::range(const Schedule& sch, int j, const ImpactRecord& rec, double& lo, double& hi,
                           double& desired) const {
  lo = hi = rec.dt_out;
  desired = std::numeric_limits<double>::quiet_NaN();
  if (sch.pattern) {
    const Throw& t = sch.pattern->at(j);
    if (t.fixed() || !chooses()) return false;
    if (t.free()) {
      lo = options_.dt_min;
      hi = options_.dt_max;
    } else {
      lo = t.interval_min;
      hi = t.interval_max;
    }
    if (std::isfinite(t.interval)) {
      desired = t.interval;
    } else if (std::isfinite(t.apex)) {
      // The apex height as a tempo: the drag-free parabola from the impact to the target
      // through that height; an apex below either end is taken at the higher end.
      const double z0 = rec.plan.p_imp.z(), z1 = rec.target.z();
      desired = apex_interval(z0, z1, std::max({t.apex, z0, z1}));
    }
    return true;
  }
  if (!chooses()) return false;
  lo = options_.dt_min;
  hi = options_.dt_max;
  desired = rec.dt_out;  // a plain schedule's interval is the tempo
  return true;
}

int IntervalTiming::next_paddle(const Schedule& sch, int j, const Vec3& p,
                                const std::array<planning::MotionState, 2>& rest) {
  const int h = sch.hand(j);
  if (h == kRight || h == kLeft) return h;
  return (p - rest[kLeft].position).norm() < (p - rest[kRight].position).norm() ? kLeft : kRight;
}

void IntervalTiming::paddle_peaks(const std::array<planning::PaddleTrajectory, 2>& traj,
                                  const juggling::MotionWindow* windows, int count, int samples, double& speed,
                                  double& acceleration) {
  speed = acceleration = 0.0;
  planning::MotionSample s;
  for (int w = 0; w < count; ++w) {
    // Both ends of each window (a segment's acceleration is extreme there: cubic
    // positions) and `samples` points inside (its speed may peak inside).
    const double t0 = windows[w].t0, t1 = windows[w].t1, eps = 1e-9 * std::max(1.0, std::abs(t1));
    for (int k = 0; k <= samples + 1; ++k) {
      const double t = k == 0 ? t0 + eps : k == samples + 1 ? t1 - eps : t0 + (t1 - t0) * k / (samples + 1);
      for (const auto& tr : traj) {
        if (!planning::usable(tr.sample(t, s))) continue;
        speed = std::max(speed, s.linear_velocity.norm());
        acceleration = std::max(acceleration, s.linear_acceleration.norm());
      }
    }
  }
}

double IntervalTiming::latest_impact_time(const Schedule& sch, int j) const {
  if (!chooses() || sch.pattern) return sch.latest_impact_time(j, options_.dt_max);
  double t = 0.0;
  for (int i = 0; i < j && i < sch.impacts(); ++i) t += i == 0 ? sch.interval(0) : std::max(options_.dt_max, sch.interval(i));
  return t;
}

template class BasicJuggler<batting::ImpactSolver<>, MinAccelPlanner, PatternPaddles, IntervalTiming>;

}  // namespace juggler::juggling
