// Minimum-acceleration SE(3) segments: plan (closed form and general boundary value
// problem) and sample, on seeded random cases (T = 0.5 s, relative rotations up to
// 2 rad, |w| up to 5 rad/s). Peers in the same run:
//  - the same shooting problem solved by MINPACK's hybrid Powell method
//    (Eigen::HybridNonLinearSolver, finite-difference Jacobian) on our integrator, from
//    the same initial guess;
//  - one shooting integration by Boost.Odeint (Runge-Kutta-Fehlberg 7(8), adaptive,
//    tolerance 1e-12) against our Taylor integrator.
// Ends with
//   RESULT planner closed_us=<median> bvp_us=<median> sample_ns=<median>
// (medians over the cases of per-case thread-CPU times; see per_call).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <random>
#include <time.h>
#include <vector>

#include <unsupported/Eigen/NonLinearOptimization>

#include <juggler/core/so3.h>
#include <juggler/planning/cubic_taylor.h>
#include <juggler/planning/paddle_trajectory.h>

#if JUGGLER_HAVE_BOOST
#include <boost/numeric/odeint.hpp>
#endif

#include "bench_support.h"

namespace {
const auto median_of = juggler::bench::upper_median;

using juggler::kPi;
using juggler::Mat3;
using juggler::Quat;
using juggler::Vec3;
using juggler::Vec6;
using namespace juggler::planning;

struct Case {
  MotionState a, b;
  double T = 0.5;
};

Vec3 ball(std::mt19937& g, double m) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (;;) {
    const double x = u(g), y = u(g), z = u(g);
    const Vec3 v(x, y, z);
    if (v.squaredNorm() <= 1.0) return m * v;
  }
}

std::vector<Case> general_cases(int n) {
  std::mt19937 g(2017);
  std::vector<Case> cases(n);
  for (Case& c : cases) {
    c.a.rotation = juggler::so3_exp<double>(ball(g, kPi));
    c.b.rotation = c.a.rotation * juggler::so3_exp<double>(ball(g, 2.0));
    c.a.angular_velocity = ball(g, 5.0);
    c.b.angular_velocity = ball(g, 5.0);
    c.a.position = ball(g, 0.5);
    c.b.position = ball(g, 0.5);
    c.a.linear_velocity = ball(g, 3.0);
    c.b.linear_velocity = ball(g, 3.0);
  }
  return cases;
}

// Closed-form cases: the juggling segments (rest <-> impact state with w = 0) and
// velocities along the rotation axis.
std::vector<Case> closed_cases(int n) {
  std::mt19937 g(1998);
  std::vector<Case> cases(n);
  int i = 0;
  for (Case& c : cases) {
    const Vec3 u = ball(g, 1.0).normalized();
    const double th = std::uniform_real_distribution<double>(-2.0, 2.0)(g);
    c.a.rotation = juggler::so3_exp<double>(ball(g, kPi));
    c.b.rotation = c.a.rotation * juggler::so3_exp<double>(th * u);
    if (i++ % 2) {
      c.a.angular_velocity = std::uniform_real_distribution<double>(-5, 5)(g) * (c.a.rotation * u);
      c.b.angular_velocity = std::uniform_real_distribution<double>(-5, 5)(g) * (c.a.rotation * u);
    }
    c.a.position = ball(g, 0.5);
    c.b.position = ball(g, 0.5);
    c.b.linear_velocity = ball(g, 3.0);
  }
  return cases;
}

const std::vector<Case>& G() {
  static const std::vector<Case> c = general_cases(64);
  return c;
}
const std::vector<Case>& C() {
  static const std::vector<Case> c = closed_cases(64);
  return c;
}

// ---- Google Benchmark programs --------------------------------------------------------

void BM_PlanClosedForm(benchmark::State& state) {
  MinAccelSegment seg;
  std::size_t i = 0;
  for (auto _ : state) {
    const Case& c = C()[i++ % C().size()];
    benchmark::DoNotOptimize(seg.plan(c.a, c.b, c.T));
  }
}
BENCHMARK(BM_PlanClosedForm);

void BM_PlanGeneral(benchmark::State& state) {
  MinAccelSegment seg;
  std::size_t i = 0;
  for (auto _ : state) {
    const Case& c = G()[i++ % G().size()];
    benchmark::DoNotOptimize(seg.plan(c.a, c.b, c.T));
  }
}
BENCHMARK(BM_PlanGeneral)->Unit(benchmark::kMicrosecond);

