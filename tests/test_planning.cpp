// Minimum-acceleration motion in SE(3) (docs/model.md section 5): cubic Hermite translation,
// closed-form and general (boundary value) rotations, the piecewise paddle trajectory.
#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include <juggler/core/so3.h>
#include <juggler/planning/paddle_trajectory.h>

#include "alloc_counter.h"

namespace {

using juggler::kPi;
using juggler::Mat3;
using juggler::Quat;
using juggler::Vec3;
using juggler::so3_exp;
using juggler::so3_log;
using namespace juggler::planning;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Rng {
  explicit Rng(unsigned seed) : g(seed) {}
  std::mt19937 g;
  std::uniform_real_distribution<double> u{-1.0, 1.0};
  double uniform(double lo, double hi) { return lo + (hi - lo) * 0.5 * (u(g) + 1.0); }
  // Uniform in the ball of radius m.
  Vec3 ball(double m) {
    for (;;) {
      const double x = u(g), y = u(g), z = u(g);
      const Vec3 v(x, y, z);
      if (v.squaredNorm() <= 1.0) return m * v;
    }
  }
};

std::string sci(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2e", x);
  return buf;
}

double rotation_distance(const Mat3& a, const Mat3& b) { return so3_log<double>(a.transpose() * b).norm(); }

// A random general case of the benchmark distribution: T = 0.5, relative rotation up to
// 2 rad, |w| up to 5 rad/s (world frame), arbitrary positions and linear velocities.
struct Case {
  MotionState a, b;
  double T = 0.5;
};
Case random_case(Rng& rng, double max_angle = 2.0, double max_w = 5.0, double T = 0.5) {
  Case c;
  c.T = T;
  c.a.rotation = so3_exp<double>(rng.ball(kPi));
  c.b.rotation = c.a.rotation * so3_exp<double>(rng.ball(max_angle));
  c.a.angular_velocity = rng.ball(max_w);
  c.b.angular_velocity = rng.ball(max_w);
  c.a.position = rng.ball(1.0);
  c.b.position = rng.ball(1.0);
  c.a.linear_velocity = rng.ball(3.0);
  c.b.linear_velocity = rng.ball(3.0);
  return c;
}

void expect_boundary_conditions(const MinAccelSegment& seg, const Case& c, const char* what) {
  MotionSample s0, s1;
  ASSERT_EQ(seg.sample(0.0, s0), PlanStatus::kOk);
  ASSERT_EQ(seg.sample(c.T, s1), PlanStatus::kOk);
  EXPECT_LT(rotation_distance(s0.rotation, c.a.rotation), 1e-10) << what;
  EXPECT_LT(rotation_distance(s1.rotation, c.b.rotation), 1e-10) << what;
  EXPECT_LT((s0.position - c.a.position).norm(), 1e-10) << what;
  EXPECT_LT((s1.position - c.b.position).norm(), 1e-10) << what;
  EXPECT_LT((s0.angular_velocity - c.a.angular_velocity).norm(), 1e-9) << what;
  EXPECT_LT((s1.angular_velocity - c.b.angular_velocity).norm(), 1e-9) << what;
  EXPECT_LT((s0.linear_velocity - c.a.linear_velocity).norm(), 1e-9) << what;
  EXPECT_LT((s1.linear_velocity - c.b.linear_velocity).norm(), 1e-9) << what;
}

// ---- translation ----------------------------------------------------------------------

TEST(Hermite, BoundaryConditionsAndCost) {
  const Vec3 p0(0.1, -0.2, 0.3), v0(1, 0.5, -2), p1(-0.4, 0.7, 0.1), v1(0.2, -1, 0.3);
  const double T = 0.7;
  const auto h = CubicHermite<Vec3>::fit(p0, v0, p1, v1, T);
  EXPECT_LT((h.position(0) - p0).norm(), 1e-15);
  EXPECT_LT((h.position(T) - p1).norm(), 1e-14);
  EXPECT_LT((h.velocity(0) - v0).norm(), 1e-15);
  EXPECT_LT((h.velocity(T) - v1).norm(), 1e-14);
  // cost: Simpson's rule is exact for the quadratic |x''|^2
  const double q = T / 6 * (h.acceleration(0).squaredNorm() + 4 * h.acceleration(T / 2).squaredNorm() +
                            h.acceleration(T).squaredNorm());
  EXPECT_NEAR(h.cost(T), q, 1e-12 * q);
  // rest-to-rest over distance d: cost 12 d^2 / T^3
  const auto r = CubicHermite<double>::fit(0.0, 0.0, 0.8, 0.0, T);
  EXPECT_NEAR(r.cost(T), 12 * 0.64 / (T * T * T), 1e-12);
}

// ---- closed form ----------------------------------------------------------------------

TEST(ClosedForm, RestToRestCostAndBoundaryConditions) {
  Rng rng(1);
  for (int i = 0; i < 20; ++i) {
    Case c;
    c.T = rng.uniform(0.2, 1.5);
    const double theta = rng.uniform(0.0, 3.1);
    c.a.rotation = so3_exp<double>(rng.ball(kPi));
    c.b.rotation = c.a.rotation * so3_exp<double>(theta * rng.ball(1.0).normalized());
    c.a.position = rng.ball(1.0);
    c.b.position = rng.ball(1.0);
    MinAccelSegment seg;
    const SegmentResult r = seg.plan(c.a, c.b, c.T);
    ASSERT_EQ(r.status, PlanStatus::kOk);
    EXPECT_EQ(r.kind, SegmentKind::kClosedForm);
    EXPECT_NEAR(seg.rotation_cost(), 12 * theta * theta / std::pow(c.T, 3), 1e-9 * (1 + seg.rotation_cost()));
    const double d2 = (c.b.position - c.a.position).squaredNorm();
    EXPECT_NEAR(seg.translation_cost(), 12 * d2 / std::pow(c.T, 3), 1e-9 * (1 + seg.translation_cost()));
    expect_boundary_conditions(seg, c, "rest to rest");
  }
}

TEST(ClosedForm, VelocitiesAlongTheAxis) {
  Rng rng(2);
  for (int i = 0; i < 20; ++i) {
    Case c;
    const Vec3 u = rng.ball(1.0).normalized();
    const double theta = rng.uniform(-2.0, 2.0);
    c.a.rotation = so3_exp<double>(rng.ball(kPi));
    c.b.rotation = c.a.rotation * so3_exp<double>(theta * u);
    // world axis = R_a u = R_b u
    c.a.angular_velocity = rng.uniform(-5, 5) * (c.a.rotation * u);
    c.b.angular_velocity = (i % 3 == 0 ? 0.0 : rng.uniform(-5, 5)) * (c.a.rotation * u);
    MinAccelSegment seg;
    const SegmentResult r = seg.plan(c.a, c.b, c.T);
    ASSERT_EQ(r.status, PlanStatus::kOk);
    EXPECT_EQ(r.kind, SegmentKind::kClosedForm);
    expect_boundary_conditions(seg, c, "axial velocities");
    // the angular velocity stays on the fixed world axis
    MotionSample s;
    seg.sample(0.37 * c.T, s);
    EXPECT_LT(s.angular_velocity.cross(c.a.rotation * u).norm(), 1e-12);
  }
}

TEST(ClosedForm, SameRotationWithCollinearVelocitiesAndExactlyPi) {
  Case c;
  const Vec3 axis = Vec3(1, -2, 0.5).normalized();
  c.a.rotation = so3_exp<double>(Vec3(0.3, 0.1, -0.4));
  c.b.rotation = c.a.rotation;
  c.a.angular_velocity = 2.0 * axis;
  c.b.angular_velocity = -1.0 * axis;
  MinAccelSegment seg;
  SegmentResult r = seg.plan(c.a, c.b, c.T);
  ASSERT_EQ(r.status, PlanStatus::kOk);
  EXPECT_EQ(r.kind, SegmentKind::kClosedForm);
  expect_boundary_conditions(seg, c, "same rotation");

  // exactly pi, rest to rest: cost 12 pi^2 / T^3, either direction
  c.a.angular_velocity.setZero();
  c.b.angular_velocity.setZero();
  c.b.rotation = c.a.rotation * so3_exp<double>(kPi * Vec3::UnitZ());
  r = seg.plan(c.a, c.b, c.T);
  ASSERT_EQ(r.status, PlanStatus::kOk);
  EXPECT_EQ(r.kind, SegmentKind::kClosedForm);
  EXPECT_NEAR(seg.rotation_cost(), 12 * kPi * kPi / std::pow(c.T, 3), 1e-9);
  expect_boundary_conditions(seg, c, "pi");
}

// ---- general segments -----------------------------------------------------------------

// Sampled body velocity and its derivatives at t (general segment).
struct BodyState {
  Vec3 w, dw, ddw;
  Mat3 r;
};
BodyState body(const MinAccelSegment& seg, double t) {
  MotionSample s;
  seg.sample(t, s);
  return {s.body_angular_velocity, s.body_angular_acceleration, s.body_angular_jerk, s.rotation};
}

TEST(General, BoundaryConditionsEulerLagrangeAndFirstIntegral) {
  Rng rng(3);
  double worst_el = 0, worst_fi = 0, worst_kin = 0, worst_res = 0;
  for (int i = 0; i < 40; ++i) {
    const Case c = random_case(rng);
    MinAccelSegment seg;
    const SegmentResult r = seg.plan(c.a, c.b, c.T);
    ASSERT_EQ(r.status, PlanStatus::kOk) << "case " << i << " residual " << r.residual;
    ASSERT_EQ(r.kind, SegmentKind::kGeneral);
    EXPECT_LT(r.residual, 1e-11);
    worst_res = std::max(worst_res, r.residual);
    expect_boundary_conditions(seg, c, "general");

    const Vec3 c0 = seg.first_integral();
    // Scale of the terms of the Euler-Lagrange equation along the solution.
    double scale_el = 0, scale_fi = 0;
    for (int k = 0; k <= 50; ++k) {
      const BodyState b = body(seg, c.T * k / 50);
      scale_fi = std::max({scale_fi, b.ddw.norm(), b.w.cross(b.dw).norm()});
      scale_el = std::max(scale_el, b.w.cross(b.ddw).norm());
    }
    for (int k = 1; k < 50; ++k) {
      const double t = c.T * (k + 0.31) / 51;  // interior points, not on the nodes
      const double e = 1e-4 * c.T;
      const BodyState b = body(seg, t);
      // w''' by central differences of the sampled w''; residual of w''' + w x w'' = 0
      const Vec3 dddw = (body(seg, t + e).ddw - body(seg, t - e).ddw) / (2 * e);
      const Vec3 el = dddw + b.w.cross(b.ddw);
      worst_el = std::max(worst_el, el.norm() / scale_el);
      // first integral w'' + w x w' = const (relative to the size of its terms)
      worst_fi = std::max(worst_fi, (b.ddw + b.w.cross(b.dw) - c0).norm() / scale_fi);
      // kinematics of the dense output: R' = R [w]x and d/dt w = w' by differences
      const Mat3 dr = (body(seg, t + e).r - body(seg, t - e).r) / (2 * e);
      const Vec3 wfd = juggler::vee<double>(b.r.transpose() * dr);
      const Vec3 dwfd = (body(seg, t + e).w - body(seg, t - e).w) / (2 * e);
      worst_kin = std::max({worst_kin, (wfd - b.w).norm() / (1 + b.w.norm()),
                            (dwfd - b.dw).norm() / (1 + b.dw.norm())});
    }
  }
  // Central differences with e = 5e-5 s contribute ~1e-7 (truncation) to these figures.
  EXPECT_LT(worst_el, 1e-6);
  EXPECT_LT(worst_fi, 1e-6);
  EXPECT_LT(worst_kin, 1e-6);
  RecordProperty("worst_euler_lagrange_rel", sci(worst_el));
  RecordProperty("worst_first_integral_rel", sci(worst_fi));
  RecordProperty("worst_boundary_residual", sci(worst_res));
}

// Cost of R(t) exp(eps eta(t)) by quadrature; eta vanishes with its derivative at both
// ends, so the boundary conditions are preserved.
struct Perturbation {
  Vec3 c0, c1, c2;
  double eps;
  Vec3 eta(double s) const { return eps * s * s * (1 - s) * (1 - s) * (c0 + s * (c1 + s * c2)); }
  // d eta / d s
  Vec3 deta(double s) const {
    const double b = s * s * (1 - s) * (1 - s), db = 2 * s - 6 * s * s + 4 * s * s * s;
    return eps * (db * (c0 + s * (c1 + s * c2)) + b * (c1 + 2 * s * c2));
  }
};
double numeric_rotation_cost(const MinAccelSegment& seg, const Perturbation* p) {
  const double T = seg.duration();
  auto body_w = [&](double t) -> Vec3 {
    MotionSample s;
    seg.sample(t, s);
    if (!p) return s.body_angular_velocity;
    // R_p = R exp(eta):  w_p = exp(-eta) w + J_r(eta) eta'
    const Vec3 eta = p->eta(t / T);
    const Vec3 deta = p->deta(t / T) / T;
    return so3_exp<double>(-eta) * s.body_angular_velocity + juggler::so3_right_jacobian(eta) * deta;
  };
  // composite 3-point Gauss-Legendre on 200 panels of |w_p'|^2 (w_p' by 4th-order differences)
  const int panels = 200;
  const double gx[3] = {-std::sqrt(0.6), 0.0, std::sqrt(0.6)}, gw[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};
  double sum = 0;
  for (int k = 0; k < panels; ++k) {
    const double a = T * k / panels, h = T / panels;
    for (int g = 0; g < 3; ++g) {
      const double t = a + 0.5 * h * (1 + gx[g]);
      const double d = 1e-4;
      const Vec3 dw = (-body_w(t + 2 * d) + 8 * body_w(t + d) - 8 * body_w(t - d) + body_w(t - 2 * d)) / (12 * d);
      sum += 0.5 * h * gw[g] * dw.squaredNorm();
    }
  }
  return sum;
}

TEST(General, RandomEndpointPreservingPerturbationsNeverLowerTheCost) {
  Rng rng(4);
  int trials = 0;
  double min_gain = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 5; ++i) {
    const Case c = random_case(rng);
    MinAccelSegment seg;
    ASSERT_EQ(seg.plan(c.a, c.b, c.T).status, PlanStatus::kOk);
    const double j0 = numeric_rotation_cost(seg, nullptr);
    EXPECT_NEAR(j0, seg.rotation_cost(), 1e-7 * seg.rotation_cost());
    for (int k = 0; k < 20; ++k, ++trials) {
      Perturbation p{rng.ball(1.0), rng.ball(1.0), rng.ball(1.0), 0.0};
      p.eps = std::pow(10.0, rng.uniform(-2.0, 0.0)) * 1.6;  // peak |eta| ~ 1e-3 .. 1e-1 rad
      const double j = numeric_rotation_cost(seg, &p);
      min_gain = std::min(min_gain, (j - j0) / j0);
      EXPECT_GT(j, j0) << "case " << i << " perturbation " << k << " eps " << p.eps;
    }
  }
  EXPECT_EQ(trials, 100);
  RecordProperty("min_relative_cost_increase", sci(min_gain));
}

