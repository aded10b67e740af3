#pragma once
// The interval chosen online, within the robot's limits (docs/timing.md): the loop's
// timing collaborator IntervalTiming and the paddle policy that follows a pattern's hand
// sequence, PatternPaddles.
//
//   auto preview = std::make_shared<robot::FeasibilityPreview>(robot, limits);  // robot/feasibility.h
//   juggling::TimingOptions t;
//   t.mode = juggling::IntervalMode::kChosen;                // or kFixed: check the schedule's
//   t.choice.cost = juggling::IntervalCost::kJointSpeed;
//   juggling::TimedJuggler loop(config, batting::make_default_impact_solver(), juggling::MinAccelPlanner(),
//                               juggling::PatternPaddles{config.schedule.pattern},
//                               juggling::IntervalTiming(t, preview));
//
// For impact j, IntervalTiming takes the range of its throw (the pattern's, or
// [dt_min, dt_max] for a free throw and, when it chooses, for every interval of a plain
// schedule, whose interval is then the desired tempo) and evaluates candidate intervals
// dt: the impact solve at dt (the loop's solver), the throw after it (the next impact,
// solved from the planned post-impact state with its nominal interval: a lookahead), the
// segments the loop would plan (the loop's planner): the hitting paddle to its impact
// state and on (back to rest, or to the next impact state when it hits again), the other
// paddle back to rest and on to the next impact when it takes it; then the feasibility
// preview of both paddles over [t_now, t_j] and [t_j, t_j + dt]. IntervalChooser picks dt
// (juggling/interval_choice.h). With fixed intervals it evaluates the schedule's interval
// once: the check. A plan beyond the limits is reported (JugglerStatus::kInfeasible, kept)
// or refused (kInfeasibleRefused, InfeasiblePlan::kRefuse), never silently degraded.
//
// Real time: decide() never throws; it allocates nothing but NLopt's workspace (a chosen
// interval; the fixed-interval check allocates nothing) and, once, at the first decision,
// the candidates' forward-prediction copy of the default solver (see candidate_solver()),
// as long as the planner's segments are closed-form (docs/model.md
// section 5: every segment between rest and impact states).
#include <array>
#include <memory>
#include <type_traits>

#include <juggler/juggling/interval_choice.h>
#include <juggler/juggling/juggler.h>
#include <juggler/juggling/pattern.h>
#include <juggler/juggling/motion_check.h>

namespace juggler::juggling {

/// Follows a pattern's hand sequence; throws with kAnyPaddle (and a schedule without a
/// pattern) go to the nearest paddle (NearestRestPaddle).
struct PatternPaddles {
  std::shared_ptr<const Pattern> pattern;
  int choose(int impact, const batting::ImpactPlan& plan, const std::array<planning::MotionState, 2>& rest,
             int last_paddle) const {
    if (pattern) {
      const int h = pattern->at(impact).hand;
      if (h == kRight || h == kLeft) return h;
    }
    return NearestRestPaddle().choose(impact, plan, rest, last_paddle);
  }
};

class IntervalTiming {
 public:
  /// Setup (throws std::invalid_argument for bad options). `check`: the feasibility
  /// preview (robot::FeasibilityPreview), or null (no robot: the paddle figures only).
  explicit IntervalTiming(const TimingOptions& options = TimingOptions(),
                          std::shared_ptr<juggling::MotionCheck> check = nullptr);

  bool chooses() const { return options_.mode == IntervalMode::kChosen; }
  template <typename Solver, typename Planner>
  JugglerStatus decide(const TimingContext<Solver, Planner>& c, ImpactRecord& record);
  double latest_impact_time(const Schedule& schedule, int j) const;

