// Juggling patterns (see include/juggler/juggling/pattern.h, docs/timing.md).
#include "juggler/juggling/pattern.h"

#include <algorithm>
#include <string>

#include "juggler/core/validate.h"

namespace juggler::juggling {

Throw Throw::fixed_interval(int hand, double dt) {
  Throw t;
  t.hand = hand;
  t.interval = dt;
  return t;
}

Throw Throw::ranged(int hand, double lo, double hi, double desired) {
  Throw t;
  t.hand = hand;
  t.interval_min = lo;
  t.interval_max = hi;
  t.interval = desired;
  return t;
}

Throw Throw::free_interval(int hand, double desired) {
  return ranged(hand, 0.0, std::numeric_limits<double>::infinity(), desired);
}

double Pattern::interval(int i, double free_lo, double free_hi) const {
  if (i == 0) return first_interval;
  const Throw& t = at(i);
  if (t.fixed() || std::isfinite(t.interval)) return t.interval;
  if (t.free()) return 0.5 * (free_lo + free_hi);
  return 0.5 * (t.interval_min + t.interval_max);
}

double Pattern::flight(int j, double free_lo, double free_hi) const {
  double t = 0.0;
  const int n = at(j).next_impact;
  for (int i = j; i < j + n; ++i) t += interval(i, free_lo, free_hi);
  return t;
}

double Pattern::longest_interval(int i, double free_hi) const {
  if (i == 0) return first_interval;
  const Throw& t = at(i);
  if (t.fixed()) return t.interval;
  if (t.free()) return std::max(free_hi, std::isfinite(t.interval) ? t.interval : 0.0);
  return t.interval_max;
}

void Pattern::validate() const {
  const Validator v("Pattern" + (name.empty() ? std::string() : " '" + name + "'"));
  v.require(std::isfinite(first_interval) && first_interval > 0.05 && first_interval <= 5.0, "first_interval",
            first_interval, "a flight in (0.05, 5] s");
  if (!first_target.allFinite()) v.fail("first_target", "not finite");
  v.require(!throws.empty(), "throws", throws.size(), "at least one throw");
  v.require(cycle >= 0 && cycle <= static_cast<int>(throws.size()), "cycle", cycle,
            "a count of the last throws that repeat, in [0, throws] (0: all)");
  v.require(impacts >= 0, "impacts", impacts, "a count >= 0 (0: one pass over the throws; or until_stopped)");
  v.require(balls >= 1 && balls <= 35, "balls", balls, "a count of balls in [1, 35]");
  for (std::size_t i = 0; i < throws.size(); ++i) {
    const Throw& t = throws[i];
    const Validator w = v.nested("throws[" + std::to_string(i) + "]");
    w.require(t.hand == kAnyPaddle || t.hand == 0 || t.hand == 1, "hand", t.hand, "right (0), left (1) or any (-1)");
    if (t.has_target && !t.target.allFinite()) w.fail("target", "not finite");
    w.require(std::isnan(t.apex) || std::isfinite(t.apex), "apex", t.apex, "a finite height (m) or none");
    auto in_range = [](double dt) { return std::isfinite(dt) && dt > 0.05 && dt <= 5.0; };
    if (t.fixed()) {
      w.require(in_range(t.interval), "interval", t.interval, "a fixed interval in (0.05, 5] s, a range or free");
      w.require(std::isnan(t.apex), "apex", t.apex,
                "no apex with a fixed interval (an apex height asks for a chosen interval: a range or free)");
    } else if (t.free()) {
      w.require(std::isnan(t.interval) || in_range(t.interval), "interval", t.interval,
                "a desired interval in (0.05, 5] s or none");
    } else {
      w.require(in_range(t.interval_min) && in_range(t.interval_max) && t.interval_min < t.interval_max,
                "interval_min", t.interval_min, "a range [min, max] within (0.05, 5] s with min < max");
      w.require(std::isnan(t.interval) || (t.interval >= t.interval_min && t.interval <= t.interval_max), "interval",
                t.interval, "a desired interval within [interval_min, interval_max] or none");
    }
    w.require(std::isnan(t.apex) || std::isnan(t.interval), "interval", t.interval,
              "either a desired interval or an apex height, not both");
    w.require(t.next_impact >= 1 && t.next_impact <= 64 && (balls > 1 || t.next_impact == 1), "next_impact",
              t.next_impact,
              balls > 1 ? "the impacts until this ball is hit again, in [1, 64]"
                        : "1 with one ball (the ball is hit at every impact)");
  }
}

}  // namespace juggler::juggling
