// The closed-loop simulator (see include/juggler/sim/simulator.h).
#include "juggler/sim/simulator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "juggler/core/validate.h"

namespace juggler::sim {

namespace {
/// An exception of the recorder, told apart from the run's own: SimStatus::kOutputFailed
/// (the others are kInternalError).
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
/// Calls the recorder; its exceptions become OutputError.
template <typename F>
void to_recorder(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    throw OutputError(e.what());
  }
}
}  // namespace

ball::Dopri5Options SimOptions::tight_flight() {
  ball::Dopri5Options o;
  o.rtol = 1e-12;
  o.atol = 1e-12;
  o.event_tolerance = 1e-13;
  return o;
}

void SimOptions::validate() const {
  const Validator v("SimOptions");
  v.range("dt", dt, 1e-4, 1e-2, "a tick in [1e-4, 1e-2] s");
  v.require(std::isfinite(miss_window) && miss_window > 0 && miss_window <= 1, "miss_window", miss_window,
            "a value in (0, 1] s");
  v.positive("time_margin", time_margin, "a finite value > 0 s");
  v.require(max_impacts >= 0, "max_impacts", max_impacts, "an integer >= 0 (0: the schedule's count)");
  v.require(keep_impacts >= 0, "keep_impacts", keep_impacts, "an integer >= 0 (0: all)");
  v.require(log_every >= 0, "log_every", log_every, "an integer >= 0");
  v.range("actuation_delay", actuation_delay, 0.0, 0.1, "a delay in [0, 0.1] s");
  v.range("planning_latency", planning_latency, 0.0, 0.5, "a latency in [0, 0.5] s");
  envelope.validate();
  if (const char* m = flight.check()) v.fail("flight", m);
}

namespace {
// ---- Perception (docs/perception.md) ----------------------------------------
/// What the plans of one impact were made from (ImpactOutcome::estimate_*).
struct PlanInfo {
  double t_state = 0.0, p_err = 0.0, v_err = 0.0, p_sd = 0.0, v_sd = 0.0, nees = 0.0;
  double first_p_err = 0.0, first_v_err = 0.0, jump = 0.0;
};
/// The report a plan was made from, against its truth label (NaN without one).
void note_estimate(const BallReport& r, const ball::BallState* truth, PlanInfo& info, bool first) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  info.t_state = r.t_state;
  info.p_sd = std::sqrt(std::max(0.0, r.covariance.topLeftCorner<3, 3>().trace()));
  info.v_sd = std::sqrt(std::max(0.0, r.covariance.bottomRightCorner<3, 3>().trace()));
  info.p_err = info.v_err = info.nees = nan;
  if (truth) {
    Vec6 e;
    e << r.state.p - truth->p, r.state.v - truth->v;
    info.p_err = e.head<3>().norm();
    info.v_err = e.tail<3>().norm();
    const Eigen::LDLT<Mat6> ldlt(r.covariance);
    if (ldlt.info() == Eigen::Success && ldlt.isPositive() && (ldlt.vectorD().array() > 0).all())
      info.nees = e.dot(ldlt.solve(e));
  }
  if (first) {
    info.first_p_err = info.p_err;
    info.first_v_err = info.v_err;
    info.jump = 0.0;
  }
}
// ----------------------------------------------------------------------------------------

/// The outcome of a planned impact against its record (the plan, the estimate it was made
/// from): the paddle at the contact (true surface centre pp, normal nrm, origin velocity v_o).
void fill_planned(ImpactOutcome& o, const juggling::ImpactRecord& r, const PlanInfo& info, const Vec3& pp,
                  const Vec3& nrm, const Vec3& v_o) {
  o.next_interval = r.next_interval;
  o.timing = r.timing;
  o.planned_paddle = r.paddle;
  o.planned_time = r.planned_time;
  o.planned_point = r.plan.p_imp;
  o.expected = r.expected_position;
  o.target = r.target;
  o.dt_out = r.dt_out;
  o.replans = r.replans;
  // perception (docs/perception.md)
  o.estimate_time = info.t_state;
  o.estimate_position_error = info.p_err;
  o.estimate_velocity_error = info.v_err;
  o.estimate_position_sd = info.p_sd;
  o.estimate_velocity_sd = info.v_sd;
  o.estimate_nees = info.nees;
  o.first_estimate_position_error = info.first_p_err;
  o.first_estimate_velocity_error = info.first_v_err;
  o.accel_jump = info.jump;
  o.planned_paddle_speed = r.plan.world_v_paddle.norm();
  o.paddle_position_error = (pp - r.plan.world_p_paddle).norm();
  o.paddle_orientation_error = std::acos(std::clamp(nrm.dot(r.plan.normal), -1.0, 1.0));
  o.paddle_velocity_error = (v_o - r.plan.world_v_paddle).norm();
  o.error = (o.point - o.expected).norm();
  o.plan_error = (o.point - o.planned_point).norm();
}

}  // namespace

