// Clearance checks (see include/juggler/juggling/clearance.h, docs/patterns.md).
#include "juggler/juggling/clearance.h"

#include <algorithm>
#include <cmath>

#include <juggler/ball/rk4.h>

namespace juggler::juggling {
namespace {

bool valid(const ClearanceOptions& o) {
  return std::isfinite(o.margin) && std::isfinite(o.max_sample_step) && o.max_sample_step > 0.0 &&
         std::isfinite(o.integration_step) && o.integration_step > 0.0 && o.refine_iterations >= 0 &&
         o.refine_iterations <= 200;
}
bool valid(const BallFlight& f) {
  return f.state.is_finite() && std::isfinite(f.time) && std::isfinite(f.radius) && f.radius >= 0.0;
}

/// The flight's state at t, integrated from `from` (its state at t_from).
bool advance(const ball::FlightModel<>& model, const ball::BallState& from, double t_from, double t, double step,
             ball::BallState& out) {
  const double dt = t - t_from;
  const int steps = std::max(1, static_cast<int>(std::ceil(std::abs(dt) / step)));
  return ball::integrate_rk4(model, from, dt, steps, out) == ball::FlightStatus::kOk;
}

/// The search both checks share: `gap(t, ...)` over [t0, t1], sampled then refined.
/// Gap is a functor with bool operator()(double t, bool from_bracket, double& distance,
/// double& gap): from_bracket says the time lies in the bracket being refined.
template <typename Gap, typename Mark>
ClearanceResult search(double t0, double t1, const ClearanceOptions& o, Gap&& gap, Mark&& mark, ClearanceStatus fail) {
  ClearanceResult r;
  const int n = std::max(1, static_cast<int>(std::ceil((t1 - t0) / o.max_sample_step)));
  const double h = (t1 - t0) / n;
  int best = -1;
  double best_gap = 0.0, best_distance = 0.0;
  for (int k = 0; k <= n; ++k) {
    const double t = k == n ? t1 : t0 + k * h;
    double d = 0.0, g = 0.0;
    if (!gap(t, false, d, g)) return r.status = fail, r;
    ++r.samples;
    if (best < 0 || g < best_gap) {
      best = k;
      best_gap = g;
      best_distance = d;
    }
    mark(k, best == k);
  }
  r.time = best == n ? t1 : t0 + best * h;
  // Golden section on the smallest sample's neighbours [t_{k-1}, t_{k+1}].
  double lo = std::max(t0, r.time - h), hi = std::min(t1, r.time + h);
  constexpr double kInvPhi = 0.6180339887498949;
  double x1 = hi - kInvPhi * (hi - lo), x2 = lo + kInvPhi * (hi - lo);
  double d1 = 0.0, g1 = 0.0, d2 = 0.0, g2 = 0.0;
  if (o.refine_iterations > 0 && hi > lo) {
    if (!gap(x1, true, d1, g1) || !gap(x2, true, d2, g2)) return r.status = fail, r;
    r.samples += 2;
    for (int i = 0; i < o.refine_iterations && hi - lo > 1e-12 * std::max(1.0, std::abs(hi)); ++i) {
      if (g1 < g2) {
        hi = x2;
        x2 = x1, g2 = g1, d2 = d1;
        x1 = hi - kInvPhi * (hi - lo);
        if (!gap(x1, true, d1, g1)) return r.status = fail, r;
      } else {
        lo = x1;
        x1 = x2, g1 = g2, d1 = d2;
        x2 = lo + kInvPhi * (hi - lo);
        if (!gap(x2, true, d2, g2)) return r.status = fail, r;
      }
      ++r.samples;
    }
    const double g = std::min(g1, g2);
    if (g < best_gap) {
      best_gap = g;
      best_distance = g1 < g2 ? d1 : d2;
      r.time = g1 < g2 ? x1 : x2;
    }
  }
  r.gap = best_gap;
  r.distance = best_distance;
  r.violates = best_gap < o.margin;
  r.status = ClearanceStatus::kOk;
  return r;
}

}  // namespace

double point_disk_distance(const Vec3& p, const Vec3& c, const Vec3& n, double R) {
  const Vec3 d = p - c;
  const double h = d.dot(n);
  const double rho = (d - h * n).norm();
  if (rho <= R) return std::abs(h);
  return std::hypot(h, rho - R);
}

ClearanceResult ball_clearance(const ball::FlightModel<>& model, const BallFlight& a, const BallFlight& b, double t0,
                               double t1, const ClearanceOptions& o) {
  if (!valid(o) || !valid(a) || !valid(b) || !std::isfinite(t0) || !std::isfinite(t1) || !(t1 >= t0))
    return ClearanceResult();
  // Samples advance from the previous sample (cur, at t_cur; prev before it); the
  // refinement integrates from the state at its bracket's start (from_a, from_b at t_from).
  ball::BallState cur_a = a.state, cur_b = b.state, prev_a = a.state, prev_b = b.state;
  double ta = a.time, tb = b.time, t_prev = a.time, tb_prev = b.time;
  ball::BallState from_a = a.state, from_b = b.state;
  double t_from_a = a.time, t_from_b = b.time;
  auto gap = [&](double t, bool bracket, double& d, double& g) {
    ball::BallState xa, xb;
    if (!bracket) {
      if (!advance(model, cur_a, ta, t, o.integration_step, xa) || !advance(model, cur_b, tb, t, o.integration_step, xb))
        return false;
      prev_a = cur_a, prev_b = cur_b, t_prev = ta, tb_prev = tb;
      cur_a = xa, cur_b = xb, ta = tb = t;
    } else if (!advance(model, from_a, t_from_a, t, o.integration_step, xa) ||
               !advance(model, from_b, t_from_b, t, o.integration_step, xb)) {
      return false;
    }
    d = (xb.p - xa.p).norm();
    g = d - a.radius - b.radius;
    return true;
  };
  auto mark = [&](int k, bool is_best) {  // after sample k: the bracket of a new best starts at k - 1
    if (!is_best) return;
    if (k == 0) from_a = cur_a, from_b = cur_b, t_from_a = t_from_b = ta;
    else from_a = prev_a, from_b = prev_b, t_from_a = t_prev, t_from_b = tb_prev;
  };
  return search(t0, t1, o, gap, mark, ClearanceStatus::kFlightFailed);
}

ClearanceResult paddle_clearance(const planning::PaddleTrajectory& paddle, double paddle_radius,
                                 const ball::FlightModel<>& model, const BallFlight& b, double t0, double t1,
                                 const ClearanceOptions& o) {
  if (!valid(o) || !valid(b) || !std::isfinite(paddle_radius) || paddle_radius < 0.0 || !std::isfinite(t0) ||
      !std::isfinite(t1) || !(t1 >= t0))
    return ClearanceResult();
  ball::BallState cur = b.state, prev = b.state, from = b.state;
  double t_cur = b.time, t_prev = b.time, t_from = b.time;
  bool paddle_failed = false;
  auto gap = [&](double t, bool bracket, double& d, double& g) {
    ball::BallState x;
    if (!bracket) {
      if (!advance(model, cur, t_cur, t, o.integration_step, x)) return false;
      prev = cur, t_prev = t_cur;
      cur = x, t_cur = t;
    } else if (!advance(model, from, t_from, t, o.integration_step, x)) {
      return false;
    }
    planning::MotionSample m;
    if (!planning::usable(paddle.sample(t, m))) return paddle_failed = true, false;
    d = point_disk_distance(x.p, m.position, m.rotation.col(2), paddle_radius);
    g = d - b.radius;
    return true;
  };
  auto mark = [&](int k, bool is_best) {
    if (!is_best) return;
    if (k == 0) from = cur, t_from = t_cur;
    else from = prev, t_from = t_prev;
  };
  ClearanceResult r = search(t0, t1, o, gap, mark, ClearanceStatus::kFlightFailed);
  if (paddle_failed) r.status = ClearanceStatus::kPaddleFailed;
  return r;
}

}  // namespace juggler::juggling
