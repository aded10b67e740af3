// The executive (see include/juggler/runtime/executive.h, docs/runtime.md).
#include "juggler/runtime/executive.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "juggler/ball/dopri5.h"
#include "juggler/core/validate.h"

namespace juggler::runtime {

void ExecutiveOptions::validate() const {
  const Validator v("ExecutiveOptions");
  v.range("dt", dt, 1e-4, 1e-2, "a control period in [1e-4, 1e-2] s");
  v.require(interpolation == JointInterpolation::kLinear || interpolation == JointInterpolation::kCubic,
            "interpolation", static_cast<int>(interpolation), "linear or cubic");
  v.range("reference_lead", reference_lead, 0.0, 1.0, "a value in [0, 1] (fraction of dt)");
  v.range("actuation_delay", actuation_delay, 0.0, 0.1, "a delay in [0, 0.1] s");
  v.range("planning_latency", planning_latency, 0.0, 0.5, "a latency in [0, 0.5] s");
  v.positive("tracking_bound", tracking_bound, "a bound > 0 m");
  v.range("ball_lost_after", ball_lost_after, 0.01, 100.0, "a time in [0.01, 100] s");
  v.range("source_silent_after", source_silent_after, 0.005, 100.0, "a time in [0.005, 100] s");
  v.range("planner_stall_after", planner_stall_after, 0.005, 100.0, "a time in [0.005, 100] s");
  v.require(std::isfinite(stop_speed) && stop_speed > 0 && stop_speed <= 1, "stop_speed", stop_speed,
            "a fraction in (0, 1] of each joint's speed limit");
  v.require(std::isfinite(stop_acceleration) && stop_acceleration > 0 && stop_acceleration <= 1000, "stop_acceleration",
            stop_acceleration, "an acceleration in (0, 1000] rad/s^2");
}

namespace {
constexpr int kDirty = 4;
constexpr int kIndex = 3;

/// A predicted ball flight for the gaze: nodes every h from t0 to `until` (the planner's
/// flight model; at most kNodes), interpolated by cubic Hermite; beyond them, or without a
/// model, ballistic. `until` is the end of the flight the gaze can need (the impact it
/// ends in, and the time its report may take to come), so no node is flown in vain.
struct Flight {
  static constexpr int kNodes = 241;  // 1.2 s at 5 ms
  static constexpr double kStep = 0.005;
  bool valid = false;
  double t0 = 0.0;
  int n = 0;
  std::array<Vec3, kNodes> p, v;
  void predict(const ball::FlightModel<>* model, double t, const ball::BallState& x0, double until) {
    valid = x0.is_finite() && std::isfinite(t);
    t0 = t;
    n = 1;
    p[0] = x0.p;
    v[0] = x0.v;
    if (!valid || !model) return;
    ball::BallState x = x0, y;
    const double span = std::isfinite(until) ? std::max(0.0, until - t) : kStep * (kNodes - 1);
    const int nodes = std::min(kNodes, static_cast<int>(std::ceil(span / kStep)) + 2);
    for (; n < nodes; ++n) {
      if (!ball::usable(ball::integrate_dopri5_fixed(*model, x, kStep, 1, y)) || !y.is_finite()) break;
      p[static_cast<std::size_t>(n)] = y.p;
      v[static_cast<std::size_t>(n)] = y.v;
      x = y;
    }
  }
  void at(double t, Vec3& out_p, Vec3& out_v) const;
};

/// What the planner hands to the control side.
struct Snapshot {
  std::array<planning::PaddleTrajectory, 2> trajectory;
  bool has_trajectory = false;
  juggling::ImpactRecord coming;
  bool has_coming = false;
  Flight ball;   // the newest report's flight
  Flight after;  // the flight the plan throws at the coming impact
  double publish_time = 0.0;
  Snapshot() {
    for (auto& t : trajectory) t.reserve(16);
  }
};

/// How long past an impact its report may take to come (the gaze's prediction covers it).
constexpr double kReportMargin = 0.25;

/// The ballistic flight of (p, v) over tau.
void fly(const Vec3& p0, const Vec3& v0, double tau, Vec3& p, Vec3& v) {
  const Vec3 g(0.0, 0.0, -kGravity);
  p = p0 + v0 * tau + 0.5 * tau * tau * g;
  v = v0 + tau * g;
}

void Flight::at(double t, Vec3& out_p, Vec3& out_v) const {
  const double u = (t - t0) / kStep;
  if (!(u >= 0.0) || n < 2 || u >= static_cast<double>(n - 1)) {
    const int i = u >= static_cast<double>(n - 1) ? n - 1 : 0;
    fly(p[static_cast<std::size_t>(i)], v[static_cast<std::size_t>(i)], t - (t0 + kStep * i), out_p, out_v);
    return;
  }
  const int i = static_cast<int>(u);
  const double s = u - i, h = kStep;
  const Vec3 &p0 = p[static_cast<std::size_t>(i)], &p1 = p[static_cast<std::size_t>(i + 1)];
  const Vec3 &v0 = v[static_cast<std::size_t>(i)], &v1 = v[static_cast<std::size_t>(i + 1)];
  const double s2 = s * s, s3 = s2 * s;
  out_p = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * h * v0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * h * v1;
  out_v = ((6 * s2 - 6 * s) / h) * p0 + (3 * s2 - 4 * s + 1) * v0 + ((6 * s - 6 * s2) / h) * p1 + (3 * s2 - 2 * s) * v1;
}
}  // namespace

struct Executive::Impl {
  std::unique_ptr<juggling::Loop> loop;
  std::shared_ptr<BallSource> source;
  std::shared_ptr<const robot::JugglingRobot> robot;
  ExecutiveOptions options;
  std::unique_ptr<robot::Clik> clik;
  ExecutiveObserver* observer = nullptr;