TEST(General, AgreesWithTheClosedFormOnCollinearCases) {
  Rng rng(5);
  SegmentOptions general;
  general.force_general = true;
  for (int i = 0; i < 20; ++i) {
    Case c;
    const Vec3 u = rng.ball(1.0).normalized();
    const double theta = i < 5 ? rng.uniform(0.1, 3.0) : rng.uniform(-2.0, 2.0);
    c.a.rotation = so3_exp<double>(rng.ball(kPi));
    c.b.rotation = c.a.rotation * so3_exp<double>(theta * u);
    if (i >= 5) {  // the first five are rest to rest
      c.a.angular_velocity = rng.uniform(-5, 5) * (c.a.rotation * u);
      c.b.angular_velocity = rng.uniform(-5, 5) * (c.a.rotation * u);
    }
    MinAccelSegment closed, bvp;
    ASSERT_EQ(closed.plan(c.a, c.b, c.T).kind, SegmentKind::kClosedForm);
    const SegmentResult r = bvp.plan(c.a, c.b, c.T, general);
    ASSERT_EQ(r.status, PlanStatus::kOk);
    ASSERT_EQ(r.kind, SegmentKind::kGeneral);
    expect_boundary_conditions(bvp, c, "forced general");
    for (int k = 0; k <= 40; ++k) {
      MotionSample s1, s2;
      closed.sample(c.T * k / 40, s1);
      bvp.sample(c.T * k / 40, s2);
      EXPECT_LT(rotation_distance(s1.rotation, s2.rotation), 1e-8);
      EXPECT_LT((s1.angular_velocity - s2.angular_velocity).norm(), 1e-8);
      EXPECT_LT((s1.angular_acceleration - s2.angular_acceleration).norm(), 1e-8 * (1 + s1.angular_acceleration.norm()));
    }
    EXPECT_NEAR(bvp.rotation_cost(), closed.rotation_cost(), 1e-8 * (1 + closed.rotation_cost()));
    if (i < 5) {
      EXPECT_NEAR(bvp.rotation_cost(), 12 * theta * theta / std::pow(c.T, 3), 1e-8 * bvp.rotation_cost());
    }
  }
}