// The same shooting problem through MINPACK hybrd (Powell dogleg, FD Jacobian).
struct ShootingFunctor {
  using Scalar = double;
  enum { InputsAtCompileTime = 6, ValuesAtCompileTime = 6 };
  using InputType = Eigen::Matrix<double, 6, 1>;
  using ValueType = Eigen::Matrix<double, 6, 1>;
  using JacobianType = Eigen::Matrix<double, 6, 6>;
  Quat q_a, q_b;
  Vec3 w_a, w_b;
  double T;
  int n;
  std::vector<cubic_detail::TaylorNode<RiemannianCubic::kOrder>>* nodes;
  int inputs() const { return 6; }
  int values() const { return 6; }
  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& r) const {
    cubic_detail::shoot<RiemannianCubic::kOrder>(nodes->data(), n, T / n, q_a, w_a,
                                                 x.head<3>() / (T * T), x.tail<3>() / (T * T * T));
    const auto& e = (*nodes)[n];
    const Quat q_T(e.q[0][0], e.q[0][1], e.q[0][2], e.q[0][3]);
    r.resize(6);
    r.head<3>() = juggler::so3_log_quat<double>(q_b.conjugate() * q_T);
    r.tail<3>() = (Vec3(e.w[0][0], e.w[0][1], e.w[0][2]) - w_b) * T;
    return 0;
  }
};

struct PeerSolve {
  double residual;
  int nfev;
};
PeerSolve peer_hybrd(const Case& c, int steps, std::vector<cubic_detail::TaylorNode<16>>& nodes) {
  ShootingFunctor f;
  f.q_a = Quat(c.a.rotation);
  f.q_b = Quat(c.b.rotation);
  f.w_a = c.a.rotation.transpose() * c.a.angular_velocity;
  f.w_b = c.b.rotation.transpose() * c.b.angular_velocity;
  f.T = c.T;
  f.n = steps;
  nodes.resize(steps + 1);
  f.nodes = &nodes;
  Eigen::VectorXd x = RiemannianCubic::initial_guess(f.q_a, f.w_a, f.q_b, f.w_b, c.T);
  Eigen::HybridNonLinearSolver<ShootingFunctor> solver(f);
  solver.parameters.xtol = 1e-13;
  solver.parameters.maxfev = 400;
  solver.solveNumericalDiff(x);
  Eigen::VectorXd r(6);
  f(x, r);
  return {std::max(r.head<3>().norm(), r.tail<3>().norm()), int(solver.nfev)};
}

std::vector<int> steps_of_cases() {
  std::vector<int> s;
  MinAccelSegment seg;
  for (const Case& c : G()) s.push_back(seg.plan(c.a, c.b, c.T).steps);
  return s;
}
const std::vector<int>& Steps() {
  static const std::vector<int> s = steps_of_cases();
  return s;
}

void BM_PeerHybrdGeneral(benchmark::State& state) {
  std::vector<cubic_detail::TaylorNode<16>> nodes;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % G().size();
    benchmark::DoNotOptimize(peer_hybrd(G()[k], Steps()[k], nodes));
  }
}
BENCHMARK(BM_PeerHybrdGeneral)->Unit(benchmark::kMicrosecond);

// Samples one planned segment at times spread over [0, 0.5] s.
void sample_loop(benchmark::State& state, const MinAccelSegment& seg) {
  MotionSample s;
  double t = 0;
  for (auto _ : state) {
    t += 0.0123;
    if (t > 0.5) t -= 0.5;
    benchmark::DoNotOptimize(seg.sample(t, s));
    benchmark::ClobberMemory();
  }
}

void BM_SampleGeneral(benchmark::State& state) {
  MinAccelSegment seg;
  seg.plan(G()[0].a, G()[0].b, G()[0].T);
  sample_loop(state, seg);
}
BENCHMARK(BM_SampleGeneral);

void BM_SampleClosedForm(benchmark::State& state) {
  MinAccelSegment seg;
  seg.plan(C()[1].a, C()[1].b, C()[1].T);
  sample_loop(state, seg);
}
BENCHMARK(BM_SampleClosedForm);