/// The plant: the world, the paddles (the robot's joints), the sensor; it drives the
/// executive through the calls a robot driver makes (docs/runtime.md).
struct Simulator::Impl : runtime::ExecutiveObserver {
  World world;
  std::unique_ptr<runtime::Executive> exec;
  std::unique_ptr<PaddleSource> paddles;
  std::unique_ptr<BallSensor> sensor;
  SimOptions options;

  // ---- one run's state --------------------------------------------------------------
  SimResult* res = nullptr;
  Recorder* rec = nullptr;
  int n = 0;                 // impacts to run
  int contacts = 0;          // true impacts so far
  ball::BallState ball;      // the true ball
  PlanInfo plan_info[4];     // what the plans of each impact were made from (metrics)
  runtime::JointState measured;
  runtime::JointCommand command;
  TraceRow row;
  bool done = false;

  /// The true surface frame of paddle k at t (the commanded frame with the world's offset).
  void surface(int k, double t, Vec3& p, Mat3& R) const {
    paddles->pose(k, t, p, R);
    const Eigen::Isometry3d& off = world.paddle_offset[static_cast<std::size_t>(k)];
    p += R * off.translation();
    R = R * off.linear();
  }
  /// Velocity of paddle k's surface at world point c, at t.
  Vec3 surface_velocity(int k, double t, const Vec3& c, Vec3& v_origin) const {
    Vec3 p, v, w;
    Mat3 R;
    paddles->pose(k, t, p, R);
    paddles->twist(k, t, v, w);
    v_origin = v;
    return v + w.cross(c - p);
  }

  struct Geometry {
    const Impl* self;
    double floor_z, r_ball;
  };
  static Eigen::Vector3d event_values(const void* ctx, double t, const ball::BallState& x) {
    const Geometry* g = static_cast<const Geometry*>(ctx);
    Eigen::Vector3d out;
    out[0] = x.p.z() - g->floor_z;
    for (int k = 0; k < 2; ++k) {
      Vec3 p;
      Mat3 R;
      g->self->surface(k, t, p, R);
      out[1 + k] = R.col(2).dot(x.p - p) - g->r_ball;
    }
    return out;
  }

  // ---- the executive's observer: metrics of the plans (labels stay here) -------------
  void on_report(const BallReport& report) override { sensor->on_report(report); }
  void on_plan(const BallReport& report, int j, bool first, double ja, double) override {
    PlanInfo& info = plan_info[j % 4];
    ball::BallState truth;
    const bool has_truth = sensor->truth(report, truth);
    note_estimate(report, has_truth ? &truth : nullptr, info, first);
    if (!first) info.jump = std::max(info.jump, ja);
  }

  void fail(SimStatus s, const std::string& msg) {
    res->status = s;
    res->message = msg;
    done = true;
  }
  void record_row(double t);
  bool begin(const ball::BallState& initial, const std::string& name);
  bool sense_and_plan(double t0);
  bool command_robot(double t0, double dt);
  bool fly(double t0, double t1, const ContactEvents& events);
  void on_contact(int pk, double t, const Vec3& pp, const Mat3& R, const Vec3& v_c, const Vec3& v_o, const Vec3& rel);
  void complete(double t);
  bool check_missed(double t1);
  void finish_stats();
  void run_loop(const ball::BallState& initial, Recorder* recorder, const std::string& name, SimResult& result);
};

