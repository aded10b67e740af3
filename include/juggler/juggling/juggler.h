#pragma once
// The two-paddle juggling loop (docs/model.md section 4), assembled from its
// collaborators, in the way KDL builds a position solver from a velocity solver:
//
//   - Solver: the per-impact computation, any type with
//       batting::ImpactStatus solve(const ball::BallState& measured, double dt_in,
//                                   double dt_out, const Vec3& target, batting::ImpactPlan&);
//     default batting::ImpactSolver<> (any flight model and rebound type: the planner's
//     model of the ball and the rubber);
//   - Planner: the paddle motion, any type with the interface of MinAccelPlanner below
//     (default: one minimum-acceleration SE(3) segment per paddle, docs/model.md section 5);
//   - Policy: which paddle takes an impact, any type with the interface of
//     NearestRestPaddle (default: the paddle whose rest position is nearest the
//     predicted impact point);
//   - Timing: the outgoing interval, fixed or chosen within the robot's limits, and the
//     feasibility check before a plan is committed, any type with the interface of
//     FixedTiming (juggling/timing_context.h; default: the schedule's intervals, no
//     check; juggling::IntervalTiming in juggling/timing.h chooses, docs/timing.md).
//
//   auto solver = batting::make_default_impact_solver();       // or the user's own
//   juggling::BasicJuggler<decltype(solver)> loop(config, solver);
//   juggling::Juggler loop(config);                            // the paper's defaults
//
// After each ball state the loop predicts the coming impact, picks its paddle, solves
// the impact and plans one segment per paddle up to it:
//   - the paddle that hit last goes from where it is back to rest (unless it hits again);
//   - the paddle that hits next goes from where it is to its impact state;
//   - before the first impact only the impacting paddle moves.
// After each planned impact a provisional segment takes the impacting paddle back to rest
// over the nominal next interval, so the reference is defined (and smooth) until the
// next ball state replaces it (re-planned from the paddle's current pose and twist).
// Clock: impact j+1 is planned at (actual time of impact j) + the interval after impact j
// (intervals[j], or the one the timing chose: ImpactRecord::next_interval).
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <juggler/batting/impact_solver.h>
#include <juggler/juggling/loop.h>
#include <juggler/juggling/timing_context.h>
#include <juggler/planning/paddle_trajectory.h>

namespace juggler::juggling {

/// The default paddle policy: the paddle whose rest position is nearest the predicted
/// impact point (ties: the right paddle).
struct NearestRestPaddle {
  int choose(int /*impact*/, const batting::ImpactPlan& plan, const std::array<planning::MotionState, 2>& rest,
             int /*last_paddle*/) const {
    return (plan.p_imp - rest[kLeft].position).norm() < (plan.p_imp - rest[kRight].position).norm() ? kLeft : kRight;
  }
};

/// The default paddle-motion planner: minimum-acceleration SE(3) segments
/// (planning::MinAccelSegment), pose and twist continuous at every re-plan.
struct MinAccelPlanner {
  planning::SegmentOptions options;
  /// Holds `state` from time t on (an idle paddle).
  planning::PlanStatus hold(planning::PaddleTrajectory& traj, double t, const planning::MotionState& state) const {
    return traj.reset(t, state);
  }
  /// Restarts traj at t from its own state at t (pose and twist: no jump), then one
  /// segment to `goal` over `duration`.
  planning::SegmentResult replan(planning::PaddleTrajectory& traj, double t, const planning::MotionState& goal,
                                 double duration) const;
  /// Appends a segment to `goal` over `duration` after the current end.
  planning::SegmentResult append(planning::PaddleTrajectory& traj, const planning::MotionState& goal,
                                 double duration) const {
    return traj.append(goal, duration, options);
  }
};

template <typename Solver = batting::ImpactSolver<>, typename Planner = MinAccelPlanner,
          typename Policy = NearestRestPaddle, typename Timing = FixedTiming>
class BasicJuggler final : public Loop {
 public:
  /// Setup: validates the configuration (throws std::invalid_argument naming the field;
  /// a pattern's ranged or free intervals need a timing that chooses).
  BasicJuggler(const JugglerConfig& config, Solver solver, Planner planner = Planner(), Policy policy = Policy(),
               Timing timing = Timing())
      : config_((config.validate(), config)), solver_(std::move(solver)), planner_(std::move(planner)),
        policy_(std::move(policy)), timing_(std::move(timing)) {
    if (const auto& p = config_.schedule.pattern; p && !timing_.chooses())
      for (std::size_t i = 0; i < p->throws.size(); ++i)
        if (!p->throws[i].fixed())
          throw std::invalid_argument("JugglerConfig.schedule.pattern.throws[" + std::to_string(i) +
                                      "]: a ranged or free interval needs a timing that chooses intervals "
                                      "(juggling::IntervalTiming, docs/timing.md)");
    records_.resize(static_cast<std::size_t>(config_.history));
    for (auto& t : trajectories_) t.reserve(8);
  }