TEST(General, LeftInvariance) {
  Rng rng(6);
  for (int i = 0; i < 10; ++i) {
    const Case c = random_case(rng);
    const Mat3 g = so3_exp<double>(rng.ball(kPi));
    Case d = c;
    d.a.rotation = g * c.a.rotation;
    d.b.rotation = g * c.b.rotation;
    d.a.angular_velocity = g * c.a.angular_velocity;  // world-frame velocities rotate too
    d.b.angular_velocity = g * c.b.angular_velocity;
    MinAccelSegment s1, s2;
    ASSERT_EQ(s1.plan(c.a, c.b, c.T).status, PlanStatus::kOk);
    ASSERT_EQ(s2.plan(d.a, d.b, d.T).status, PlanStatus::kOk);
    for (int k = 0; k <= 20; ++k) {
      MotionSample x, y;
      s1.sample(c.T * k / 20, x);
      s2.sample(c.T * k / 20, y);
      EXPECT_LT(rotation_distance(g * x.rotation, y.rotation), 1e-9);
      EXPECT_LT((g * x.angular_velocity - y.angular_velocity).norm(), 1e-8);
      EXPECT_LT((x.body_angular_velocity - y.body_angular_velocity).norm(), 1e-8);
    }
    EXPECT_NEAR(s1.rotation_cost(), s2.rotation_cost(), 1e-8 * s1.rotation_cost());
  }
}