Simulator::Simulator(World world, std::unique_ptr<juggling::Loop> loop, std::unique_ptr<PaddleSource> paddles,
                     std::unique_ptr<BallSensor> sensor, const SimOptions& options)
    : impl_(std::make_unique<Impl>()) {
  world.validate();
  options.validate();
  if (!loop) throw std::invalid_argument("Simulator: no juggling loop given");
  if (!paddles) throw std::invalid_argument("Simulator: no paddle source given");
  if (!sensor) throw std::invalid_argument("Simulator: no ball sensor given");
  if (loop->total_impacts() == juggling::kUntilStopped && options.max_impacts == 0)
    throw std::invalid_argument("SimOptions.max_impacts = 0: expected a count > 0 for a pattern repeated until stopped");
  std::shared_ptr<const robot::JugglingRobot> robot = paddles->robot_ptr();
  if (robot && std::abs(robot->clik_options().dt - options.dt) > 1e-12 * options.dt) {
    std::ostringstream os;
    os << "SimOptions.dt = " << options.dt << ": expected the robot's CLIK step (robot clik.dt = "
       << robot->clik_options().dt
       << " s): the simulator ticks the executive once per CLIK step, and a CLIK step of another length would "
          "lag or lead the references (docs/runtime.md)";
    throw std::invalid_argument(os.str());
  }
  runtime::ExecutiveOptions eo;
  eo.dt = options.dt;
  paddles->configure(eo);
  eo.actuation_delay = options.actuation_delay;
  eo.planning_latency = options.planning_latency;
  eo.tracking_bound = options.envelope.tracking_error;
  impl_->exec = std::make_unique<runtime::Executive>(std::move(loop), sensor->source(), std::move(robot), eo);
  impl_->exec->set_observer(impl_.get());
  impl_->world = std::move(world);
  impl_->paddles = std::move(paddles);
  impl_->sensor = std::move(sensor);
  impl_->options = options;
  impl_->command = impl_->exec->make_command();
  impl_->measured.q = impl_->command.q;
  impl_->measured.qd = impl_->command.qd;
}
Simulator::~Simulator() = default;
Simulator::Simulator(Simulator&&) noexcept = default;
Simulator& Simulator::operator=(Simulator&&) noexcept = default;

const World& Simulator::world() const { return impl_->world; }
const SimOptions& Simulator::options() const { return impl_->options; }
juggling::Loop& Simulator::loop() { return impl_->exec->loop(); }
const PaddleSource& Simulator::paddles() const { return *impl_->paddles; }
BallSensor& Simulator::sensor() { return *impl_->sensor; }
runtime::Executive& Simulator::executive() { return *impl_->exec; }

SimResult Simulator::run(const ball::BallState& initial, Recorder* recorder, const std::string& name) {
  const auto wall0 = std::chrono::steady_clock::now();
  SimResult res;
  res.scheduled_impacts = impl_->exec->loop().total_impacts();
  if (impl_->options.max_impacts > 0) res.scheduled_impacts = std::min(res.scheduled_impacts, impl_->options.max_impacts);
  res.mode = std::string(impl_->paddles->name()) == "robot" ? PaddleMode::kRobot : PaddleMode::kKinematic;
  res.envelope = impl_->options.envelope;
  if (!initial.is_finite()) {
    res.status = SimStatus::kInvalidInput;
    res.message = "initial ball state is not finite";
    return res;
  }
  try {
    impl_->run_loop(initial, recorder, name, res);
  } catch (const OutputError& e) {  // a recorder's I/O error
    res.status = SimStatus::kOutputFailed;
    res.message = std::string("output failed: ") + e.what();
  } catch (const std::exception& e) {  // e.g. an allocation failure in the traces
    res.status = SimStatus::kInternalError;
    res.message = std::string("internal error: ") + e.what();
  }
  // Long runs (docs/soak.md): over every impact, streamed (errors may keep only the last ones).
  res.mean_error = res.error_windows.mean();
  res.max_error = res.error_windows.max();
  if (res.error_windows.non_finite() > 0) res.mean_error = res.max_error = std::numeric_limits<double>::quiet_NaN();
  res.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (recorder) {
    try {
      recorder->end(res);
    } catch (const std::exception& e) {
      if (res.completed()) res.status = SimStatus::kOutputFailed;
      res.message += std::string(res.message.empty() ? "" : "; ") + "output failed: " + e.what();
    }
  }
  return res;
}