  const TimingOptions& options() const { return options_; }
  juggling::MotionCheck* check() const { return check_.get(); }
  const IntervalChooser& chooser() const { return chooser_; }
  /// The range and the desired tempo of impact j's throw (see the file comment); false
  /// when its interval is fixed (lo = hi = record.dt_out).
  bool range(const Schedule& schedule, int j, const ImpactRecord& record, double& lo, double& hi,
             double& desired) const;
  /// The paddle that takes impact j at `p` (the pattern's hand, else the nearest at rest).
  static int next_paddle(const Schedule& schedule, int j, const Vec3& p, const std::array<planning::MotionState, 2>& rest);
  /// Peak speed and acceleration of both planned paddle motions over the windows.
  static void paddle_peaks(const std::array<planning::PaddleTrajectory, 2>& traj, const juggling::MotionWindow* windows,
                           int count, int samples, double& speed, double& acceleration);

 private:
  template <typename Solver, typename Planner>
  struct Evaluation {
    IntervalTiming* timing;
    const TimingContext<Solver, Planner>* c;
    const ImpactRecord* record;
    static bool run(void* user, double dt, CandidateFigures& out);
  };
  static planning::MotionState hit_state(const batting::ImpactPlan& p) {
    planning::MotionState s;
    s.position = p.world_p_paddle;
    s.rotation = p.world_R_paddle;
    s.linear_velocity = p.world_v_paddle;
    s.angular_velocity = p.world_w_paddle;
    return s;
  }

  /// The solver of the candidates and the lookahead. Stage 1 (the coming impact from the
  /// ball state) does not depend on the candidate interval, and its least-squares
  /// inversion of the flight is a square system: forward integration of the same flight
  /// model gives the same impact (to ~1e-11 m, tests/test_timing.cpp) at a fraction of
  /// the cost for a spinning ball (docs/timing.md). For the default solver a copy of the
  /// loop's with PredictionMethod::kForward, built at the first decision; any other
  /// solver is used as it is.
  template <typename Solver>
  Solver& candidate_solver(Solver& loop_solver) {
    if constexpr (std::is_same_v<Solver, batting::ImpactSolver<>>) {
      if (loop_solver.options().prediction == batting::PredictionMethod::kForward) return loop_solver;
      if (!forward_) {
        batting::ImpactOptions o = loop_solver.options();
        o.prediction = batting::PredictionMethod::kForward;
        // The loop's options, validated already: only the prediction differs (no throw).
        forward_ = std::make_unique<batting::ImpactSolver<>>(loop_solver.model(), loop_solver.rebound(),
                                                             loop_solver.ball(), o);
      }
      return *forward_;
    } else {
      return loop_solver;
    }
  }