  // Publication: a triple buffer (writer: service; reader: tick) and, with a planning
  // latency, the plans waiting for their publication time (writer side).
  std::array<Snapshot, 3> slots;
  std::atomic<int> mailbox{1};
  int front = 0, back = 2;
  std::array<Snapshot, 4> pending;
  int pending_count = 0;
  Snapshot staging;  // the writer's newest state (ball estimate between plans)

  // Control side.
  robot::VecX q_cmd, qd_cmd, q_next, q_tmp;
  robot::VecX q_rest, v_stop, lower, upper, weights;  // the return to rest (safe failure)
  std::atomic<double> last_service{0.0};               // the watchdog's heartbeat (service's t_now)
  double stall_t = 0.0, stall_last = 0.0;
  bool finished = false;                               // the last impact was reported: nothing more to wait for
  mutable planning::MotionSample sample;
  double last_tick = -std::numeric_limits<double>::infinity();

  // Status (written by either side; a failure is sticky).
  std::atomic<int> status{static_cast<int>(ExecutiveStatus::kNotStarted)};
  std::string message;  // service side
  bool clik_failed_node = false;
  robot::ClikStatus clik_status = robot::ClikStatus::kOk;
  double clik_fail_t = 0.0;
  ExecutiveStats stats;
  // Timing (set_timing): histograms of 1 us bins, the worst call.
  bool timing = false;
  std::array<long, 2001> tick_hist{}, service_hist{};
  double tick_worst = 0.0, service_worst = 0.0;
  static void note_time(std::array<long, 2001>& h, double& worst, double us) {
    worst = std::max(worst, us);
    ++h[static_cast<std::size_t>(std::clamp(us, 0.0, 2000.0))];
  }

  const Snapshot& published() const { return slots[static_cast<std::size_t>(front)]; }

  void fail(ExecutiveStatus s, std::string why) {
    message = std::move(why);
    status.store(static_cast<int>(s));
  }
  std::string infeasible(int j) const {
    std::ostringstream os;
    os << "impact " << j << ": the plan is beyond the robot's limits";
    if (const juggling::ImpactRecord* r = loop->record(j))
      os << " (interval " << r->timing.interval << " s; preview: peak joint speed " << r->timing.joint_speed_ratio
         << " of its limit, position margin " << r->timing.position_margin << " of the range)";
    return os.str();
  }
  void count(juggling::JugglerStatus js) {
    if (js == juggling::JugglerStatus::kInfeasible) ++stats.infeasible_plans;
    else if (juggling::is_degraded(js)) ++stats.degraded_plans;
  }