void Simulator::Impl::record_row(double t) {
  row.t = t;
  row.ball_p = ball.p;
  row.ball_v = ball.v;
  planning::MotionSample s;
  for (int k = 0; k < 2; ++k) {
    Mat3 R;
    surface(k, t, row.paddle_p[static_cast<std::size_t>(k)], R);
    row.paddle_n[static_cast<std::size_t>(k)] = R.col(2);
    exec->reference(k, t, s);
    row.paddle_ref[static_cast<std::size_t>(k)] = s.position;
  }
  if (!paddles->joints(t, row.q)) row.q.resize(0);
  to_recorder([&] { rec->row(row); });
}

/// The executive's statistics into the result.
void Simulator::Impl::finish_stats() {
  const runtime::ExecutiveStats& st = exec->stats();
  res->ticks = st.ticks;
  res->clik_status_counts = st.clik_status_counts;
  res->saturated_steps = st.saturated_steps;
  res->max_tracking_error = st.max_tracking_error;
  res->min_velocity_scale = st.min_velocity_scale;
  res->counts.tracking_steps = st.tracking_violations;
  res->counts.limited_steps = st.limited_steps;
  res->counts.infeasible_plans = st.infeasible_plans;
  res->counts.degraded_plans = st.degraded_plans;
  res->replans = st.replans;
  res->model_updates = st.model_updates;
  res->model_updates_refused = st.model_updates_refused;
  res->max_plan_accel_jump = st.max_plan_accel_jump;
  res->max_accel_jump = st.max_accel_jump;
  res->max_angular_accel_jump = st.max_angular_accel_jump;
}

/// The run's start: the executive plans impact 1 from the initial state; the plant starts at rest.
bool Simulator::Impl::begin(const ball::BallState& initial, const std::string& name) {
  n = res->scheduled_impacts;
  contacts = 0;
  done = false;
  ball = initial;
  for (PlanInfo& p : plan_info) p = PlanInfo();
  if (options.keep_impacts == 0) res->impacts.reserve(static_cast<std::size_t>(n));
  res->errors.reserve(static_cast<std::size_t>(options.keep_impacts > 0 ? std::min(n, options.keep_impacts) : n));
  if (rec) {
    RunInfo info;
    info.name = name;
    info.paddles = paddles->name();
    info.joint_names = paddles->joint_names();
    to_recorder([&] { rec->begin(info); });
  }
  sensor->reset(0.0, initial);
  const bool has_joints = paddles->robot_ptr() != nullptr;
  if (has_joints) {
    measured.q = paddles->robot_ptr()->rest_configuration();
    measured.qd.setZero(measured.q.size());
  }
  const runtime::ExecutiveStatus s = exec->start(0.0, initial, has_joints ? &measured : nullptr);
  if (s != runtime::ExecutiveStatus::kOk) {
    finish_stats();
    fail(s == runtime::ExecutiveStatus::kInfeasibleRefused ? SimStatus::kInfeasible : SimStatus::kPlanningFailed,
         exec->message());
    return false;
  }
  paddles->reset(*exec, 0.0, world.paddle_delay);
  plan_info[1].nees = std::numeric_limits<double>::quiet_NaN();  // the initial state itself
  return true;
}

/// Step 1 of a tick: the sensor sees the world; the executive's planner side takes the reports due now.
bool Simulator::Impl::sense_and_plan(double t0) {
  SensorView view;
  view.t = t0;
  view.ball = ball;
  for (int p = 0; p < 2; ++p) {
    Mat3 R;
    PaddleDisk& d = view.paddles[static_cast<std::size_t>(p)];
    surface(p, t0, d.world_p_centre, R);
    d.world_n = R.col(2);
    d.radius = world.paddle_radius[static_cast<std::size_t>(p)];
  }
  sensor->observe(view);
  const runtime::ExecutiveStatus s = exec->service(t0);
  if (s == runtime::ExecutiveStatus::kOk) return true;
  finish_stats();
  fail(s == runtime::ExecutiveStatus::kInfeasibleRefused ? SimStatus::kInfeasible : SimStatus::kPlanningFailed,
       exec->message());
  if (s == runtime::ExecutiveStatus::kInfeasibleRefused) res->sim_time = t0;
  return false;
}