TEST(General, LargerRangesAndDurations) {
  // Harder data than the benchmark: 3 rad, 10 rad/s, short and long durations.
  Rng rng(7);
  for (int i = 0; i < 20; ++i) {
    const double T = i % 2 ? 0.25 : 1.0;
    const Case c = random_case(rng, 3.0, 10.0, T);
    MinAccelSegment seg;
    const SegmentResult r = seg.plan(c.a, c.b, c.T);
    ASSERT_EQ(r.status, PlanStatus::kOk) << "case " << i << " residual " << r.residual;
    expect_boundary_conditions(seg, c, "hard");
  }
}

// ---- bad input ------------------------------------------------------------------------

TEST(BadInput, StatusesNeverCrashes) {
  Rng rng(8);
  const Case c = random_case(rng);
  MinAccelSegment seg;
  EXPECT_EQ(seg.plan(c.a, c.b, 0.0).status, PlanStatus::kInvalidDuration);
  EXPECT_EQ(seg.plan(c.a, c.b, -1.0).status, PlanStatus::kInvalidDuration);
  EXPECT_EQ(seg.plan(c.a, c.b, std::numeric_limits<double>::infinity()).status, PlanStatus::kInvalidDuration);
  EXPECT_EQ(seg.plan(c.a, c.b, kNaN).status, PlanStatus::kNonFiniteInput);
  Case bad = c;
  bad.a.rotation *= 1.01;
  EXPECT_EQ(seg.plan(bad.a, bad.b, c.T).status, PlanStatus::kNotRotation);
  bad = c;
  bad.b.rotation.col(0) *= -1;  // reflection
  EXPECT_EQ(seg.plan(bad.a, bad.b, c.T).status, PlanStatus::kNotRotation);
  bad = c;
  bad.a.position.x() = kNaN;
  EXPECT_EQ(seg.plan(bad.a, bad.b, c.T).status, PlanStatus::kNonFiniteInput);
  bad = c;
  bad.b.angular_velocity.z() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(seg.plan(bad.a, bad.b, c.T).status, PlanStatus::kNonFiniteInput);
  bad = c;
  bad.b.rotation(1, 2) = kNaN;
  EXPECT_EQ(seg.plan(bad.a, bad.b, c.T).status, PlanStatus::kNonFiniteInput);
  MotionSample s;
  EXPECT_EQ(seg.sample(0.1, s), PlanStatus::kNotPlanned);  // last plan failed
  ASSERT_EQ(seg.plan(c.a, c.b, c.T).status, PlanStatus::kOk);
  EXPECT_EQ(seg.sample(kNaN, s), PlanStatus::kNonFiniteInput);
  EXPECT_EQ(seg.sample(-0.1, s), PlanStatus::kTimeClamped);
  EXPECT_LT(rotation_distance(s.rotation, c.a.rotation), 1e-10);
  EXPECT_EQ(seg.sample(c.T + 1, s), PlanStatus::kTimeClamped);
  EXPECT_LT(rotation_distance(s.rotation, c.b.rotation), 1e-10);
  // too few forced steps: a failure status, not a crash or a wrong answer marked ok
  SegmentOptions o;
  o.bvp.steps = 1;
  o.bvp.max_iterations = 8;
  const Case hard = random_case(rng, 3.0, 20.0, 2.0);
  const SegmentResult r = seg.plan(hard.a, hard.b, hard.T, o);
  if (r.status == PlanStatus::kOk) {
    expect_boundary_conditions(seg, hard, "one step");
  } else {
    EXPECT_LT(static_cast<int>(r.status), 0);
  }
  EXPECT_STRNE(to_string(r.status), "unknown status");  // status_name's text for a value its table lacks
}