  /// The loop's current plan into `s` (writer side; may allocate).
  void capture(Snapshot& s, double publish_time) const {
    s.has_trajectory = true;
    for (int k = 0; k < 2; ++k) {
      const planning::PaddleTrajectory* t = loop->paddle_trajectory(k);
      if (!t) {
        s.has_trajectory = false;
        break;
      }
      s.trajectory[static_cast<std::size_t>(k)] = *t;
    }
    const juggling::ImpactRecord* r = loop->record(loop->planned_impacts());
    s.has_coming = r != nullptr;
    if (r) s.coming = *r;
    s.ball = staging.ball;
    s.after.valid = false;
    if (r && batting::usable(r->plan.status))
      s.after.predict(loop->flight_model(), r->planned_time, ball::BallState(r->plan.p_imp, r->plan.v_plus, r->plan.w_plus),
                      r->planned_time + r->next_interval + kReportMargin);
    s.publish_time = publish_time;
  }
  /// Hands slots[back] to the reader.
  void hand_over() {
    const int prev = mailbox.exchange(back | kDirty, std::memory_order_acq_rel);
    back = prev & kIndex;
    ++stats.publications;
  }
  void publish(double t_now, double publish_time) {
    if (publish_time <= t_now) {
      capture(slots[static_cast<std::size_t>(back)], publish_time);
      hand_over();
      return;
    }
    if (pending_count == static_cast<int>(pending.size())) {  // the oldest goes out early: counted as a publication
      slots[static_cast<std::size_t>(back)] = pending[0];
      hand_over();
      std::rotate(pending.begin(), pending.begin() + 1, pending.end());
      --pending_count;
    }
    capture(pending[static_cast<std::size_t>(pending_count++)], publish_time);
  }
  void release(double t_now) {
    int n = 0;
    while (n < pending_count && pending[static_cast<std::size_t>(n)].publish_time <= t_now + 1e-12) ++n;
    if (n == 0) return;
    slots[static_cast<std::size_t>(back)] = pending[static_cast<std::size_t>(n - 1)];  // the newest due plan
    hand_over();
    std::rotate(pending.begin(), pending.begin() + n, pending.end());
    pending_count -= n;
  }
  /// Reader: the newest handed-over plan, without waiting.
  void adopt() {
    if (mailbox.load(std::memory_order_acquire) & kDirty) {
      const int prev = mailbox.exchange(front, std::memory_order_acq_rel);
      front = prev & kIndex;
    }
  }

  planning::PlanStatus reference(int k, double t, planning::MotionSample& out) const {
    const Snapshot& s = published();
    if (s.has_trajectory) return s.trajectory[static_cast<std::size_t>(k)].sample(t, out);
    return loop->reference(k, t, out);  // a loop without trajectories: inline only
  }
  bool ball_estimate(double t, Vec3& p, Vec3& v) const {
    const Snapshot& s = published();
    if (s.after.valid && t >= s.after.t0) {
      s.after.at(t, p, v);
      return true;
    }
    if (!s.ball.valid) return false;
    s.ball.at(t, p, v);
    return true;
  }