/// Step 2: read -> update -> write: the joints measured, the executive's tick, its command to the robot.
bool Simulator::Impl::command_robot(double t0, double dt) {
  paddles->measure(t0, measured);
  const runtime::ExecutiveStatus s = exec->tick(t0, measured, command);
  if (s != runtime::ExecutiveStatus::kOk) {
    finish_stats();
    fail(SimStatus::kRobotFailed, "paddles at t = " + std::to_string(t0) + " s: " + exec->message());
    return false;
  }
  paddles->apply(command, t0, dt);
  return true;
}

/// Step 3: the true flight over the tick, contact by contact. False when the run ended.
bool Simulator::Impl::fly(double t0, double t1, const ContactEvents& events) {
  const double r_ball = world.ball_radius;
  double t = t0;
  for (int guard = 0; guard < 16 && t1 - t > 1e-13; ++guard) {
    const ball::FlightResult fr = world.flight->fly(ball, t, t1 - t, options.flight, events);
    if (!ball::usable(fr.status)) {
      finish_stats();
      fail(SimStatus::kFlightFailed, std::string("flight: ") + ball::to_string(fr.status));
      return false;
    }
    ball = fr.state;
    t = fr.t;
    if (!fr.event_hit()) break;
    if (fr.event_index == 0) {
      res->drop = DropReason::kFloor;
      res->drops = 1;
      std::ostringstream os;
      os << "drop: the ball reached the floor (z = " << world.floor_height << " m) at t = " << t << " s after "
         << contacts << " of " << n << " impacts";
      finish_stats();
      fail(SimStatus::kDropped, os.str());
      res->sim_time = t;
      return false;
    }
    // A paddle plane: on the disk, moving into it?
    const int pk = fr.event_index - 1;
    Vec3 pp;
    Mat3 R;
    surface(pk, t, pp, R);
    const Vec3 nrm = R.col(2);
    const Vec3 c = ball.p - r_ball * nrm;  // contact point on the plane
    const Vec3 rel = c - pp;
    const double radial = (rel - nrm * nrm.dot(rel)).norm();
    Vec3 v_o;
    const Vec3 v_c = surface_velocity(pk, t, c, v_o);
    if (radial > world.paddle_radius[static_cast<std::size_t>(pk)] || nrm.dot(ball.v - v_c) >= 0.0) {
      ++res->ignored_crossings;
      continue;
    }
    on_contact(pk, t, pp, R, v_c, v_o, rel);
    if (done) return false;
  }
  return true;
}

/// An impact of paddle pk at t: the world's rebound, its outcome against the plan.
void Simulator::Impl::on_contact(int pk, double t, const Vec3& pp, const Mat3& R, const Vec3& v_c, const Vec3& v_o,
                                 const Vec3& rel) {
  const juggling::Loop& L = exec->loop();
  ++contacts;
  const ball::PostImpact post = world.rebound->apply(pk, R, v_c, ball.v, ball.w);
  ImpactOutcome o;
  o.index = contacts;
  o.paddle = pk;
  o.time = t;
  o.point = ball.p;
  o.v_minus = ball.v;
  o.v_plus = post.v;
  o.paddle_speed = v_c.norm();
  o.contact_offset = rel.norm();
  o.next_interval = L.config().schedule.next_interval(contacts);
  if (const juggling::ImpactRecord* r = L.record(contacts)) fill_planned(o, *r, plan_info[contacts % 4], pp, R.col(2), v_o);
  else {
    // No plan for this contact (the ball came back unplanned): it has no expectation.
    o.planned_paddle = -1;
    o.error = 0.0;
  }
  if (o.planned_paddle >= 0 && contacts >= n) o.next_interval = 0.0;
  if (const estimation::ModelEstimate* id = sensor->identification()) {
    o.identifying = res->identifying = true;
    o.identification = res->identification = *id;
  }
  if (contacts > 1 && !res->impacts.empty()) {
    const ImpactOutcome& prev = res->impacts.back();
    o.early_by_time = prev.dt_out - (o.time - prev.time);
    o.early_by_distance = o.error;
  }
  if (o.paddle != o.planned_paddle) ++res->counts.wrong_paddle;
  if (std::abs(o.time - o.planned_time) > options.envelope.timing_error) ++res->counts.timing_impacts;
  if (o.error > options.envelope.target_error) ++res->counts.target_impacts;
  // Long runs (docs/soak.md): every error streamed; the per-impact vectors bounded by keep_impacts.
  res->error_windows.add(o.error);
  if (options.keep_impacts > 0 && static_cast<int>(res->errors.size()) >= options.keep_impacts)
    res->errors.erase(res->errors.begin());
  res->errors.push_back(o.error);
  res->impact_count = contacts;
  if (options.keep_impacts > 0 && static_cast<int>(res->impacts.size()) >= options.keep_impacts)
    res->impacts.erase(res->impacts.begin());
  res->impacts.push_back(o);
  if (rec) to_recorder([&] { rec->impact(o); });
  ball.v = post.v;
  ball.w = post.w;
  if (contacts >= n) {
    complete(t);
    return;
  }
  sensor->on_impact(contacts, t, ball);
}

