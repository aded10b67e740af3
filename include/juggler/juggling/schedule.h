#pragma once
// The juggling schedule (docs/model.md sections 4 and 7): when each impact happens, which interval
// stage 2 plans with, and where each throw must send the ball.
//
// Impacts are numbered from 1. intervals[0] is the first flight (initial state to impact
// 1); intervals[j] is the flight from impact j to impact j+1. So impact j happens at
// t_j = intervals[0] + ... + intervals[j-1] and a schedule has intervals.size() impacts.
//
// A schedule may follow a pattern instead (juggling/pattern.h, docs/timing.md): the hand
// sequence, a target and/or apex height per throw, intervals fixed, ranged or free,
// repeated for a count of impacts or until stopped. The accessors below then answer from
// the pattern (intervals, rule, targets and first_target are not used).
#include <juggler/core/types.h>
#include <juggler/juggling/pattern.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace juggler::juggling {

/// Which interval stage 2 of impact j plans the outgoing flight with.
enum class TimingMode : int {
  /// The interval of the flight that really follows impact j (intervals[j]).
  kConsistent = 0,
  /// The paper's case-3 reading (docs/model.md section 7): the interval of stage 1 of the same
  /// iteration (intervals[j-1]), except at the first impact, which uses intervals[1].
  kPaper = 1,
};

inline const char* to_string(TimingMode m) {
  return m == TimingMode::kPaper ? "paper" : "consistent";
}

/// Where each throw is aimed.
enum class TargetRule : int {
  /// targets[j-1] is p_des of impact j (case 2). Impacts past the list have no target.
  kExplicit = 0,
  /// p_des of impact 1 is first_target; p_des of impact j > 1 is the measured ball
  /// position at impact j-1 (cases 1 and 3).
  kPreviousImpact = 1,
};

struct Schedule {
  std::vector<double> intervals;  ///< s; see the header comment
  TargetRule rule = TargetRule::kPreviousImpact;
  std::vector<Vec3> targets;      ///< kExplicit: targets[j-1] = p_des of impact j (m)
  Vec3 first_target = Vec3::Zero();  ///< kPreviousImpact: p_des of impact 1 (m)
  TimingMode timing = TimingMode::kConsistent;
  /// The pattern the schedule follows (see the file comment); null: the lists above.
  std::shared_ptr<const Pattern> pattern;

  int impacts() const { return pattern ? pattern->impact_count() : static_cast<int>(intervals.size()); }

  /// Nominal interval i (0: the first flight, j: the flight after impact j): the list's
  /// entry, or the pattern's fixed or desired interval (the middle of a range without one).
  double interval(int i) const {
    return pattern ? pattern->interval(i) : intervals[static_cast<std::size_t>(i)];
  }

  /// Time of impact j (1-based) on the schedule's clock, t = 0 at the initial state.
  double impact_time(int j) const {
    double t = 0.0;
    for (int i = 0; i < j && i < impacts(); ++i) t += interval(i);
    return t;
  }

  /// Latest time of impact j when the intervals a pattern lets the loop choose take their
  /// longest values (free ones: `free_hi`); impact_time(j) without a pattern.
  double latest_impact_time(int j, double free_hi = 0.8) const {
    if (!pattern) return impact_time(j);
    double t = 0.0;
    for (int i = 0; i < j && i < impacts(); ++i) t += pattern->longest_interval(i, free_hi);
    return t;
  }

  /// Interval until impact j (stage 1 of iteration j).
  double dt_in(int j) const { return interval(j - 1); }

  /// Interval stage 2 of impact j plans with (see TimingMode). For the last impact, which
  /// ends the run, the interval before it is reused.
  double dt_out(int j) const {
    const int n = impacts();
    if (timing == TimingMode::kPaper) {
      if (j == 1) return n > 1 ? interval(1) : interval(0);
      return interval(j - 1);
    }
    return j < n ? interval(j) : interval(j - 1);
  }

  /// Interval of the flight that really follows impact j (== dt_out in consistent timing).
  double next_interval(int j) const {
    return j < impacts() ? interval(j) : 0.0;
  }

  /// Whether impact j has a target of its own (explicit lists may end early).
  bool has_target(int j) const {
    if (pattern) return true;  // its own, or the rule's
    if (rule == TargetRule::kPreviousImpact) return true;
    return j >= 1 && j <= static_cast<int>(targets.size());
  }

  /// p_des of impact j's throw: the explicit target, else the rule's (first_target for
  /// impact 1, then `previous_impact`: the ball's measured position at impact j-1).
  Vec3 target(int j, const Vec3& previous_impact) const {
    if (pattern) {
      const Throw& t = pattern->at(j);
      if (t.has_target) return t.target;
      return j == 1 ? pattern->first_target : previous_impact;
    }
    if (rule == TargetRule::kExplicit && has_target(j)) return targets[static_cast<std::size_t>(j - 1)];
    return j == 1 ? first_target : previous_impact;
  }

  /// The paddle a pattern gives impact j (kRight, kLeft) or kAnyPaddle (the policy decides).
  int hand(int j) const { return pattern ? pattern->at(j).hand : kAnyPaddle; }

  /// Throws std::invalid_argument naming the bad field.
  void validate() const {
    if (pattern) {
      pattern->validate();
      if (timing != TimingMode::kConsistent)
        throw std::invalid_argument("Schedule.timing = paper: a pattern plans every throw with its own interval "
                                    "(expected consistent)");
      return;
    }
    if (intervals.empty()) throw std::invalid_argument("Schedule.intervals: at least one interval is required");
    for (std::size_t i = 0; i < intervals.size(); ++i) {
      const double dt = intervals[i];
      if (!std::isfinite(dt) || dt <= 0.05 || dt > 5.0)
        throw std::invalid_argument("Schedule.intervals[" + std::to_string(i) + "] = " + std::to_string(dt) +
                                    ": expected a finite interval in (0.05, 5] s");
    }
    for (std::size_t i = 0; i < targets.size(); ++i)
      if (!targets[i].allFinite())
        throw std::invalid_argument("Schedule.targets[" + std::to_string(i) + "]: not finite");
    if (!first_target.allFinite()) throw std::invalid_argument("Schedule.first_target: not finite");
    if (rule == TargetRule::kExplicit && targets.empty())
      throw std::invalid_argument("Schedule.targets: the explicit rule needs at least one target");
  }
};

}  // namespace juggler::juggling
