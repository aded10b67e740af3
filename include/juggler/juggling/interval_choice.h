#pragma once
// The outgoing interval as a decision variable (docs/timing.md): a bounded 1-D problem
//
//   minimise    cost(dt)                              dt in [lo, hi] (from the pattern)
//   subject to  peak |qdot_i| / qdot_max_i <= speed_fraction
//               peak |qddot_i| / qddot_max_i <= acceleration_fraction
//               distance to each position limit >= min_position_margin * range
//               peak paddle speed <= max_paddle_speed, peak paddle acceleration <= max_paddle_acceleration
//
// with the cost the user picks: the peak paddle acceleration of the planned segments,
// the peak joint speed relative to its limit, the margin to the joint position limits,
// the deviation from a desired interval (a tempo), or a weighted sum. Each evaluation of
// dt is the caller's (IntervalTiming in juggling/timing.h: the impact solve at dt, the
// segments, the feasibility preview). The chooser runs a uniform scan of the range (the
// desired interval first), then NLopt's COBYLA from the best point, within
// max_evaluations evaluations in all; the result is the best point within the limits
// seen, else the least violating one (IntervalStatus::kInfeasible).
//
// Real time: choose() never throws; it allocates only inside NLopt (nlopt_optimize's
// COBYLA workspace, a few small blocks per call), the chooser itself and the caller's
// evaluations nothing (tests/test_timing.cpp counts both).
#include <limits>
#include <memory>

#include <juggler/juggling/interval_decision.h>
#include <juggler/juggling/motion_check.h>

namespace juggler::juggling {

enum class IntervalCost : int {
  kPaddleAcceleration = 0,  ///< peak paddle acceleration / acceleration_scale
  kJointSpeed = 1,          ///< peak |qdot_i| / qdot_max_i
  kPositionMargin = 2,      ///< 0.5 - (smallest distance to a position limit / range)
  kTempo = 3,               ///< ((dt - desired) / tempo_scale)^2
  kWeighted = 4,            ///< the weighted sum of the four terms
};
const char* to_string(IntervalCost c);

struct IntervalChoiceOptions {
  IntervalCost cost = IntervalCost::kTempo;
  /// kWeighted: the weights of the four terms (>= 0, not all 0).
  double weight_acceleration = 0.0, weight_speed = 0.0, weight_margin = 0.0, weight_tempo = 0.0;
  double acceleration_scale = 10.0;  ///< m/s^2 (> 0): the acceleration term's unit
  double tempo_scale = 0.05;         ///< s (> 0): the tempo term's unit
  /// The constraints: fractions of the robot's limits (the preview is coarse and CLIK's
  /// feedback adds speed on top of the planned motion: keep a margin).
  double speed_fraction = 0.9;         ///< in (0, 10]
  double acceleration_fraction = 1.0;  ///< in (0, 10]
  double min_position_margin = 0.0;    ///< in [0, 0.5)
  double max_paddle_speed = std::numeric_limits<double>::infinity();         ///< m/s, > 0
  double max_paddle_acceleration = std::numeric_limits<double>::infinity();  ///< m/s^2, > 0
  /// The budget: inner evaluations per choice, in [1, 200]; the first `scan` of them (the
  /// desired interval, then a uniform scan) start NLopt, which stops at `tolerance` (s).
  int max_evaluations = 8;
  int scan = 4;  ///< in [1, max_evaluations]
  double tolerance = 1e-3;
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// The loop's timing (juggling::IntervalTiming, juggling/timing.h).
enum class IntervalMode : int {
  kFixed = 0,   ///< the schedule's intervals, checked against the limits when there is a check
  kChosen = 1,  ///< chosen within each throw's range
};
enum class InfeasiblePlan : int {
  kReport = 0,  ///< keep the plan, JugglerStatus::kInfeasible (> 0): counted by the simulator
  kRefuse = 1,  ///< refuse it before execution, JugglerStatus::kInfeasibleRefused (< 0)
};

struct TimingOptions {
  IntervalMode mode = IntervalMode::kFixed;
  IntervalChoiceOptions choice;
  /// The range of free intervals (and of a plain schedule's when chosen), s: within
  /// (0.05, 5], dt_min < dt_max.
  double dt_min = 0.3, dt_max = 0.8;
  InfeasiblePlan on_infeasible = InfeasiblePlan::kReport;
  /// Preview the next impact's segment too (its paddle has only dt to reach it).
  bool lookahead = true;
  /// Samples per window of the paddles' planned speed and acceleration, in [1, 64].
  int paddle_samples = 4;
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// One candidate interval's figures, filled by the caller's evaluation.
struct CandidateFigures {
  bool usable = false;           ///< the impact plan at this interval is usable
  bool lookahead_failed = false; ///< the next impact could not be planned after this throw
  double paddle_speed = 0.0;     ///< peak paddle speed of the candidate's segments (m/s)
  double paddle_acceleration = 0.0;
  bool checked = false;          ///< the preview ran (motion, check_status below)
  juggling::MotionCheckStatus check_status = juggling::MotionCheckStatus::kOk;
  juggling::MotionFigures motion;
};

class IntervalChooser {
 public:
  /// The caller's evaluation of interval dt (never throws, allocates nothing); false when
  /// it could not evaluate (the candidate is then unusable).
  using Evaluate = bool (*)(void* user, double dt, CandidateFigures& out);

  /// Setup: validates the options (throws std::invalid_argument) and makes the NLopt
  /// problem once.
  explicit IntervalChooser(const IntervalChoiceOptions& options = IntervalChoiceOptions());
  ~IntervalChooser();
  IntervalChooser(IntervalChooser&&) noexcept;
  IntervalChooser& operator=(IntervalChooser&&) noexcept;

  /// Chooses dt in [lo, hi] (desired: the tempo, NaN for none). The caller's last
  /// evaluation is at the chosen interval. Never throws.
  IntervalDecision choose(double lo, double hi, double desired, Evaluate f, void* user);
  /// The fixed interval dt, evaluated once.
  IntervalDecision fixed(double dt, double desired, Evaluate f, void* user);

  /// The cost of a candidate (docs/timing.md), and its largest constraint value (<= 0:
  /// within the limits; an unusable plan 1 and more).
  double cost(double dt, double desired, const CandidateFigures& c) const;
  double violation(const CandidateFigures& c) const;
  const IntervalChoiceOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace juggler::juggling
