// One full impact plan (stage 1 by least squares as the paper, stage 2, orientation,
// paddle state) for the first impact of case 1, beside
//  (a) the yardstick: one 0.5 s flight from the case-1 start with the adaptive
//      Dormand-Prince at rtol = atol = 1e-10 (the flight of bench_flight), and
//  (b) the same two least-squares stages solved by Ceres (LEVENBERG_MARQUARDT,
//      DENSE_QR) the way Ceres is used: AutoDiffCostFunction through the same flight
//      model, integrated by the same fixed-mesh Dormand-Prince (ball::integrate_dopri5_mesh
//      on ceres::Jet, the very meshes ours uses), same initial guesses, then the same
//      closed-form orientation and eq. 4a. This is ratio_ceres.
//  (c) a solver-only comparison, printed beside it: Ceres evaluating our very residual
//      functors (same flights, same analytic-sensitivity Jacobians), so that the
//      difference is the solvers alone.
// Worst case: 64 seeded impacts around case 1 (perturbed start, intervals 0.25-0.6 s);
// each input is timed as the minimum of 15 repetitions (removes preemption noise, keeps
// the input's own cost), the worst is the maximum over inputs.
// Hostile worst case (docs/bad_input.md): 1,728 hostile but finite inputs (intervals 1.1 ms to the
// envelope's 5 s, speeds to 25 m/s, spins to 1.7e4 rad/s, targets near the impact, 3 m
// away and 1 km out of reach) through the default solver; each timed once, then the 24
// slowest re-timed as the minimum of 15 repetitions. The work bound
// (ImpactOptions::max_flight_steps, max_solve_work) is what keeps it under 1 ms.
// Ends with
//   RESULT impact plan_us=<median> flights=<plan / flight> ratio_ceres=<ours / ceres>
//   RESULT impact_worst worst_us=<max over hostile inputs> inputs=<n> work_limited=<k>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include <juggler/ball/ball.h>
#include <juggler/ball/velocity_sensitivity.h>
#include <juggler/batting/impact_solver.h>

#if JUGGLER_HAVE_CERES
#include <ceres/ceres.h>
#endif

#include "bench_support.h"

namespace {
using juggler::bench::min_time_us;
const auto median = juggler::bench::upper_median;  // the upper median, as these figures always were
using namespace juggler;

const ball::BallState kStart(Vec3(0.25, 0.0, 0.4), Vec3(1.65, -0.2, 0.05));

batting::ImpactSolver<>& solver() {
  static batting::ImpactSolver<> s = batting::make_default_impact_solver();
  return s;
}

double plan_once(const ball::BallState& x, double dt_in, double dt_out) {
  batting::ImpactPlan plan;
  solver().solve(x, dt_in, dt_out, Vec3::Zero(), plan);
  benchmark::DoNotOptimize(plan.world_v_paddle);
  return plan.world_v_paddle.x();
}

double flight_once() {
  ball::Dopri5Options o;
  o.rtol = o.atol = 1e-10;
  const ball::FlightResult r = ball::integrate_dopri5(solver().model(), kStart, 0.0, 0.5, o);
  benchmark::DoNotOptimize(r.state.p);
  return r.state.p.x();
}

#if JUGGLER_HAVE_CERES
// Both Ceres stages evaluate exactly our residual functors (same flights, same
// Jacobians: batting/impact_solver.h), converted to Ceres' row-major Jacobian layout.
template <typename Functor, int N>
struct CeresStage final : ceres::SizedCostFunction<N, N> {
  Functor f;
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    Eigen::Matrix<double, N, N> Jc;  // column-major, as our functors write it
    if (!f(x[0], r, (J && J[0]) ? Jc.data() : nullptr)) return false;
    if (J && J[0]) {
      Eigen::Map<Eigen::Matrix<double, N, N, Eigen::RowMajor>> Jr(J[0]);
      Jr = Jc;
    }
    return true;
  }
};
using CeresPrediction = CeresStage<batting::detail::PredictionResidual<ball::FlightModel<>>, 6>;
using CeresThrow = CeresStage<batting::detail::ThrowResidual<ball::FlightModel<>>, 3>;