/// The last impact: the run's status and message.
void Simulator::Impl::complete(double t) {
  res->sim_time = t;
  finish_stats();
  res->status = res->counts.total() > 0 ? SimStatus::kOutOfEnvelope : SimStatus::kOk;
  std::ostringstream os;
  os << "completed: " << contacts << " impacts, no drop";
  if (res->counts.total() > 0) {
    os << "; outside the envelope:";
    const EnvelopeCounts& c = res->counts;
    if (c.tracking_steps) os << " " << c.tracking_steps << " CLIK steps above " << 1e3 * res->envelope.tracking_error << " mm;";
    if (c.limited_steps) os << " " << c.limited_steps << " velocity-limited CLIK steps;";
    if (c.timing_impacts) os << " " << c.timing_impacts << " impacts off their time by > " << 1e3 * res->envelope.timing_error << " ms;";
    if (c.wrong_paddle) os << " " << c.wrong_paddle << " impacts by the other paddle;";
    if (c.target_impacts) os << " " << c.target_impacts << " impacts with an error > " << 1e3 * res->envelope.target_error << " mm;";
    if (c.degraded_plans) os << " " << c.degraded_plans << " degraded plans;";
    if (c.infeasible_plans) os << " " << c.infeasible_plans << " plans beyond the robot's limits;";
  }
  res->message = os.str();
  done = true;
  if (rec && options.log_every > 0) record_row(t);
}

/// Step 4: missed: no contact long after the planned time of the coming impact.
bool Simulator::Impl::check_missed(double t1) {
  const juggling::Loop& L = exec->loop();
  if (contacts >= L.planned_impacts()) return true;
  const juggling::ImpactRecord* r = L.record(contacts + 1);
  const double tp = r ? r->planned_time : t1;
  if (!(t1 > tp + options.miss_window)) return true;
  res->drop = DropReason::kMissed;
  res->drops = 1;
  std::ostringstream os;
  os << "drop: impact " << contacts + 1 << " planned at t = " << tp << " s (" << juggling::paddle_name(r ? r->paddle : -1)
     << " paddle) did not happen within " << options.miss_window << " s; ball at (" << ball.p.transpose() << ")";
  finish_stats();
  fail(SimStatus::kDropped, os.str());
  res->sim_time = t1;
  return false;
}

void Simulator::Impl::run_loop(const ball::BallState& initial, Recorder* recorder, const std::string& name,
                               SimResult& result) {
  res = &result;
  rec = recorder;
  if (!begin(initial, name)) return;
  const double dt = options.dt;
  const double t_last = exec->loop().latest_impact_time(n) + options.time_margin;
  const long max_ticks = static_cast<long>(std::ceil(t_last / dt)) + 1;
  const Geometry geometry{this, world.floor_height + world.ball_radius, world.ball_radius};
  const ContactEvents events{&geometry, &Impl::event_values};
  for (long k = 0; k < max_ticks; ++k) {
    const double t0 = static_cast<double>(k) * dt, t1 = static_cast<double>(k + 1) * dt;
    if (!sense_and_plan(t0) || !command_robot(t0, dt)) return;
    if (rec && options.log_every > 0 && k % options.log_every == 0) record_row(t0);
    if (!fly(t0, t1, events) || !check_missed(t1)) return;
    res->sim_time = t1;
  }
  finish_stats();
  res->drop = DropReason::kMissed;
  res->drops = 1;
  fail(SimStatus::kDropped, "drop: the run passed the last scheduled impact time without completing");
}

}  // namespace juggler::sim