TEST(BadInput, OptionsValidateNamesTheField) {
  SegmentOptions o;
  EXPECT_NO_THROW(o.validate());
  o.bvp.tolerance = 0.1;
  try {
    o.validate();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tolerance"), std::string::npos);
  }
  o = SegmentOptions();
  o.bvp.steps = 100;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = SegmentOptions();
  o.orthonormal_tolerance = -1;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = SegmentOptions();
  o.collinear_tolerance = kNaN;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

// ---- trajectory -----------------------------------------------------------------------

TEST(Trajectory, ContinuityLookupAndNoAllocation) {
  Rng rng(9);
  PaddleTrajectory traj;
  MotionState rest;
  rest.position = Vec3(0, 0, -0.1);
  ASSERT_EQ(traj.reset(1.0, rest), PlanStatus::kOk);
  std::vector<MotionState> goals;
  for (int i = 0; i < 6; ++i) {
    MotionState g = random_case(rng).b;
    if (i % 2) g = rest;  // impact state, rest, impact state, ...
    goals.push_back(g);
    const SegmentResult r = traj.append(g, 0.3 + 0.05 * i);
    ASSERT_EQ(r.status, PlanStatus::kOk);
  }
  ASSERT_EQ(traj.size(), 6u);
  EXPECT_NEAR(traj.end_time(), 1.0 + 6 * 0.3 + 0.05 * 15, 1e-12);
  // continuity of pose and twist at every junction; the junction state is the goal
  for (std::size_t i = 0; i + 1 < traj.size(); ++i) {
    const double tj = traj.segment_start_time(i + 1);
    MotionSample before, after;
    traj.segment(i).sample(traj.segment(i).duration(), before);
    traj.segment(i + 1).sample(0.0, after);
    EXPECT_LT(rotation_distance(before.rotation, after.rotation), 1e-10);
    EXPECT_LT((before.position - after.position).norm(), 1e-10);
    EXPECT_LT((before.angular_velocity - after.angular_velocity).norm(), 1e-9);
    EXPECT_LT((before.linear_velocity - after.linear_velocity).norm(), 1e-9);
    EXPECT_LT(rotation_distance(after.rotation, goals[i].rotation), 1e-10);
    MotionSample s1, s2;
    traj.sample(tj - 1e-9, s1);
    traj.sample(tj + 1e-9, s2);
    EXPECT_LT(rotation_distance(s1.rotation, s2.rotation), 1e-7);
    EXPECT_LT((s1.angular_velocity - s2.angular_velocity).norm(), 1e-5);
  }
  // absolute-time lookup agrees with the segment's own sampling
  MotionSample a, b;
  ASSERT_EQ(traj.sample(traj.segment_start_time(3) + 0.1, a), PlanStatus::kOk);
  traj.segment(3).sample(0.1, b);
  EXPECT_LT(rotation_distance(a.rotation, b.rotation), 1e-15);
  EXPECT_EQ(traj.sample(0.5, a), PlanStatus::kTimeClamped);
  EXPECT_LT((a.position - rest.position).norm(), 1e-12);
  EXPECT_EQ(traj.sample(100.0, a), PlanStatus::kTimeClamped);
  EXPECT_EQ(traj.sample(kNaN, a), PlanStatus::kNonFiniteInput);

  // 1 kHz sampling allocates nothing
  juggler::test::AllocationCounter counter;
  Eigen::internal::set_is_malloc_allowed(false);
  double checksum = 0;
  for (double t = traj.start_time(); t <= traj.end_time(); t += 1e-3) {
    MotionSample s;
    traj.sample(t, s);
    checksum += s.angular_velocity.norm();
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(std::isfinite(checksum));

  // a failed append leaves the trajectory unchanged
  MotionState bad = rest;
  bad.rotation *= 2.0;
  EXPECT_EQ(traj.append(bad, 0.5).status, PlanStatus::kNotRotation);
  EXPECT_EQ(traj.size(), 6u);
  PaddleTrajectory empty;
  EXPECT_EQ(empty.sample(0.0, a), PlanStatus::kNotPlanned);
  EXPECT_EQ(empty.append(rest, 0.5).status, PlanStatus::kNotPlanned);
}

}  // namespace