  TimingOptions options_;
  std::unique_ptr<batting::ImpactSolver<>> forward_;  // candidate_solver()'s copy
  std::shared_ptr<juggling::MotionCheck> check_;
  IntervalChooser chooser_;
  std::array<planning::PaddleTrajectory, 2> scratch_;
  batting::ImpactPlan candidate_, next_;
  juggling::MotionCheckStatus begin_status_ = juggling::MotionCheckStatus::kOk;
};

template <typename Solver, typename Planner>
bool IntervalTiming::Evaluation<Solver, Planner>::run(void* user, double dt, CandidateFigures& out) {
  const Evaluation& e = *static_cast<const Evaluation*>(user);
  IntervalTiming& T = *e.timing;
  const TimingContext<Solver, Planner>& c = *e.c;
  const ImpactRecord& rec = *e.record;
  const Schedule& sch = c.config.schedule;
  batting::ImpactPlan& plan = T.candidate_;
  T.candidate_solver(c.solver).solve(c.measured, c.dt_in, dt, rec.target, plan);
  out.usable = batting::usable(plan.status);
  if (!out.usable) return true;
  const int j = c.impact, k = rec.paddle;
  // The next impact, from the planned post-impact state, with its nominal interval.
  int next = -1;
  bool have_next = false;
  if (T.options_.lookahead && j < sch.impacts()) {
    next = next_paddle(sch, j + 1, rec.target, c.config.rest);
    const ball::BallState after(plan.p_imp, plan.v_plus, plan.w_plus);
    T.candidate_solver(c.solver).solve(after, dt, sch.dt_out(j + 1), sch.target(j + 1, plan.p_imp), T.next_);
    have_next = batting::usable(T.next_.status);
    out.lookahead_failed = !have_next;
  }
  const planning::MotionState hit = hit_state(plan);
  const planning::MotionState next_hit = have_next ? hit_state(T.next_) : planning::MotionState();
  for (int p = 0; p < 2; ++p) {
    const std::size_t pi = static_cast<std::size_t>(p);
    planning::MotionSample now;
    if (!planning::usable(c.trajectories[pi].sample(c.t_now, now))) return false;
    planning::MotionState from;
    from.position = now.position;
    from.rotation = now.rotation;
    from.linear_velocity = now.linear_velocity;
    from.angular_velocity = now.angular_velocity;
    planning::PaddleTrajectory& traj = T.scratch_[pi];
    const planning::MotionState& rest = c.config.rest[pi];
    if (!planning::usable(c.planner.hold(traj, c.t_now, from))) return false;
    const planning::SegmentResult a = c.planner.append(traj, p == k ? hit : rest, c.t_impact - c.t_now);
    const planning::SegmentResult b = c.planner.append(traj, have_next && next == p ? next_hit : rest, dt);
    if (!planning::usable(a.status) || !planning::usable(b.status)) {
      out.usable = false;
      return true;
    }
  }
  const juggling::MotionWindow windows[2] = {{c.t_now, c.t_impact}, {c.t_impact, c.t_impact + dt}};
  paddle_peaks(T.scratch_, windows, 2, T.options_.paddle_samples, out.paddle_speed, out.paddle_acceleration);
  if (T.check_) {
    out.checked = true;
    out.check_status = usable(T.begin_status_)
                           ? T.check_->check(T.scratch_[0], T.scratch_[1], windows, 2, out.motion)
                           : T.begin_status_;
  }
  return true;
}

template <typename Solver, typename Planner>
JugglerStatus IntervalTiming::decide(const TimingContext<Solver, Planner>& c, ImpactRecord& rec) {
  double lo = rec.dt_out, hi = rec.dt_out, desired = std::numeric_limits<double>::quiet_NaN();
  const bool ranged = range(c.config.schedule, c.impact, rec, lo, hi, desired);
  rec.timing = IntervalDecision();
  rec.timing.interval = rec.dt_out;
  rec.timing.desired = desired;
  rec.timing.lo = lo;
  rec.timing.hi = hi;
  if (!ranged && !check_) return JugglerStatus::kOk;  // as FixedTiming
  if (check_) begin_status_ = check_->begin(c.t_now, c.trajectories[0], c.trajectories[1]);
  Evaluation<Solver, Planner> e{this, &c, &rec};
  const IntervalDecision d = ranged ? chooser_.choose(lo, hi, desired, &Evaluation<Solver, Planner>::run, &e)
                                    : chooser_.fixed(rec.dt_out, desired, &Evaluation<Solver, Planner>::run, &e);
  rec.timing = d;
  rec.plan = candidate_;  // the chooser's last evaluation is the chosen interval
  if (!usable(d.status)) return JugglerStatus::kImpactFailed;
  rec.dt_out = d.interval;
  if (ranged && c.impact < c.config.schedule.impacts()) rec.next_interval = d.interval;
  if (check_) check_->commit();
  if (d.status == IntervalStatus::kInfeasible)
    return options_.on_infeasible == InfeasiblePlan::kRefuse ? JugglerStatus::kInfeasibleRefused
                                                              : JugglerStatus::kInfeasible;
  return JugglerStatus::kOk;
}

/// The loop with patterns and the interval choice: the default solver and planner.
using TimedJuggler = BasicJuggler<batting::ImpactSolver<>, MinAccelPlanner, PatternPaddles, IntervalTiming>;
extern template class BasicJuggler<batting::ImpactSolver<>, MinAccelPlanner, PatternPaddles, IntervalTiming>;

}  // namespace juggler::juggling
