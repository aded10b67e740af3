// MuJoCo experiments and the fits of the planner's parameters (include/juggler/mujoco/calibrate.h,
// docs/mujoco.md "Calibration").
#include "juggler/mujoco/calibrate.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <juggler/ball/dopri5.h>
#include <juggler/ball/rebound.h>
#include <juggler/nls/levenberg_marquardt.h>

namespace juggler::mujoco {
namespace {

int ball_joint(const Model& model) {
  const int j = model.joint(kBallJoint);
  if (j < 0) throw std::invalid_argument("mujoco: the model has no ball joint '" + std::string(kBallJoint) + "'");
  return j;
}

void place_ball(const Model& model, int joint, const Vec3& p0, const Vec3& v0, const Vec3& w0) {
  mj_resetData(model.model(), model.data());
  set_ball_state(model, joint, ball::BallState(p0, v0, w0));
}

struct TimedState {
  double t;
  Vec3 p, v, w;  // w in the world frame
};

TimedState ball_state_at(const Model& model, int joint) {
  const ball::BallState b = ball_state(model, joint);
  return TimedState{model.data()->time, b.p, b.v, b.w};
}

// The ball's deepest contact distance this step (0 without contact).
bool in_contact(const mjModel* m, const mjData* d, int ball_geom, double& depth) {
  depth = 0.0;
  bool any = false;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    if (c.geom1 != ball_geom && c.geom2 != ball_geom) continue;
    (void)m;
    any = true;
    depth = std::min(depth, c.dist);
  }
  return any;
}

// Impact fit: the reset map of ball/rebound.h (elastic_racket) for x = (e, k_p), paddle
// frame = world frame, paddle at rest. Residuals: v+ and r w+ (both m/s) of every impact.
struct ImpactResidual {
  static constexpr int NUM_PARAMETERS = 2;
  static constexpr int NUM_RESIDUALS = Eigen::Dynamic;
  const std::vector<ImpactSample>* impacts;
  ball::BallParams ball;
  int NumResiduals() const { return 6 * static_cast<int>(impacts->size()); }
  int NumParameters() const { return 2; }
  bool operator()(const double* x, double* r) const {
    if (!(x[0] >= 0.0 && x[0] <= 1.0 && x[1] > 0.0)) return false;
    const ball::ReboundModel map = ball::elastic_racket(x[1], x[0], ball);
    int k = 0;
    for (const ImpactSample& s : *impacts) {
      const ball::PostImpact p = map.apply(Mat3::Identity(), Vec3::Zero(), s.v_minus, s.w_minus);
      for (int i = 0; i < 3; ++i) r[k++] = s.v_plus[i] - p.v[i];
      for (int i = 0; i < 3; ++i) r[k++] = ball.radius * (s.w_plus[i] - p.w[i]);
    }
    return true;
  }
};

// Flight fit: a = -g e3 - k_d |v| v + k_l (w x v) for x = (k_d, k_l).
struct FlightResidual {
  static constexpr int NUM_PARAMETERS = 2;
  static constexpr int NUM_RESIDUALS = Eigen::Dynamic;
  const std::vector<FlightSample>* samples;
  double gravity;
  int NumResiduals() const { return 3 * static_cast<int>(samples->size()); }
  int NumParameters() const { return 2; }
  template <typename T>
  bool operator()(const T* x, T* r) const {
    int k = 0;
    for (const FlightSample& s : *samples) {
      const Vec3 wxv = s.w.cross(s.v);
      const double speed = s.v.norm();
      for (int i = 0; i < 3; ++i) {
        const double g = i == 2 ? -gravity : 0.0;
        r[k++] = T(s.a[i] - g) + x[0] * T(speed * s.v[i]) - x[1] * T(wxv[i]);
      }
    }
    return true;
  }
};

// Trajectory fit: the planner's flight (spin constant) from each flight's first sample,
// its positions against MuJoCo's every `stride` samples, x = (k_d, k_l).
struct TrajectoryResidual {
  static constexpr int NUM_PARAMETERS = 2;
  static constexpr int NUM_RESIDUALS = Eigen::Dynamic;
  const std::vector<std::vector<FlightSample>>* flights;
  double gravity;
  std::size_t stride;
  int count = 0;
  int NumResiduals() const { return count; }
  int NumParameters() const { return 2; }
  bool operator()(const double* x, double* r) const {
    if (!(x[0] >= 0.0) || !std::isfinite(x[1])) return false;
    const ball::FlightModel<> planner(ball::ConstantCoefficients(x[0], x[1]), gravity);
    ball::Dopri5Options opt;
    opt.rtol = opt.atol = 1e-11;
    int k = 0;
    for (const auto& f : *flights) {
      ball::BallState s(f.front().p, f.front().v, f.front().w);
      double t = f.front().t;
      for (std::size_t i = stride; i < f.size(); i += stride) {
        const ball::FlightResult fr = ball::integrate_dopri5(planner, s, t, f[i].t - t, opt);
        if (!ball::usable(fr.status)) return false;
        s = fr.state;
        t = f[i].t;
        for (int j = 0; j < 3; ++j) r[k++] = f[i].p[j] - s.p[j];
      }
    }
    return true;
  }
};

}  // namespace