// The same stages as templated residuals for ceres::AutoDiffCostFunction, through the
// same flight model on the same fixed meshes.
struct AutoPrediction {
  const ball::FlightModel<>* model;
  ball::BallState measured;
  ball::FlightSteps mesh;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    const Vec3T<T> p0(x[0], x[1], x[2]), v0(x[3], x[4], x[5]), w = measured.w.cast<T>();
    Vec3T<T> p1, v1;
    if (!ball::integrate_dopri5_mesh<T>(*model, p0, v0, w, mesh, p1, v1)) return false;
    for (int i = 0; i < 3; ++i) {
      r[i] = p1[i] - measured.p[i];
      r[3 + i] = v1[i] - measured.v[i];
    }
    return true;
  }
};
struct AutoThrow {
  const ball::FlightModel<>* model;
  Vec3 p_imp, w_plus, target;
  ball::FlightSteps mesh;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    const Vec3T<T> p0 = p_imp.cast<T>(), v0(x[0], x[1], x[2]), w = w_plus.cast<T>();
    Vec3T<T> p1, v1;
    if (!ball::integrate_dopri5_mesh<T>(*model, p0, v0, w, mesh, p1, v1)) return false;
    for (int i = 0; i < 3; ++i) r[i] = p1[i] - target[i];
    return true;
  }
};

ceres::Solver::Options ceres_options() {
  ceres::Solver::Options o;
  o.minimizer_type = ceres::TRUST_REGION;
  o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  o.linear_solver_type = ceres::DENSE_QR;
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  o.function_tolerance = 1e-20;
  o.gradient_tolerance = 1e-20;
  o.parameter_tolerance = 1e-12;  // the same relative step tolerance as ours
  o.max_num_iterations = 50;
  o.num_threads = 1;
  return o;
}

/// Both stages with Ceres, same initial guesses and step counts as ours, then the
/// closed-form mirror law and eq. 4a (as ours does for this spin-free case).
double ceres_plan_once(const ball::BallState& x, double dt_in, double dt_out, bool autodiff,
                       Vec3* v_plus_out = nullptr) {
  static const ceres::Solver::Options options = ceres_options();
  // Stage 1.
  auto* pred = new CeresPrediction;
  pred->f.model = &solver().model();
  pred->f.measured = x;
  const batting::ImpactOptions& io = solver().options();
  const double kd = solver().model().coefficients.drag;
  const ball::BallState g = ball::linear_drag_flight<double>(x, dt_in, kd * x.v.norm(), solver().model().gravity);
  pred->f.mesh = batting::flight_mesh(solver().model(), g.v, x.w, -dt_in, io.flight_tolerance, io.flight_max_step);
  pred->f.coarse = batting::coarse_flight_mesh(solver().model(), g.v, x.w, -dt_in, io.flight_tolerance, io.flight_max_step);
  double x1[6] = {g.p.x(), g.p.y(), g.p.z(), g.v.x(), g.v.y(), g.v.z()};
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::CostFunction* stage1 = pred;
  if (autodiff) {
    stage1 = new ceres::AutoDiffCostFunction<AutoPrediction, 6, 6>(
        new AutoPrediction{&solver().model(), x, pred->f.mesh});
    delete pred;
  }
  {
    ceres::Problem problem(po);
    problem.AddResidualBlock(stage1, nullptr, x1);
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
  }
  const Vec3 p_imp(x1[0], x1[1], x1[2]), v_minus(x1[3], x1[4], x1[5]);
  // Stage 2 from the same closed-form guess as ours.
  auto* thr = new CeresThrow;
  thr->f.model = &solver().model();
  thr->f.p_imp = p_imp;
  thr->f.target = Vec3::Zero();
  const double gr = solver().model().gravity, T = dt_out;
  Vec3 v = (thr->f.target - p_imp) / T;
  v.z() += 0.5 * gr * T;
  const double c = kd * v.norm();
  Vec3 u = thr->f.target - p_imp;
  u.z() += gr / c * T;
  Vec3 v0 = u * (c / -std::expm1(-c * T));
  v0.z() -= gr / c;
  thr->f.mesh = batting::flight_mesh(solver().model(), v0, Vec3::Zero(), dt_out, io.flight_tolerance, io.flight_max_step);
  thr->f.coarse =
      batting::coarse_flight_mesh(solver().model(), v0, Vec3::Zero(), dt_out, io.flight_tolerance, io.flight_max_step);
  double x2[3] = {v0.x(), v0.y(), v0.z()};
  ceres::CostFunction* stage2 = thr;
  if (autodiff) {
    stage2 = new ceres::AutoDiffCostFunction<AutoThrow, 3, 3>(
        new AutoThrow{&solver().model(), p_imp, Vec3::Zero(), thr->f.target, thr->f.mesh});
    delete thr;
  }
  {
    ceres::Problem problem(po);
    problem.AddResidualBlock(stage2, nullptr, x2);
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
  }
  const Vec3 v_plus(x2[0], x2[1], x2[2]);
  // Mirror law and the paddle velocity (eq. 4a).
  const Vec3 n = (v_plus - v_minus).normalized();
  double theta, phi;
  batting::normal_to_angles(n, theta, phi);
  const Mat3 R = batting::paddle_rotation(theta, phi);
  const Vec3 vp = solver().rebound().paddle_velocity(R, v_minus, v_plus, Vec3::Zero());
  benchmark::DoNotOptimize(vp);
  if (v_plus_out) *v_plus_out = v_plus;
  return vp.x();
}
#endif

