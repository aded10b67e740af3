#pragma once
// What a simulator or a robot driver sees of the juggling loop (docs/architecture.md):
// the loop is told the ball's state (what a sensor reports) and is asked for the two
// paddle references. Any loop (juggling::BasicJuggler with the user's collaborators, or
// the user's own) implements this interface; the simulator holds a Loop.
//
//   loop.start(0.0, initial);                               // plans impact 1
//   loop.reference(kRight, t, sample);                      // at 1 kHz, no allocation
//   loop.replan(t_state, estimate, t_now);                  // a better estimate during the flight
//   loop.on_impact_state(1, t1, t_state, state, t_now);     // after impact 1: plans impact 2
#include <array>
#include <cmath>
#include <string>
#include <type_traits>

#include <juggler/ball/aerodynamics.h>
#include <juggler/ball/rebound.h>
#include <juggler/ball/state.h>
#include <juggler/batting/impact_plan.h>
#include <juggler/core/status.h>
#include <juggler/core/types.h>
#include <juggler/juggling/interval_decision.h>
#include <juggler/juggling/schedule.h>
#include <juggler/planning/min_accel_segment.h>

namespace juggler::planning {
class PaddleTrajectory;  // planning/paddle_trajectory.h
}  // namespace juggler::planning

namespace juggler::juggling {

inline constexpr int kRight = 0;
inline constexpr int kLeft = 1;
inline const char* paddle_name(int k) { return k == kRight ? "right" : k == kLeft ? "left" : "none"; }

/// How good the loop's plan is. The last impact reached, and a re-plan refused because
/// the coming impact is committed, are kOk with the detail in LoopOutcome::action.
enum class JugglerStatus : int {
  kOk = 0,
  kDegraded = 1,            ///< the impact plan or a segment is usable but degraded
  kInfeasible = 2,          ///< the plan is beyond the robot's limits (feasibility preview, docs/timing.md); kept, reported
  kInvalidInput = -1,       ///< NaN state or time, impact index out of order
  kImpactFailed = -2,       ///< the impact solver refused (see the record's plan.status)
  kPlanningFailed = -3,     ///< a paddle segment could not be planned
  kTooLate = -4,            ///< the state arrived after the next impact's time
  kInfeasibleRefused = -5,  ///< the plan is beyond the robot's limits and the timing refuses it (docs/timing.md)
};
JUGGLER_STATUS_NAMES(JugglerStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kDegraded, "degraded: impact plan or segment usable but not converged"),
    JUGGLER_STATUS_ROW(kInfeasible, "infeasible: the plan is beyond the robot's limits (kept)"),
    JUGGLER_STATUS_ROW(kInvalidInput, "invalid input: non-finite state or time, or impact out of order"),
    JUGGLER_STATUS_ROW(kImpactFailed, "impact solve failed"),
    JUGGLER_STATUS_ROW(kPlanningFailed, "paddle segment planning failed"),
    JUGGLER_STATUS_ROW(kTooLate, "ball state too late: the next impact's time has already passed"),
    JUGGLER_STATUS_ROW(kInfeasibleRefused, "infeasible, refused: the plan is beyond the robot's limits"));

/// What a call of Loop::on_impact_state or Loop::replan did, beside its status: the
/// detail of a kOk that planned nothing. Not a status.
enum class LoopAction : int {
  kPlanned = 0,    ///< it planned, or tried to (the status says how that went)
  kFinished = 1,   ///< on_impact_state after the last impact: nothing more to plan (kOk)
  kCommitted = 2,  ///< replan within commit_time of the coming impact: the plan kept, nothing changed (kOk)
};
JUGGLER_ENUM_NAMES(LoopAction,
    JUGGLER_STATUS_ROW(kPlanned, "planned"),
    JUGGLER_STATUS_ROW(kFinished, "finished: last impact reached"),
    JUGGLER_STATUS_ROW(kCommitted, "committed: the coming impact is past its commit time, plan kept"));

/// The outcome of Loop::on_impact_state and Loop::replan.
struct LoopOutcome {
  JugglerStatus status = JugglerStatus::kOk;
  LoopAction action = LoopAction::kPlanned;
};