  /// One CLIK step from q at t; node: the velocity feed-forward at t itself.
  /// One CLIK step from q at t; the gaze on the ball estimate at t_gaze (the tick's start).
  robot::ClikResult clik_step(const robot::VecX& q, double t, robot::VecX& next, bool node, double t_gaze) {
    const double dt = options.dt, ahead = options.actuation_delay;
    std::array<robot::PoseTarget, 2> targets;
    for (int k = 0; k < 2; ++k) {
      robot::PoseTarget& target = targets[static_cast<std::size_t>(k)];
      reference(k, t + ahead, sample);
      target.world_p = sample.position;
      target.world_q = sample.orientation;
      reference(k, (node ? t : t + options.reference_lead * dt) + ahead, sample);
      target.world_v = sample.linear_velocity;
      target.world_w = sample.angular_velocity;
    }
    robot::GazeTarget gaze;
    gaze.active = options.gaze && clik->gaze_frame() >= 0 && ball_estimate(t_gaze, gaze.world_p, gaze.world_v);
    return clik->step(q, targets, gaze, next);
  }
  void note(const robot::ClikResult& r) {
    const int s = static_cast<int>(r.status);
    if (s > 0) ++stats.degraded_steps;
    if (s < static_cast<int>(stats.clik_status_counts.size())) ++stats.clik_status_counts[static_cast<std::size_t>(s)];
    if (r.saturated_joints > 0) ++stats.saturated_steps;
    if (r.status == robot::ClikStatus::kVelocityLimited || r.velocity_scale < 1.0) ++stats.limited_steps;
    if (r.max_position_error > options.tracking_bound) ++stats.tracking_violations;
    stats.min_velocity_scale = std::min(stats.min_velocity_scale, r.velocity_scale);
    stats.max_tracking_error = std::max(stats.max_tracking_error, r.max_position_error);
  }
  void fail_clik(robot::ClikStatus s, bool node, double t) {
    clik_status = s;
    clik_failed_node = node;
    clik_fail_t = t;
    status.store(static_cast<int>(ExecutiveStatus::kClikFailed));
  }