/// The worst solve over hostile but finite inputs (see the header comment); prints the
/// RESULT impact_worst line for the default solver (empty prefix), a plain line otherwise.
void hostile_worst(batting::ImpactSolver<>& s, const char* prefix) {
  struct Input {
    ball::BallState x;
    double dt_in, dt_out;
    Vec3 target;
  };
  std::vector<Input> inputs;
  const double dts[] = {0.0011, 0.3, 0.8, 1.2, 2.0, 5.0};
  const Vec3 vs[] = {Vec3(1.65, -0.2, 0.05), Vec3(20, 0, 15), Vec3(0, 0, 15), Vec3(0, 3, -15)};
  const Vec3 ws[] = {Vec3::Zero(), Vec3(40, -40, 40), Vec3(0, 300, 0), Vec3(1e4, -1e4, 1e4)};
  const Vec3 ds[] = {Vec3(0.02, 0, 0.01), Vec3(3, 1, 2), Vec3(1e3, 0, 0)};
  for (double a : dts)
    for (double b : dts)
      for (const Vec3& v : vs)
        for (const Vec3& w : ws)
          for (const Vec3& d : ds) {
            const ball::BallState x(Vec3(0.25, 0.0, 0.4), v, w);
            inputs.push_back({x, a, b, x.p + v * a + d});   // the target relative to a straight-line guess
          }
  std::vector<std::pair<double, std::size_t>> once;
  int limited = 0, most_work = 0;
  batting::ImpactPlan plan;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const Input& in = inputs[i];
    once.emplace_back(min_time_us([&] { s.solve(in.x, in.dt_in, in.dt_out, in.target, plan); }, 1), i);
    if (plan.status == batting::ImpactStatus::kWorkLimit) ++limited;
    most_work = std::max(most_work, plan.flight_work);
  }
  std::sort(once.rbegin(), once.rend());
  double worst = 0.0;
  std::size_t worst_i = 0;
  for (std::size_t k = 0; k < std::min<std::size_t>(24, once.size()); ++k) {
    const Input& in = inputs[once[k].second];
    const double t = min_time_us([&] { s.solve(in.x, in.dt_in, in.dt_out, in.target, plan); }, 15);
    if (t > worst) {
      worst = t;
      worst_i = once[k].second;
    }
  }
  const Input& w = inputs[worst_i];
  s.solve(w.x, w.dt_in, w.dt_out, w.target, plan);
  std::printf("%shostile inputs: %zu, %d stopped at the work limit, most work %d units (max_solve_work %d); worst %.1f us "
              "at dt_in %.4g s, dt_out %.4g s, |v| %.3g m/s, |w| %.3g rad/s: %s, %d units, %d spin passes\n",
              prefix, inputs.size(), limited, most_work, s.options().max_solve_work, worst, w.dt_in, w.dt_out,
              w.x.v.norm(), w.x.w.norm(), batting::to_string(plan.status), plan.flight_work, plan.spin_iterations);
  if (!*prefix)
    std::printf("RESULT impact_worst worst_us=%.1f inputs=%zu work_limited=%d\n", worst, inputs.size(), limited);
}

void BM_ImpactPlan(benchmark::State& state) {
  for (auto _ : state) plan_once(kStart, 0.3, 0.5);
}
BENCHMARK(BM_ImpactPlan)->Unit(benchmark::kMicrosecond);