/// What the loop decided for one impact (1-based index).
struct ImpactRecord {
  int index = 0;
  int paddle = kRight;
  double planned_time = 0.0;     ///< the impact time the plan aims at
  double plan_time = 0.0;        ///< when the (last) plan was made
  double state_time = 0.0;       ///< time of the ball state it was planned from
  Vec3 target = Vec3::Zero();    ///< p_des of this impact's throw
  bool has_target = false;       ///< false: the schedule has no target (fallback used)
  double dt_out = 0.0;           ///< interval stage 2 planned with
  double next_interval = 0.0;    ///< the flight after this impact: impact j+1 is planned this long after it
  Vec3 expected_position = Vec3::Zero();  ///< docs/model.md section 7: stage-1 prediction (j = 1) or p_des of j-1
  int replans = 0;               ///< re-solves during the flight after the first plan
  batting::ImpactPlan plan;
  IntervalDecision timing;       ///< the timing's decision (docs/timing.md)
};

/// The two paddles' rest poses (docs/model.md section 4): right (0, 0, -0.1), left
/// (0.7, 0, -0.1), R0 = I.
std::array<planning::MotionState, 2> default_rest();

struct JugglerConfig {
  Schedule schedule;
  std::array<planning::MotionState, 2> rest = default_rest();
  /// replan(): the coming impact is committed (no more re-plans) this long before it (s).
  double commit_time = 0.05;
  /// A state that arrives less than this before the next impact is too late (s).
  double min_lead_time = 1e-3;
  /// Records kept (the most recent ones; >= 2): a run of any length has bounded memory.
  int history = 64;
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

class Loop {
 public:
  virtual ~Loop() = default;
  virtual const JugglerConfig& config() const = 0;
  /// The initial ball state (at t_state); plans impact 1. Paddles start at rest.
  virtual JugglerStatus start(double t_state, const ball::BallState& measured) = 0;
  /// The ball state after impact j (1-based) at t_state (the impact instant or later),
  /// delivered at t_now >= t_state; t_impact is when impact j really happened. Plans
  /// impact j + 1 and re-plans both paddles from t_now.
  /// After the last impact: kOk, LoopAction::kFinished (nothing planned).
  virtual LoopOutcome on_impact_state(int j, double t_impact, double t_state, const ball::BallState& measured,
                                      double t_now) = 0;
  /// A new estimate of the current flight (at t_state, delivered at t_now): re-solves the
  /// coming impact and re-plans the hitting paddle from its current pose and twist.
  /// Within commit_time of the impact: kOk, LoopAction::kCommitted (nothing changed).
  virtual LoopOutcome replan(double t_state, const ball::BallState& estimate, double t_now) = 0;
  /// Reference of paddle k at time t: pose, twist, acceleration. No allocation.
  virtual planning::PlanStatus reference(int k, double t, planning::MotionSample& out) const = 0;
  /// The trajectory reference() samples for paddle k, when the loop keeps one (the
  /// executive copies it to publish a plan, runtime/executive.h); nullptr otherwise.
  virtual const planning::PaddleTrajectory* paddle_trajectory(int k) const {
    (void)k;
    return nullptr;
  }
  /// The record of impact j, or nullptr when it is not planned (or no longer kept).
  virtual const ImpactRecord* record(int j) const = 0;
  /// 1-based index of the impact planned last (0 before start).
  virtual int planned_impacts() const = 0;
  int total_impacts() const { return config().schedule.impacts(); }
  /// The latest time impact j can be planned for (t = 0 at the start): the schedule's time,
  /// later when the loop chooses its intervals.
  virtual double latest_impact_time(int j) const { return config().schedule.latest_impact_time(j); }
  /// Replaces the planner's model of the ball's flight (constant coefficients) and of the
  /// rubber (online identification, docs/identification.md), from the next plan on. False
  /// when this loop's impact solver has another model type (nothing changes).
  virtual bool update_model(const ball::FlightModel<>& flight, const ball::ReboundModel& rebound) {
    (void)flight;
    (void)rebound;
    return false;
  }
};

}  // namespace juggler::juggling