  const JugglerConfig& config() const override { return config_; }
  Solver& solver() { return solver_; }
  const Solver& solver() const { return solver_; }
  const Planner& planner() const { return planner_; }
  const Policy& policy() const { return policy_; }
  Timing& timing() { return timing_; }
  const Timing& timing() const { return timing_; }
  double latest_impact_time(int j) const override { return timing_.latest_impact_time(config_.schedule, j); }
  int planned_impacts() const override { return planned_; }
  const ImpactRecord* record(int j) const override {
    if (j < 1 || j > planned_ || planned_ - j >= config_.history) return nullptr;
    return &records_[slot(j)];
  }
  const planning::PaddleTrajectory& trajectory(int k) const { return trajectories_[static_cast<std::size_t>(k)]; }
  const planning::PaddleTrajectory* paddle_trajectory(int k) const override {
    return k == 0 || k == 1 ? &trajectories_[static_cast<std::size_t>(k)] : nullptr;
  }

  JugglerStatus start(double t_state, const ball::BallState& measured) override {
    planned_ = 0;
    last_paddle_ = -1;
    if (!std::isfinite(t_state) || !measured.is_finite()) return JugglerStatus::kInvalidInput;
    for (int k = 0; k < 2; ++k) planner_.hold(trajectories_[static_cast<std::size_t>(k)], t_state, rest(k));
    return plan_next(1, t_state, measured, t_state, t_state + config_.schedule.dt_in(1));
  }

  LoopOutcome on_impact_state(int j, double t_impact, double t_state, const ball::BallState& measured,
                              double t_now) override {
    if (j != planned_ || !std::isfinite(t_impact) || !std::isfinite(t_state) || !std::isfinite(t_now) ||
        !measured.is_finite() || t_now < t_state)
      return {JugglerStatus::kInvalidInput};
    if (j >= total_impacts()) return {JugglerStatus::kOk, LoopAction::kFinished};
    const double t_next = t_impact + records_[slot(j)].next_interval;
    if (t_next <= t_now + config_.min_lead_time) return {JugglerStatus::kTooLate};
    return {plan_next(j + 1, t_state, measured, t_now, t_next)};
  }

  LoopOutcome replan(double t_state, const ball::BallState& estimate, double t_now) override {
    if (planned_ < 1 || !std::isfinite(t_state) || !std::isfinite(t_now) || !estimate.is_finite() || t_now < t_state)
      return {JugglerStatus::kInvalidInput};
    const ImpactRecord& coming = records_[slot(planned_)];
    if (t_now >= coming.planned_time - config_.commit_time) return {JugglerStatus::kOk, LoopAction::kCommitted};
    const int replans = coming.replans + 1;
    const int j = planned_;
    --planned_;  // plan impact j again, in place
    const ImpactRecord previous = records_[slot(j)];
    const JugglerStatus s = plan_next(j, t_state, estimate, t_now, previous.planned_time, &previous);
    records_[slot(j)].replans = replans;
    return {s};
  }

  planning::PlanStatus reference(int k, double t, planning::MotionSample& out) const override {
    return trajectories_[static_cast<std::size_t>(k)].sample(t, out);
  }

  /// The default solver's model (constant coefficients, constant matrices) is replaceable;
  /// another solver type keeps its own (false).
  bool update_model(const ball::FlightModel<>& flight, const ball::ReboundModel& rebound) override {
    if constexpr (std::is_same_v<Solver, batting::ImpactSolver<>>) return solver_.set_model(flight, rebound);
    else return Loop::update_model(flight, rebound);
  }

 private:
  std::size_t slot(int j) const { return static_cast<std::size_t>((j - 1) % config_.history); }
  const planning::MotionState& rest(int k) const { return config_.rest[static_cast<std::size_t>(k)]; }