void BM_FlightYardstick(benchmark::State& state) {
  for (auto _ : state) flight_once();
}
BENCHMARK(BM_FlightYardstick)->Unit(benchmark::kMicrosecond);

#if JUGGLER_HAVE_CERES
void BM_CeresPlan(benchmark::State& state) {
  for (auto _ : state) ceres_plan_once(kStart, 0.3, 0.5, true);
}
BENCHMARK(BM_CeresPlan)->Unit(benchmark::kMicrosecond);
void BM_CeresPlanOurFunctors(benchmark::State& state) {
  for (auto _ : state) ceres_plan_once(kStart, 0.3, 0.5, false);
}
BENCHMARK(BM_CeresPlanOurFunctors)->Unit(benchmark::kMicrosecond);
#endif

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();

  // Medians of interleaved repeated measurements (machine load hits all three alike).
  std::vector<double> plan_t, flight_t, ceres_t, ceres_f_t;
  for (int round = 0; round < 31; ++round) {
    plan_t.push_back(min_time_us([] { plan_once(kStart, 0.3, 0.5); }, 20));
    flight_t.push_back(min_time_us([] { flight_once(); }, 20));
#if JUGGLER_HAVE_CERES
    ceres_t.push_back(min_time_us([] { ceres_plan_once(kStart, 0.3, 0.5, true); }, 20));
    ceres_f_t.push_back(min_time_us([] { ceres_plan_once(kStart, 0.3, 0.5, false); }, 20));
#endif
  }
  const double plan_us = median(plan_t), flight_us = median(flight_t);
  const double ceres_us = ceres_t.empty() ? 0.0 : median(ceres_t);
  const double ceres_f_us = ceres_f_t.empty() ? 0.0 : median(ceres_f_t);

#if JUGGLER_HAVE_CERES
  {  // Same answer from both solvers.
    batting::ImpactPlan plan;
    solver().solve(kStart, 0.3, 0.5, Vec3::Zero(), plan);
    Vec3 vp, vf;
    ceres_plan_once(kStart, 0.3, 0.5, true, &vp);
    ceres_plan_once(kStart, 0.3, 0.5, false, &vf);
    std::printf("ours vs ceres: |v+ difference| = %.2e m/s (autodiff), %.2e m/s (our functors)\n",
                (plan.v_plus - vp).norm(), (plan.v_plus - vf).norm());
  }
#endif

  // Worst case over seeded inputs.
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0), dt(0.25, 0.6);
  std::vector<double> per_input;
  int failures = 0;
  for (int k = 0; k < 64; ++k) {
    ball::BallState x = kStart;
    x.p += Vec3(0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng));
    x.v += Vec3(0.2 * u(rng), 0.1 * u(rng), 0.3 * u(rng));
    const double a = dt(rng), b = dt(rng);
    batting::ImpactPlan plan;
    if (!batting::usable(solver().solve(x, a, b, Vec3::Zero(), plan))) ++failures;
    per_input.push_back(min_time_us([&] { plan_once(x, a, b); }, 15));
  }
  const double worst = *std::max_element(per_input.begin(), per_input.end());
  const double med_inputs = median(per_input);
  std::printf("plan: case-1 median %.2f us, flight yardstick %.2f us, ceres (autodiff) %.2f us\n", plan_us, flight_us,
              ceres_us);
  std::printf("solver only: ceres on our functors %.2f us, ratio %.3f\n", ceres_f_us,
              ceres_f_us > 0 ? plan_us / ceres_f_us : 0.0);
  std::printf("plan over 64 seeded inputs: median %.2f us, worst %.2f us (worst/median %.2f), %d failed\n",
              med_inputs, worst, worst / med_inputs, failures);
  std::printf("RESULT impact plan_us=%.2f flights=%.2f ratio_ceres=%.3f\n", plan_us, plan_us / flight_us,
              ceres_us > 0 ? plan_us / ceres_us : 0.0);
  hostile_worst(solver(), "");
  {  // the other real-time orientation rule, for information
    batting::ImpactOptions o;
    o.orientation = batting::OrientationRule::kNormalVelocity;
    batting::ImpactSolver<> normal = batting::make_default_impact_solver(o);
    hostile_worst(normal, "kNormalVelocity: ");
  }
  return 0;
}
