#pragma once
// The juggling loop's timing collaborator (docs/timing.md): after the impact is solved at
// the schedule's interval and its paddle chosen, the timing may choose another outgoing
// interval (and so another throw) and checks the plan against the robot's limits before
// it is committed. Any type with
//
//   bool chooses() const;                                  // may pick intervals (ranged throws allowed)
//   template <class Solver, class Planner>
//   JugglerStatus decide(const TimingContext<Solver, Planner>&, ImpactRecord& record);
//   double latest_impact_time(const Schedule&, int j) const;
//
// FixedTiming (the default) keeps today's fixed intervals and checks nothing;
// juggling::IntervalTiming (juggling/timing.h) chooses within the robot's limits.
#include <array>

#include <juggler/ball/state.h>
#include <juggler/juggling/loop.h>
#include <juggler/planning/paddle_trajectory.h>

namespace juggler::juggling {

/// What the loop knows when it plans impact j, for its timing collaborator.
template <typename Solver, typename Planner>
struct TimingContext {
  Solver& solver;
  const Planner& planner;
  const JugglerConfig& config;
  int impact;                       ///< j (1-based)
  int last_paddle;                  ///< the paddle of impact j-1 (-1 before the first impact)
  double t_now;                     ///< when the plan is made
  double t_impact;                  ///< the planned time of impact j
  double dt_in;                     ///< flight from the ball state to impact j
  const ball::BallState& measured;  ///< the ball state the plan starts from
  const std::array<planning::PaddleTrajectory, 2>& trajectories;  ///< the references before this plan
};

/// The default: the schedule's intervals, no check.
struct FixedTiming {
  bool chooses() const { return false; }
  template <typename Solver, typename Planner>
  JugglerStatus decide(const TimingContext<Solver, Planner>&, ImpactRecord&) {
    return JugglerStatus::kOk;
  }
  double latest_impact_time(const Schedule& schedule, int j) const { return schedule.latest_impact_time(j); }
};

}  // namespace juggler::juggling