  ExecutiveStatus handle(const BallReport& report, double t_now);
  /// The planned time of the coming impact (NaN: none).
  double coming_time() const {
    const juggling::ImpactRecord* r = loop->record(loop->planned_impacts());
    return r ? r->planned_time : std::numeric_limits<double>::quiet_NaN();
  }
  ExecutiveStatus watch(double t_now);
  ExecutiveStatus stop_step(double t, JointCommand& c);
};

/// The planner side's watchdogs (after the reports due now): a silent source, a lost ball.
ExecutiveStatus Executive::Impl::watch(double t_now) {
  const double li = source->last_input_time();
  if (std::isfinite(li) && t_now - li > options.source_silent_after) {
    std::ostringstream os;
    os << "the ball source fell silent: nothing received for " << t_now - li << " s (the last input at t = " << li
       << " s; source_silent_after = " << options.source_silent_after << " s), at t = " << t_now << " s";
    fail(ExecutiveStatus::kSourceSilent, os.str());
    return ExecutiveStatus::kSourceSilent;
  }
  const double ld = source->last_detection_time();
  if (std::isfinite(ld) && t_now - ld > options.ball_lost_after) {
    std::ostringstream os;
    os << "ball lost: not seen for " << t_now - ld << " s (the last detection at t = " << ld
       << " s; ball_lost_after = " << options.ball_lost_after << " s), at t = " << t_now << " s";
    fail(ExecutiveStatus::kBallLost, os.str());
    return ExecutiveStatus::kBallLost;
  }
  const juggling::ImpactRecord* r = loop->record(loop->planned_impacts());
  if (!finished && r && t_now > r->planned_time + options.ball_lost_after) {
    std::ostringstream os;
    os << "ball lost: impact " << r->index << " (" << juggling::paddle_name(r->paddle) << " paddle), planned at t = "
       << r->planned_time << " s, has no report " << t_now - r->planned_time << " s later (ball_lost_after = "
       << options.ball_lost_after << " s)";
    fail(ExecutiveStatus::kBallLost, os.str());
    return ExecutiveStatus::kBallLost;
  }
  return ExecutiveStatus::kOk;
}

/// After a failure: each joint towards the rest configuration, speed and acceleration
/// bounded, clamped to its limits; locked joints hold. No allocation.
ExecutiveStatus Executive::Impl::stop_step(double t, JointCommand& c) {
  const double dt = options.dt, a = options.stop_acceleration;
  bool moving = false;
  for (Eigen::Index i = 0; i < q_cmd.size(); ++i) {
    const double q = q_cmd[i], v = qd_cmd[i];
    if (!(weights[i] > 0.0)) {  // locked: it stays
      c.q[i] = q;
      c.qd[i] = 0.0;
      c.qdd[i] = -v / dt;
      continue;
    }
    const double target = q_rest[i], d = target - q;
    const double v_des = std::copysign(std::min(v_stop[i], std::sqrt(2.0 * a * std::abs(d))), d);
    double v_new = v + std::clamp(v_des - v, -a * dt, a * dt);
    double q_new = q + 0.5 * (v + v_new) * dt;
    const bool passed = d == 0.0 || (d > 0.0 ? q_new >= target : q_new <= target);
    // Arriving (the last steps pass the target at |v| <= 2 a dt): there, at rest.
    if (passed && std::abs(v_new) <= 4.0 * a * dt) q_new = target, v_new = 0.0;
    if (q_new < lower[i] || q_new > upper[i]) q_new = std::clamp(q_new, lower[i], upper[i]), v_new = 0.0;
    moving = moving || q_new != target || v_new != 0.0;
    c.q[i] = q_new;
    c.qd[i] = v_new;
    c.qdd[i] = (v_new - v) / dt;
  }
  q_cmd = c.q;
  qd_cmd = c.qd;
  c.t = t + dt;
  return moving ? ExecutiveStatus::kStopping : ExecutiveStatus::kStopped;
}

Executive::Executive(std::unique_ptr<juggling::Loop> loop, std::shared_ptr<BallSource> source,
                     std::shared_ptr<const robot::JugglingRobot> robot, const ExecutiveOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.validate();
  if (!loop) throw std::invalid_argument("Executive: no juggling loop given");
  if (!source) throw std::invalid_argument("Executive: no ball source given");
  if (robot) {
    const double clik_dt = robot->clik_options().dt;
    if (std::abs(clik_dt - options.dt) > 1e-12 * options.dt) {
      std::ostringstream os;
      os << "ExecutiveOptions.dt = " << options.dt << ": expected the robot's CLIK step (robot clik.dt = " << clik_dt
         << " s): CLIK integrates one control period per step, so the two must agree (docs/runtime.md)";
      throw std::invalid_argument(os.str());
    }
  }
  Impl& m = *impl_;
  m.loop = std::move(loop);
  m.source = std::move(source);
  m.robot = std::move(robot);
  m.options = options;
  if (m.robot) {
    m.clik = m.robot->make_clik();
    for (robot::VecX* v : {&m.q_cmd, &m.q_next, &m.q_tmp}) *v = m.robot->rest_configuration();
    m.qd_cmd = robot::VecX::Zero(m.robot->rest_configuration().size());
    const robot::RobotModel& model = *m.robot->model();
    m.q_rest = m.robot->rest_configuration();
    m.weights = m.clik->weights();
    m.lower = model.lower_limits();
    m.upper = model.upper_limits();
    m.v_stop = model.velocity_limits();
    for (Eigen::Index i = 0; i < m.v_stop.size(); ++i) {
      const double v = m.v_stop[i];
      m.v_stop[i] = options.stop_speed * (std::isfinite(v) && v > 0.0 ? v : 1.0);
      if (!std::isfinite(m.lower[i])) m.lower[i] = -std::numeric_limits<double>::max();
      if (!std::isfinite(m.upper[i])) m.upper[i] = std::numeric_limits<double>::max();
    }
  }
}
Executive::~Executive() = default;
Executive::Executive(Executive&&) noexcept = default;
Executive& Executive::operator=(Executive&&) noexcept = default;

ExecutiveStatus Executive::start(double t0, const ball::BallState& initial, const JointState* measured) {
  Impl& m = *impl_;
  m.stats = ExecutiveStats();
  m.tick_hist.fill(0);
  m.service_hist.fill(0);
  m.tick_worst = m.service_worst = 0.0;
  m.message.clear();
  m.pending_count = 0;
  m.last_tick = -std::numeric_limits<double>::infinity();
  m.last_service.store(t0);
  m.finished = false;
  m.status.store(static_cast<int>(ExecutiveStatus::kNotStarted));
  if (!std::isfinite(t0) || !initial.is_finite()) {
    m.fail(ExecutiveStatus::kInvalidInput, "start: the time or the initial ball state is not finite");
    return ExecutiveStatus::kInvalidInput;
  }
  if (m.robot && measured) {
    const auto n = m.q_cmd.size();
    if (measured->q.size() != n || !measured->q.allFinite() ||
        (measured->qd.size() != 0 && (measured->qd.size() != n || !measured->qd.allFinite()))) {
      m.fail(ExecutiveStatus::kInvalidInput, "start: the measured joint state is not finite or has the wrong size (" +
                                                 std::to_string(n) + " joints expected)");
      return ExecutiveStatus::kInvalidInput;
    }
  }
  const juggling::JugglerStatus js = m.loop->start(t0, initial);
  if (js == juggling::JugglerStatus::kInfeasibleRefused) {
    m.fail(ExecutiveStatus::kInfeasibleRefused, m.infeasible(1) + ", refused before execution");
    return ExecutiveStatus::kInfeasibleRefused;
  }
  if (!juggling::usable(js)) {
    const juggling::ImpactRecord* r1 = m.loop->record(1);
    m.fail(ExecutiveStatus::kPlanningFailed,
           std::string("impact 1: ") + juggling::to_string(js) +
               (r1 ? std::string(" (") + batting::to_string(r1->plan.status) + ")" : ""));
    return ExecutiveStatus::kPlanningFailed;
  }
  m.count(js);
  ++m.stats.plans;
  m.source->reset(t0, initial);
  if (const juggling::ImpactRecord* r1 = m.loop->record(1)) m.source->on_plan(*r1);
  if (m.robot) {
    m.q_cmd = measured ? measured->q : m.robot->rest_configuration();
    if (measured && measured->qd.size() == m.q_cmd.size()) m.qd_cmd = measured->qd;
    else m.qd_cmd.setZero();
  }
  m.staging.ball.predict(m.loop->flight_model(), t0, initial, m.coming_time() + kReportMargin);
  // The first plan is the control side's at once (nothing else runs yet).
  m.mailbox.store(1);
  m.front = 0;
  m.back = 2;
  m.capture(m.slots[0], t0);
  m.status.store(static_cast<int>(ExecutiveStatus::kOk));
  return ExecutiveStatus::kOk;
}

ExecutiveStatus Executive::Impl::handle(const BallReport& report, double t_now) {
  juggling::Loop& L = *loop;
  if (observer) observer->on_report(report);
  {  // online identification (docs/identification.md): the planner's model changed
    ball::FlightModel<> flight;
    ball::ReboundModel rebound;
    if (source->take_model_update(flight, rebound)) {
      if (L.update_model(flight, rebound)) ++stats.model_updates;
      else ++stats.model_updates_refused;
    }
  }
  const double t_plan = t_now + options.planning_latency;
  planning::MotionSample before[2];  // the references before a plan change (docs/perception.md)
  for (int p = 0; p < 2; ++p) L.reference(p, t_plan, before[p]);
  const bool first = report.kind == BallReport::Kind::kAfterImpact;
  juggling::JugglerStatus js;
  if (first) {
    if (report.impact != L.planned_impacts()) {  // stale: that impact is planned already
      ++stats.stale_reports;
      return ExecutiveStatus::kOk;
    }
    const juggling::LoopOutcome o = L.on_impact_state(report.impact, report.t_impact, report.t_state, report.state, t_plan);
    if (o.action == juggling::LoopAction::kFinished) {
      finished = true;
      return ExecutiveStatus::kOk;
    }
    js = o.status;
  } else {
    if (report.impact != L.planned_impacts() - 1) {  // an estimate of a flight that has ended (the source's own count)
      ++stats.stale_reports;
      return ExecutiveStatus::kOk;
    }
    const juggling::LoopOutcome o = L.replan(report.t_state, report.state, t_plan);
    if (o.action == juggling::LoopAction::kCommitted) return ExecutiveStatus::kOk;
    js = o.status;
    if (juggling::usable(js)) ++stats.replans;
  }
  if (js == juggling::JugglerStatus::kInfeasibleRefused) {
    fail(ExecutiveStatus::kInfeasibleRefused, infeasible(L.planned_impacts()) + ", refused before execution");
    return ExecutiveStatus::kInfeasibleRefused;
  }
  if (!juggling::usable(js)) {
    std::ostringstream os;
    os << "ball state after impact " << report.impact << " (t = " << t_now << "): " << juggling::to_string(js);
    const juggling::ImpactRecord* r = L.record(L.planned_impacts());
    if (js == juggling::JugglerStatus::kImpactFailed && r) os << " (" << batting::to_string(r->plan.status) << ")";
    fail(ExecutiveStatus::kPlanningFailed, os.str());
    return ExecutiveStatus::kPlanningFailed;
  }
  count(js);
  if (first) ++stats.plans;
  const int j = L.planned_impacts();
  if (const juggling::ImpactRecord* r = L.record(j)) source->on_plan(*r);
  staging.ball.predict(L.flight_model(), report.t_state, report.state, coming_time() + kReportMargin);
  double ja = 0.0, jw = 0.0;
  for (int p = 0; p < 2; ++p) {
    planning::MotionSample after;
    L.reference(p, t_plan, after);
    ja = std::max(ja, (after.linear_acceleration - before[p].linear_acceleration).norm());
    jw = std::max(jw, (after.angular_acceleration - before[p].angular_acceleration).norm());
  }
  if (first) {
    stats.max_plan_accel_jump = std::max(stats.max_plan_accel_jump, ja);
  } else {
    stats.max_accel_jump = std::max(stats.max_accel_jump, ja);
    stats.max_angular_accel_jump = std::max(stats.max_angular_accel_jump, jw);
  }
  if (observer) observer->on_plan(report, j, first, ja, jw);
  publish(t_now, t_plan);
  return ExecutiveStatus::kOk;
}

ExecutiveStatus Executive::service(double t_now) {
  Impl& m = *impl_;
  const ExecutiveStatus s = status();
  if (s != ExecutiveStatus::kOk) return s;
  if (!std::isfinite(t_now)) return ExecutiveStatus::kInvalidInput;
  m.last_service.store(t_now, std::memory_order_relaxed);
  const auto w0 = m.timing ? std::chrono::steady_clock::now() : std::chrono::steady_clock::time_point();
  const long published = m.stats.publications;
  m.release(t_now);
  BallReport report;
  ExecutiveStatus out = ExecutiveStatus::kOk;
  while (m.source->poll(t_now + 1e-12, report)) {
    out = m.handle(report, t_now);
    if (out != ExecutiveStatus::kOk) break;
  }
  if (out == ExecutiveStatus::kOk) out = m.watch(t_now);
  if (m.timing && m.stats.publications != published)
    Impl::note_time(m.service_hist, m.service_worst,
                    std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - w0).count());
  return out;
}