ImpactSample simulate_impact(const Model& model, const Vec3& p0, const Vec3& v0, const Vec3& w0) {
  const int joint = ball_joint(model);
  const mjModel* m = model.model();
  mjData* d = model.data();
  const int ball_geom = model.geom(kBallGeom);
  place_ball(model, joint, p0, v0, w0);
  ImpactSample out;
  const double h = m->opt.timestep, g = -m->opt.gravity[2];
  const int max_steps = static_cast<int>(3.0 / h);
  TimedState before{}, deepest{};
  double deepest_depth = 0.0, first_contact_t = 0.0, last_contact_t = 0.0;
  bool touching = false, started = false;
  for (int step = 0; step < max_steps; ++step) {
    mj_step1(m, d);  // positions, collisions and velocities of the current state
    double depth = 0.0;
    const bool c = in_contact(m, d, ball_geom, depth);
    const TimedState s = ball_state_at(model, joint);
    if (c) {
      if (!touching) {
        touching = started = true;
        first_contact_t = s.t;
        deepest_depth = 1.0;
      }
      last_contact_t = s.t;
      if (depth < deepest_depth) {
        deepest_depth = depth;
        deepest = s;
      }
    } else if (touching) {
      // first state after the contact: carry both flights to the deepest instant
      const double ts = deepest.t;
      out.v_minus = before.v - Vec3(0.0, 0.0, g * (ts - before.t));
      out.w_minus = before.w;
      out.v_plus = s.v + Vec3(0.0, 0.0, g * (s.t - ts));
      out.w_plus = s.w;
      out.t_impact = ts;
      out.duration = last_contact_t - first_contact_t + h;
      out.penetration = -deepest_depth;
      out.found = true;
      return out;
    } else if (!started) {
      before = s;
    }
    mj_step2(m, d);
    // MuJoCo resets a diverged state (bad acceleration) and counts a warning: no impact
    if (d->warning[mjWARN_BADQACC].number > 0 || !std::isfinite(d->qpos[m->jnt_qposadr[joint] + 2])) break;
  }
  return out;
}

std::vector<FlightSample> simulate_flight(const Model& model, const Vec3& p0, const Vec3& v0, const Vec3& w0,
                                          double duration, double dt) {
  const int joint = ball_joint(model);
  const mjModel* m = model.model();
  mjData* d = model.data();
  const double h = m->opt.timestep;
  if (!(duration > 0.0 && duration <= 100.0) || !(dt >= h))
    throw std::invalid_argument("mujoco::simulate_flight: duration must be in (0, 100] s and dt >= the timestep");
  place_ball(model, joint, p0, v0, w0);
  const int every = std::max(1, static_cast<int>(std::lround(dt / h)));
  const int steps = static_cast<int>(duration / h);
  std::vector<FlightSample> out;
  out.reserve(static_cast<std::size_t>(steps / every + 1));
  for (int step = 0; step < steps; ++step) {
    if (step % every != 0) {
      mj_step(m, d);
      continue;
    }
    const TimedState s = ball_state_at(model, joint);
    mj_step(m, d);
    const TimedState n = ball_state_at(model, joint);
    // MuJoCo's Euler step: the velocity change over one step / h is the acceleration it
    // applied at s.
    FlightSample f;
    f.t = s.t;
    f.p = s.p;
    f.v = s.v;
    f.w = s.w;
    f.a = (n.v - s.v) / h;
    if (d->ncon > 0 || d->warning[mjWARN_BADQACC].number > 0) break;  // met something, or diverged: stop
    out.push_back(f);
  }
  return out;
}

