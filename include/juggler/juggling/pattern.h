#pragma once
// Juggling patterns (docs/timing.md, "Patterns"): the hand sequence and, for each throw,
// where it goes (a target, or the rule of the case studies: the ball's measured position
// at the previous impact), how high (an apex height) and when (a fixed interval, a range
// the loop's timing chooses in, or a free one), repeated for a number of impacts or until
// stopped. A Schedule follows a pattern when its `pattern` is set (juggling/schedule.h).
//
//   juggling::Pattern p;
//   p.first_interval = 0.3;                        // initial state to impact 1
//   p.throws = {juggling::Throw::ranged(kLeft, 0.3, 0.8), juggling::Throw::ranged(kRight, 0.3, 0.8)};
//   p.impacts = 100;                               // or kUntilStopped
//   config.schedule.pattern = std::make_shared<const juggling::Pattern>(p);
//
// Impact j (from 1) does throws[j-1]; past the list the last `cycle` throws repeat (all
// of them when cycle = 0). Throw j's interval is the time from impact j to impact j+1:
// with one ball the ball's flight. With several balls (a siteswap compiled by
// juggling/siteswap.h, docs/patterns.md) impacts j and j+1 hit different balls: the ball
// of impact j is hit next at impact j + next_impact, after flight(j).
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <juggler/core/types.h>

namespace juggler::juggling {

/// A throw's paddle left to the loop's policy.
inline constexpr int kAnyPaddle = -1;
/// Pattern::impacts of a pattern that repeats until the driver stops it.
inline constexpr int kUntilStopped = std::numeric_limits<int>::max();

/// What impact j does.
struct Throw {
  int hand = kAnyPaddle;       ///< the paddle of the impact: kRight (0), kLeft (1) or kAnyPaddle
  bool has_target = false;     ///< false: the rule (Pattern::first_target, then the previous impact)
  Vec3 target = Vec3::Zero();  ///< where the throw sends the ball (m, world)
  /// The throw's apex height (world z of the ball centre, m; NaN: none): a tempo, the
  /// interval whose drag-free parabola from the impact to the target peaks there
  /// (docs/timing.md). Needs a chosen interval (a range or free).
  double apex = std::numeric_limits<double>::quiet_NaN();
  /// The flight after this impact (s): the interval itself when fixed, the desired tempo
  /// when ranged or free (NaN: none).
  double interval = std::numeric_limits<double>::quiet_NaN();
  /// The range the loop's timing chooses in (s); both NaN: fixed; min 0 and max inf: free
  /// (the timing's own range).
  double interval_min = std::numeric_limits<double>::quiet_NaN();
  double interval_max = std::numeric_limits<double>::quiet_NaN();
  /// The ball of this impact is hit next at impact j + next_impact (1: one ball).
  int next_impact = 1;

  bool fixed() const { return std::isnan(interval_min) && std::isnan(interval_max); }
  bool free() const { return interval_min == 0.0 && interval_max == std::numeric_limits<double>::infinity(); }
  /// Throws of each kind (desired: NaN for none).
  static Throw fixed_interval(int hand, double dt);
  static Throw ranged(int hand, double lo, double hi, double desired = std::numeric_limits<double>::quiet_NaN());
  static Throw free_interval(int hand, double desired = std::numeric_limits<double>::quiet_NaN());
};

struct Pattern {
  std::string name;                  ///< for messages
  double first_interval = 0.3;       ///< initial state to impact 1 (s, fixed: the ball is already flying)
  Vec3 first_target = Vec3::Zero();  ///< target of a first throw without one (m)
  std::vector<Throw> throws;         ///< impact j does throws[j-1] (see the file comment)
  int cycle = 0;                     ///< the last `cycle` throws repeat (0: all of them)
  int impacts = 0;                   ///< impacts of a run: 0 = throws.size(), kUntilStopped, or a count
  /// Balls in the air (a siteswap's digits' mean). The loop of today juggles one:
  /// JugglerConfig::validate refuses more (docs/patterns.md).
  int balls = 1;

  int impact_count() const { return impacts == 0 ? static_cast<int>(throws.size()) : impacts; }
  /// The throw of impact j >= 1.
  const Throw& at(int j) const {
    const int n = static_cast<int>(throws.size());
    int i = j - 1;
    if (i >= n) {
      const int c = cycle == 0 ? n : cycle;
      i = n - c + (i - n) % c;
    }
    return throws[static_cast<std::size_t>(i)];
  }
  /// Nominal interval i (0: the first flight, j: after impact j): fixed, desired, or the
  /// middle of the range (free: `free_lo`, `free_hi`).
  double interval(int i, double free_lo = 0.3, double free_hi = 0.8) const;
  /// The flight of the ball hit at impact j >= 1 until it is hit again: the nominal
  /// intervals j .. j + next_impact - 1 (one ball: interval(j)).
  double flight(int j, double free_lo = 0.3, double free_hi = 0.8) const;
  /// The longest interval i can take (free: `free_hi`).
  double longest_interval(int i, double free_hi = 0.8) const;
  /// Throws std::invalid_argument naming the pattern, the throw and the field.
  void validate() const;
};

/// Drag-free flight time from height z0 to z1 through the apex h (s); NaN when h is below
/// either end. The interval an apex height asks for (docs/timing.md).
inline double apex_interval(double z0, double z1, double h, double gravity = kGravity) {
  if (!(h >= z0) || !(h >= z1)) return std::numeric_limits<double>::quiet_NaN();
  return std::sqrt(2.0 * (h - z0) / gravity) + std::sqrt(2.0 * (h - z1) / gravity);
}

}  // namespace juggler::juggling