ExecutiveStatus Executive::tick(double t, const JointState& measured, JointCommand& command) {
  Impl& m = *impl_;
  if (!m.timing) return tick_untimed(t, measured, command);
  const auto w0 = std::chrono::steady_clock::now();
  const ExecutiveStatus s = tick_untimed(t, measured, command);
  Impl::note_time(m.tick_hist, m.tick_worst,
                  std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - w0).count());
  return s;
}

ExecutiveStatus Executive::tick_untimed(double t, const JointState& measured, JointCommand& command) {
  Impl& m = *impl_;
  const ExecutiveStatus s = status();
  if (s == ExecutiveStatus::kNotStarted) return s;
  if (!std::isfinite(t) || !(t > m.last_tick)) return ExecutiveStatus::kInvalidInput;
  const double dt = m.options.dt;
  if (m.robot) {
    const auto n = m.q_cmd.size();
    if (measured.q.size() != n || !measured.q.allFinite() || command.q.size() != n || command.qd.size() != n ||
        command.qdd.size() != n)
      return ExecutiveStatus::kInvalidInput;
  }
  if (s == ExecutiveStatus::kOk) {  // the watchdog of the planner side
    const double last = m.last_service.load(std::memory_order_relaxed);
    if (t - last > m.options.planner_stall_after) {
      m.stall_t = t;
      m.stall_last = last;
      m.status.store(static_cast<int>(ExecutiveStatus::kPlannerStalled));
    }
  }
  if (status() != ExecutiveStatus::kOk) {  // a failure: to rest (the cause stays in status())
    m.last_tick = t;
    ++m.stats.ticks;
    if (!m.robot) return status();
    return m.stop_step(t, command);
  }
  m.adopt();
  m.last_tick = t;
  ++m.stats.ticks;
  command.t = t + dt;
  if (!m.robot) return ExecutiveStatus::kOk;
  // CLIK from the commanded state (a position-controlled robot's practice; the measured
  // state starts it, start()).
  const robot::ClikResult r = m.clik_step(m.q_cmd, t, m.q_next, false, t);
  if (static_cast<int>(r.status) < 0) {
    m.fail_clik(r.status, false, t);
    return ExecutiveStatus::kClikFailed;
  }
  m.note(r);
  if (m.options.interpolation == JointInterpolation::kCubic) {
    // The node velocity: the CLIK joint velocity at the set point itself (C1 motion).
    const robot::ClikResult n = m.clik_step(m.q_next, t + dt, m.q_tmp, true, t);
    if (static_cast<int>(n.status) < 0) {
      m.fail_clik(n.status, true, t);
      return ExecutiveStatus::kClikFailed;
    }
    command.qd = m.clik->qdot();
  } else {
    command.qd = (m.q_next - m.q_cmd) / dt;
  }
  command.qdd = (command.qd - m.qd_cmd) / dt;
  command.q = m.q_next;
  m.q_cmd = m.q_next;
  m.qd_cmd = command.qd;
  return ExecutiveStatus::kOk;
}