void CalibrationOptions::validate() const {
  world.validate();
  if (!(impact_speed_min > 0.1 && impact_speed_max >= impact_speed_min && impact_speed_max <= 20.0))
    throw std::invalid_argument("mujoco::CalibrationOptions: impact speeds must satisfy 0.1 < min <= max <= 20 m/s");
  if (normal_impacts < 1 || normal_impacts > 100 || oblique_impacts < 0 || oblique_impacts > 100 ||
      spinning_impacts < 0 || spinning_impacts > 100 || flights < 1 || flights > 100)
    throw std::invalid_argument("mujoco::CalibrationOptions: normal_impacts and flights in [1, 100], "
                                "oblique_impacts and spinning_impacts in [0, 100]");
}

Calibration calibrate(const CalibrationOptions& o) {
  o.validate();
  Calibration out;
  out.truth = sphere_aero(o.world.fluid, o.world.ball);
  const double r = o.world.ball.radius, g = o.world.gravity;
  Model model = Model::load(generate_mjcf(o.world, 0.15));
  auto speed = [&](int i, int n) {
    return n <= 1 ? o.impact_speed_min : o.impact_speed_min + (o.impact_speed_max - o.impact_speed_min) * i / (n - 1);
  };
  const double z0 = r + 0.02;  // start 2 cm above the surface: a short approach
  // normal drops
  double emin = 1e9, emax = -1e9, esum = 0.0, tsum = 0.0;
  for (int i = 0; i < o.normal_impacts; ++i) {
    const ImpactSample s = simulate_impact(model, Vec3(0, 0, z0), Vec3(0, 0, -speed(i, o.normal_impacts)), Vec3::Zero());
    if (!s.found) {
      out.status = CalibrationStatus::kNoImpact;
      return out;
    }
    const double e = -s.v_plus.z() / s.v_minus.z();
    emin = std::min(emin, e);
    emax = std::max(emax, e);
    esum += e;
    tsum += s.duration;
    out.penetration_max = std::max(out.penetration_max, s.penetration);
    out.impacts.push_back(s);
  }
  out.restitution_measured = esum / o.normal_impacts;
  out.restitution_spread = emax - emin;
  out.contact_time_measured = tsum / o.normal_impacts;
  // oblique impacts (no spin), 20 to 45 degrees from the normal
  for (int i = 0; i < o.oblique_impacts; ++i) {
    const double th = (20.0 + 25.0 * (o.oblique_impacts > 1 ? double(i) / (o.oblique_impacts - 1) : 0.0)) * kPi / 180;
    const double s = speed(i, o.oblique_impacts);
    const Vec3 v0(s * std::sin(th), 0.0, -s * std::cos(th));
    const double t_hit = 0.02 / (s * std::cos(th));
    const ImpactSample m = simulate_impact(model, Vec3(-v0.x() * t_hit, 0, z0), v0, Vec3::Zero());
    if (!m.found) {
      out.status = CalibrationStatus::kNoImpact;
      return out;
    }
    out.impacts.push_back(m);
  }
  // spinning impacts: vertical, spin about y (and x for one in two), 20 to 100 rad/s
  for (int i = 0; i < o.spinning_impacts; ++i) {
    const double w = 20.0 + 80.0 * (o.spinning_impacts > 1 ? double(i) / (o.spinning_impacts - 1) : 0.0);
    const Vec3 w0 = i % 2 ? Vec3(w, 0, 0) : Vec3(0, -w, 0);
    const ImpactSample m = simulate_impact(model, Vec3(0, 0, z0), Vec3(0, 0, -speed(i, o.spinning_impacts)), w0);
    if (!m.found) {
      out.status = CalibrationStatus::kNoImpact;
      return out;
    }
    out.impacts.push_back(m);
  }
  // free flights far beside the paddle, 0.5 s, every other one spinning
  std::vector<std::vector<FlightSample>> flights;
  out.flight_duration = 0.5;
  for (int i = 0; i < o.flights; ++i) {
    const double s = 3.0 + 3.0 * (o.flights > 1 ? double(i) / (o.flights - 1) : 0.0);
    const Vec3 v0(s * 0.8, s * 0.1 * (i % 3), 2.5);
    const Vec3 w0 = i % 2 ? Vec3(0.0, 40.0 + 10.0 * i, 20.0) : Vec3::Zero();
    const auto f = simulate_flight(model, Vec3(5.0, 0.0, 0.0), v0, w0, out.flight_duration, 1e-3);
    if (f.empty()) {
      out.status = CalibrationStatus::kNoImpact;
      return out;
    }
    flights.push_back(f);
    out.flight_samples.insert(out.flight_samples.end(), f.begin(), f.end());
  }

  bool degraded = false;
  {
    nls::LmOptions lo;
    lo.jacobian = nls::JacobianMode::kCentralDifference;
    nls::LevenbergMarquardt<ImpactResidual> lm(lo);
    Eigen::Vector2d lower(0.0, 1e-7), upper(1.0, 0.1);
    lm.set_bounds(lower, upper);
    ImpactResidual f{&out.impacts, o.world.ball};
    Eigen::Vector2d x(std::clamp(out.restitution_measured, 0.05, 1.0), 1.9e-3);
    const nls::LmSummary s = lm.solve(f, x);
    if (!nls::usable(s.status)) {
      out.status = CalibrationStatus::kFitFailed;
      return out;
    }
    out.e = x[0];
    out.kp = x[1];
    out.impact_rms = std::sqrt(2.0 * s.final_cost / f.NumResiduals());
    const nls::CovarianceResult c = lm.covariance(out.impact_cov);
    degraded = degraded || !nls::is_ok(c.status);
  }
  {
    nls::LevenbergMarquardt<FlightResidual> lm;
    FlightResidual f{&out.flight_samples, g};
    Eigen::Vector2d x(0.1, 0.0);
    const nls::LmSummary s = lm.solve(f, x);
    if (!nls::usable(s.status)) {
      out.status = CalibrationStatus::kFitFailed;
      return out;
    }
    out.kd = x[0];
    out.kl = x[1];
    out.flight_rms = std::sqrt(2.0 * s.final_cost / f.NumResiduals());
    const nls::CovarianceResult c = lm.covariance(out.flight_cov);
    degraded = degraded || !nls::is_ok(c.status);
    const ball::FlightModel<> planner(ball::ConstantCoefficients(out.kd, out.kl), g);
    for (const auto& fl : flights) {
      const ball::FlightResult fr = ball::integrate_dopri5(
          planner, ball::BallState(fl.front().p, fl.front().v, fl.front().w), fl.front().t, fl.back().t - fl.front().t);
      if (!ball::usable(fr.status)) {
        out.status = CalibrationStatus::kFitFailed;
        return out;
      }
      out.flight_prediction_error = std::max(out.flight_prediction_error, (fr.state.p - fl.back().p).norm());
    }
  }
  {
    // the planner's best constant (k_d, k_l) over whole flights (MuJoCo's spin decays)
    nls::LmOptions lo;
    lo.jacobian = nls::JacobianMode::kCentralDifference;
    nls::LevenbergMarquardt<TrajectoryResidual> lm(lo);
    TrajectoryResidual f{&flights, g, 10};
    for (const auto& fl : flights) f.count += 3 * static_cast<int>((fl.size() - 1) / f.stride);
    Eigen::Vector2d x(out.kd, out.kl);
    const nls::LmSummary s = lm.solve(f, x);
    if (!nls::usable(s.status)) {
      out.status = CalibrationStatus::kFitFailed;
      return out;
    }
    out.kd_flight = x[0];
    out.kl_flight = x[1];
    out.trajectory_rms = std::sqrt(2.0 * s.final_cost / f.NumResiduals());
    const nls::CovarianceResult c = lm.covariance(out.trajectory_cov);
    degraded = degraded || !nls::is_ok(c.status);
    const ball::FlightModel<> planner(ball::ConstantCoefficients(out.kd_flight, out.kl_flight), g);
    for (const auto& fl : flights) {
      const ball::FlightResult fr = ball::integrate_dopri5(
          planner, ball::BallState(fl.front().p, fl.front().v, fl.front().w), fl.front().t, fl.back().t - fl.front().t);
      if (!ball::usable(fr.status)) {
        out.status = CalibrationStatus::kFitFailed;
        return out;
      }
      out.trajectory_prediction_error = std::max(out.trajectory_prediction_error, (fr.state.p - fl.back().p).norm());
    }
  }
  out.status = degraded ? CalibrationStatus::kCovarianceDegraded : CalibrationStatus::kOk;
  return out;
}

}  // namespace juggler::mujoco