  /// Plans impact j at t_next from the ball state at t_state, at time t_now. A re-plan
  /// (`previous` set) keeps the target, interval, expectation and paddle of the first plan.
  JugglerStatus plan_next(int j, double t_state, const ball::BallState& measured, double t_now, double t_next,
                          const ImpactRecord* previous = nullptr) {
    const Schedule& sch = config_.schedule;
    ImpactRecord rec;
    rec.index = j;
    rec.planned_time = t_next;
    rec.plan_time = t_now;
    rec.state_time = t_state;
    if (previous) {
      rec.dt_out = previous->dt_out;
      rec.next_interval = previous->next_interval;
      rec.timing = previous->timing;
      rec.has_target = previous->has_target;
      rec.target = previous->target;
    } else {
      rec.dt_out = sch.dt_out(j);
      rec.next_interval = sch.next_interval(j);
      // Target of this impact's throw. "The location of impact j-1" is the measured ball
      // position at that impact (docs/model.md section 7). An explicit list that has
      // ended falls back to the same rule.
      rec.has_target = sch.has_target(j);
      rec.target = sch.target(j, measured.p);
    }
    const double dt_in = t_next - t_state;
    batting::ImpactStatus is = solver_.solve(measured, dt_in, rec.dt_out, rec.target, rec.plan);
    rec.paddle = previous ? previous->paddle : policy_.choose(j, rec.plan, config_.rest, last_paddle_);
    // The timing may choose another outgoing interval (re-solving the plan) and checks
    // the plan against the robot's limits (docs/timing.md); re-plans keep the first plan's.
    JugglerStatus timing = JugglerStatus::kOk;
    if (!previous) {
      const TimingContext<Solver, Planner> ctx{solver_, planner_, config_, j, last_paddle_, t_now,
                                               t_next,  dt_in,    measured, trajectories_};
      timing = timing_.decide(ctx, rec);
      is = rec.plan.status;
    }
    // The expectation stays that of the first plan (docs/model.md section 7: the
    // stage-1 prediction made at t = 0 for impact 1).
    if (previous) rec.expected_position = previous->expected_position;
    else rec.expected_position = j == 1 ? rec.plan.p_imp : records_[slot(j - 1)].target;
    records_[slot(j)] = rec;
    planned_ = j;
    if (!batting::usable(is) || timing == JugglerStatus::kImpactFailed) return JugglerStatus::kImpactFailed;
    if (!usable(timing)) return timing;  // refused before execution

    planning::MotionState hit;
    hit.position = rec.plan.world_p_paddle;
    hit.rotation = rec.plan.world_R_paddle;
    hit.linear_velocity = rec.plan.world_v_paddle;
    hit.angular_velocity = rec.plan.world_w_paddle;

    JugglerStatus status = is == batting::ImpactStatus::kOk ? JugglerStatus::kOk : JugglerStatus::kDegraded;
    if (timing == JugglerStatus::kInfeasible) status = timing;  // kept, and reported
    for (int k = 0; k < 2; ++k) {
      planning::PaddleTrajectory& traj = trajectories_[static_cast<std::size_t>(k)];
      const bool hits = k == rec.paddle;
      const bool moving = k == last_paddle_;  // hit last time: still on its way back
      if (previous && !hits) continue;       // a re-plan moves the hitting paddle only
      if (!hits && !moving) {                // idle at rest (and before the first impact): hold
        planner_.hold(traj, t_now, rest(k));
        continue;
      }
      const planning::SegmentResult r = planner_.replan(traj, t_now, hits ? hit : rest(k), t_next - t_now);
      if (!planning::usable(r.status)) return JugglerStatus::kPlanningFailed;
      if (r.status != planning::PlanStatus::kOk && status != JugglerStatus::kInfeasible)
        status = JugglerStatus::kDegraded;
      if (hits && j < sch.impacts()) {
        // Provisional return to rest over the nominal next interval.
        const planning::SegmentResult back = planner_.append(traj, rest(k), rec.next_interval);
        if (!planning::usable(back.status)) return JugglerStatus::kPlanningFailed;
      }
    }
    if (!previous) last_paddle_ = rec.paddle;
    return status;
  }

  JugglerConfig config_;
  Solver solver_;
  Planner planner_;
  Policy policy_;
  Timing timing_;
  std::array<planning::PaddleTrajectory, 2> trajectories_;
  std::vector<ImpactRecord> records_;  // a ring of config_.history records
  int planned_ = 0;
  int last_paddle_ = -1;  // the paddle of the impact planned last
};

/// The paper's loop: the default impact solver (the table-tennis ball and the elastic
/// racket of docs/model.md sections 1-2), minimum-acceleration segments, nearest paddle.
using Juggler = BasicJuggler<>;
extern template class BasicJuggler<>;

/// The default loop for `config` with the default impact solver for `ball` and the
/// elastic racket (k_p, e).
Juggler make_default_juggler(const JugglerConfig& config,
                                    const batting::ImpactOptions& impact = batting::ImpactOptions(),
                                    const ball::BallParams& ball = ball::BallParams(), double k_p = 1.9e-3,
                                    double restitution = 0.8);

}  // namespace juggler::juggling