planning::PlanStatus Executive::reference(int k, double t, planning::MotionSample& out) const {
  return impl_->reference(k, t, out);
}
planning::PlanStatus Executive::command_reference(int k, double t, planning::MotionSample& out) const {
  return impl_->reference(k, t + impl_->options.actuation_delay, out);
}
bool Executive::ball_estimate(double t, Vec3& p, Vec3& v) const { return impl_->ball_estimate(t, p, v); }

JointCommand Executive::make_command() const {
  JointCommand c;
  const auto n = impl_->robot ? impl_->robot->rest_configuration().size() : 0;
  c.q = impl_->robot ? impl_->robot->rest_configuration() : robot::VecX();
  c.qd = robot::VecX::Zero(n);
  c.qdd = robot::VecX::Zero(n);
  return c;
}

ExecutiveStatus Executive::status() const { return static_cast<ExecutiveStatus>(impl_->status.load()); }
std::string Executive::message() const {
  const Impl& m = *impl_;
  if (status() == ExecutiveStatus::kClikFailed)
    return std::string(m.clik_failed_node ? "CLIK node step: " : "CLIK step: ") + robot::to_string(m.clik_status);
  if (status() == ExecutiveStatus::kPlannerStalled) {
    std::ostringstream os;
    os << "the planner stalled: no service() call for " << m.stall_t - m.stall_last << " s (the last at t = "
       << m.stall_last << " s; planner_stall_after = " << m.options.planner_stall_after << " s), at t = " << m.stall_t
       << " s";
    return os.str();
  }
  return m.message;
}
const ExecutiveStats& Executive::stats() const { return impl_->stats; }
const ExecutiveOptions& Executive::options() const { return impl_->options; }
juggling::Loop& Executive::loop() { return *impl_->loop; }
const juggling::Loop& Executive::loop() const { return *impl_->loop; }
BallSource& Executive::source() { return *impl_->source; }
const robot::JugglingRobot* Executive::robot() const { return impl_->robot.get(); }
void Executive::set_observer(ExecutiveObserver* observer) { impl_->observer = observer; }
void Executive::set_timing(bool on) { impl_->timing = on; }

namespace {
double percentile(const std::array<long, 2001>& h, double q, long& n) {
  n = 0;
  for (long c : h) n += c;
  if (n == 0) return 0.0;
  const double want = q * static_cast<double>(n);
  long seen = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    seen += h[i];
    if (static_cast<double>(seen) >= want) return static_cast<double>(i) + 1.0;  // the bin's upper edge
  }
  return static_cast<double>(h.size());
}
}  // namespace

CallTiming Executive::timing() const {
  const Impl& m = *impl_;
  CallTiming c;
  c.tick_p50_us = percentile(m.tick_hist, 0.5, c.ticks);
  c.tick_p99_us = percentile(m.tick_hist, 0.99, c.ticks);
  c.tick_worst_us = m.tick_worst;
  c.service_p99_us = percentile(m.service_hist, 0.99, c.services);
  c.service_worst_us = m.service_worst;
  return c;
}

}  // namespace juggler::runtime