void BM_SampleTrajectory(benchmark::State& state) {
  PaddleTrajectory traj;
  traj.reset(0.0, G()[0].a);
  for (int i = 0; i < 10; ++i) traj.append(G()[i + 1].a, 0.5);
  MotionSample s;
  double t = 0;
  for (auto _ : state) {
    t += 0.001;
    if (t > traj.end_time()) t = 0;
    benchmark::DoNotOptimize(traj.sample(t, s));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_SampleTrajectory);

// One shooting integration: our Taylor integrator vs Boost.Odeint RKF78.
void BM_ShootTaylor(benchmark::State& state) {
  const Case& c = G()[0];
  MinAccelSegment seg;
  seg.plan(c.a, c.b, c.T);
  MotionSample s0;
  seg.sample(0, s0);
  const int n = Steps()[0];
  std::vector<cubic_detail::TaylorNode<16>> nodes(n + 1);
  for (auto _ : state) {
    cubic_detail::shoot<16>(nodes.data(), n, c.T / n, s0.orientation, s0.body_angular_velocity,
                            s0.body_angular_acceleration, s0.body_angular_jerk);
    benchmark::DoNotOptimize(nodes[n].q[0][0]);
  }
}
BENCHMARK(BM_ShootTaylor)->Unit(benchmark::kMicrosecond);

#if JUGGLER_HAVE_BOOST
using OdeState = std::array<double, 13>;  // q (w x y z), w, w', w''
void rhs(const OdeState& x, OdeState& dx, double) {
  const double qw = x[0], qx = x[1], qy = x[2], qz = x[3];
  const double a = x[4], b = x[5], c = x[6];
  dx[0] = 0.5 * (-qx * a - qy * b - qz * c);
  dx[1] = 0.5 * (qw * a + qy * c - qz * b);
  dx[2] = 0.5 * (qw * b + qz * a - qx * c);
  dx[3] = 0.5 * (qw * c + qx * b - qy * a);
  for (int i = 0; i < 3; ++i) {
    dx[4 + i] = x[7 + i];
    dx[7 + i] = x[10 + i];
  }
  // w''' = -w x w''
  dx[10] = -(b * x[12] - c * x[11]);
  dx[11] = -(c * x[10] - a * x[12]);
  dx[12] = -(a * x[11] - b * x[10]);
}
OdeState odeint_shoot(const MotionSample& s0, double T) {
  namespace ode = boost::numeric::odeint;
  OdeState x{s0.orientation.w(), s0.orientation.x(), s0.orientation.y(), s0.orientation.z(),
             s0.body_angular_velocity.x(), s0.body_angular_velocity.y(), s0.body_angular_velocity.z(),
             s0.body_angular_acceleration.x(), s0.body_angular_acceleration.y(), s0.body_angular_acceleration.z(),
             s0.body_angular_jerk.x(), s0.body_angular_jerk.y(), s0.body_angular_jerk.z()};
  ode::integrate_adaptive(ode::make_controlled<ode::runge_kutta_fehlberg78<OdeState>>(1e-12, 1e-12), rhs, x,
                          0.0, T, T / 20);
  return x;
}
void BM_ShootOdeintRkf78(benchmark::State& state) {
  const Case& c = G()[0];
  MinAccelSegment seg;
  seg.plan(c.a, c.b, c.T);
  MotionSample s0;
  seg.sample(0, s0);
  for (auto _ : state) benchmark::DoNotOptimize(odeint_shoot(s0, c.T));
}
BENCHMARK(BM_ShootOdeintRkf78)->Unit(benchmark::kMicrosecond);
#endif

// ---- medians for the RESULT line -------------------------------------------------------

// Time of one call of f: the median over `blocks` blocks of `reps` back-to-back calls,
// each block timed by the thread's CPU clock (the machine is shared: CPU time leaves out
// the time this thread was descheduled) and, for reference, by the wall clock.
struct Timing {
  double cpu, wall;
};
double thread_cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}
template <typename F>
Timing per_call(F&& f, int reps, int blocks = 5) {
  std::vector<double> c(blocks), w(blocks);
  for (int b = 0; b < blocks; ++b) {
    const double c0 = thread_cpu_seconds();
    const auto w0 = std::chrono::steady_clock::now();
    for (int r = 0; r < reps; ++r) f();
    w[b] = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count() / reps;
    c[b] = (thread_cpu_seconds() - c0) / reps;
  }
  std::nth_element(c.begin(), c.begin() + blocks / 2, c.end());
  std::nth_element(w.begin(), w.begin() + blocks / 2, w.end());
  return {c[blocks / 2], w[blocks / 2]};
}
double max_of(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();

  MinAccelSegment seg;
  // CPU time of one sample of the planned segment, at times marching through it.
  auto sampling_cpu = [](const MinAccelSegment& planned) {
    MotionSample s;
    double t = 0;
    return per_call([&] {
      planned.sample(t, s);
      benchmark::DoNotOptimize(s);
      t = t > 0.5 ? 0.0 : t + 0.00731;
    }, 200).cpu;
  };
  std::vector<double> closed, bvp, peer, sample, sample_closed, bvp_wall;
  int worst_fine = 0, not_ok = 0;
  double worst_res = 0, worst_peer_res = 0;
  std::vector<cubic_detail::TaylorNode<16>> nodes;
  for (const Case& c : C()) {
    closed.push_back(per_call([&] { benchmark::DoNotOptimize(seg.plan(c.a, c.b, c.T)); }, 200).cpu);
    sample_closed.push_back(sampling_cpu(seg));
  }
  for (std::size_t k = 0; k < G().size(); ++k) {
    const Case& c = G()[k];
    const Timing tb = per_call([&] { benchmark::DoNotOptimize(seg.plan(c.a, c.b, c.T)); }, 5);
    bvp.push_back(tb.cpu);
    bvp_wall.push_back(tb.wall);
    const SegmentResult r = seg.plan(c.a, c.b, c.T);
    if (r.status != PlanStatus::kOk || r.kind != SegmentKind::kGeneral) ++not_ok;
    worst_res = std::max(worst_res, r.residual);
    worst_fine = std::max(worst_fine, r.iterations);
    sample.push_back(sampling_cpu(seg));
    PeerSolve p{};
    peer.push_back(per_call([&] { p = peer_hybrd(c, r.steps, nodes); }, 2, 3).cpu);
    worst_peer_res = std::max(worst_peer_res, p.residual);
  }
  const double closed_us = 1e6 * median_of(closed), bvp_us = 1e6 * median_of(bvp);
  const double sample_ns = 1e9 * median_of(sample), peer_us = 1e6 * median_of(peer);
  std::printf("(times: thread CPU time, median over cases of the median of 5 blocks)\n");
  std::printf("closed form plan: median %.3f us, worst %.3f us (%zu cases)\n", closed_us,
              1e6 * max_of(closed), closed.size());
  std::printf("general plan:     median %.1f us, worst %.1f us (wall clock median %.1f us), worst "
              "residual %.1e, worst fine evaluations %d, not ok %d (%zu cases)\n",
              bvp_us, 1e6 * max_of(bvp), 1e6 * median_of(bvp_wall), worst_res, worst_fine, not_ok,
              bvp.size());
  std::printf("peer hybrd (MINPACK, FD Jacobian, same integrator): median %.1f us, worst residual "
              "%.1e; ratio peer/ours %.2f\n",
              peer_us, worst_peer_res, peer_us / bvp_us);
  std::printf("sample: general median %.1f ns worst %.1f ns; closed form median %.1f ns\n", sample_ns,
              1e9 * max_of(sample), 1e9 * median_of(sample_closed));
#if JUGGLER_HAVE_BOOST
  {
    const Case& c = G()[0];
    seg.plan(c.a, c.b, c.T);
    MotionSample s0, s1;
    seg.sample(0, s0);
    seg.sample(c.T, s1);
    const OdeState x = odeint_shoot(s0, c.T);
    const Quat q(x[0], x[1], x[2], x[3]);
    const double err = juggler::so3_log_quat<double>(q.normalized().conjugate() * s1.orientation).norm();
    std::printf("odeint RKF78 (tol 1e-12) end-rotation difference to the Taylor integrator: %.1e rad\n", err);
  }
#endif
  std::printf("RESULT planner closed_us=%.3f bvp_us=%.1f sample_ns=%.1f\n", closed_us, bvp_us, sample_ns);
  return 0;
}
