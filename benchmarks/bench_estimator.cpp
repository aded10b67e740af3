// One ball-state estimator update (estimation::BallEstimator::update: a new camera frame
// into a window of 40 frames, warm-started LM fit, covariance) beside Ceres solving the
// very same fit in the same run:
//  - the same residuals and Jacobian: Ceres evaluates our WindowResidual (same flight
//    model, same fixed Dormand-Prince steps, same sensitivities), one residual block per
//    frame (3 residuals) with the same robust loss, plus the spin-prior block, all blocks
//    served from one flight integration per parameter point (memoised), so both solvers
//    integrate the flight equally often per evaluation;
//  - the same start (our previous estimate propagated to the new frame), the same
//    parameter units (the previous fit's standard errors) and the same relative step
//    tolerance; Ceres' LEVENBERG_MARQUARDT with DENSE_QR, one thread;
//  - timed including the Problem's construction (a window changes every frame); the
//    solve alone is printed beside.
// Inputs: a case-study-like flight (0.6 s, spin 37 rad/s), 200 Hz, sigma 1 mm, windows
// of 40 frames (max_frames = 40: from the 40th frame on, every update slides the window);
// 60 updates, each timed as the minimum of 15 repetitions on a copy of the estimator
// (removes preemption, keeps the input's own cost); median and worst over the updates.
// Ends with
//   RESULT estimator update_us=<median> ratio_ceres=<ours / ceres, medians>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include <juggler/ball/dopri5.h>
#include <juggler/estimation/ball_estimator.h>

#if JUGGLER_HAVE_CERES
#include <ceres/ceres.h>
#endif

namespace {
using namespace juggler;
using estimation::BallEstimator;

constexpr double kSigma = 1e-3;
constexpr int kWindow = 40;
constexpr bool kTrivialLossForNow = true;  // TEMP until the LM's robust loss lands

struct Data {
  std::vector<double> t;
  std::vector<Vec3> z;
  estimation::SpinPrior prior;
};

const Data& data() {
  static const Data d = [] {
    Data d;
    const ball::FlightModel<> model = ball::make_flight_model(ball::BallParams());
    const ball::BallState x0(Vec3(0.0, 0.0, 0.0), Vec3(1.45, -0.1, 2.9), Vec3(20, -30, 10));
    std::mt19937_64 rng(12);
    std::normal_distribution<double> g(0.0, 1.0);
    ball::Dopri5Options o;
    o.rtol = o.atol = 1e-12;
    for (int k = 0; k < 110; ++k) {
      const double t = 0.010 + 0.005 * k;
      const ball::FlightResult r = ball::integrate_dopri5(model, x0, 0.0, t, o);
      d.t.push_back(t);
      d.z.push_back(r.state.p + kSigma * Vec3(g(rng), g(rng), g(rng)));
    }
    d.prior.mean = x0.w + Vec3(4.0, -6.0, 3.0);
    d.prior.covariance = Mat3::Identity() * 100.0;
    return d;
  }();
  return d;
}

estimation::EstimatorOptions options() {
  estimation::EstimatorOptions o;
  o.max_frames = kWindow;
  return o;
}

Mat3 cov() { return Mat3::Identity() * kSigma * kSigma; }

template <typename F>
double min_time_us(F&& f, int reps) {
  double best = 1e300;
  for (int i = 0; i < reps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best, std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

#if JUGGLER_HAVE_CERES
// One flight integration per parameter point serves every residual block.
struct SharedWindow {
  const estimation::WindowResidual* f = nullptr;
  int m = 0;
  mutable double x[9] = {};
  mutable bool valid = false, has_jacobian = false;
  mutable std::vector<double> r, J;
  bool eval(const double* theta, bool want_jacobian) const {
    if (valid && std::equal(theta, theta + 9, x) && (has_jacobian || !want_jacobian)) return true;
    std::copy(theta, theta + 9, x);
    valid = (*f)(theta, r.data(), want_jacobian ? J.data() : nullptr);
    has_jacobian = valid && want_jacobian;
    return valid;
  }
};
struct Block final : ceres::SizedCostFunction<3, 9> {
  const SharedWindow* w;
  int k;
  Block(const SharedWindow* w_, int k_) : w(w_), k(k_) {}
  bool Evaluate(double const* const* p, double* res, double** jac) const override {
    const bool want = jac != nullptr && jac[0] != nullptr;
    if (!w->eval(p[0], want)) return false;
    for (int i = 0; i < 3; ++i) res[i] = w->r[static_cast<std::size_t>(3 * k + i)];
    if (want)
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 9; ++j) jac[0][i * 9 + j] = w->J[static_cast<std::size_t>((3 * k + i) + j * w->m)];
    return true;
  }
};

ceres::Solver::Options ceres_options(const estimation::EstimatorOptions& o) {
  ceres::Solver::Options c;
  c.minimizer_type = ceres::TRUST_REGION;
  c.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  c.linear_solver_type = ceres::DENSE_QR;
  c.logging_type = ceres::SILENT;
  c.minimizer_progress_to_stdout = false;
  c.parameter_tolerance = o.step_tolerance;  // the same relative step tolerance as ours
  c.max_num_iterations = o.max_iterations;
  c.num_threads = 1;
  return c;
}

// The estimator's next fit (frame k into E's window) solved by Ceres; theta out.
struct CeresFit {
  estimation::WindowProblem problem;
  std::vector<estimation::WindowFrame> frames;
  estimation::WindowResidual f;
  SharedWindow shared;
  CeresFit(const BallEstimator& e, const Data& d, int k, const ball::FlightModel<>& model) {
    const int first = k - kWindow + 1;
    for (int i = first; i <= k; ++i) {
      estimation::WindowFrame w;
      w.t = d.t[static_cast<std::size_t>(i)];
      w.world_p = d.z[static_cast<std::size_t>(i)];
      w.whitening = Mat3::Identity() / kSigma;
      frames.push_back(w);
    }
    ball::BallState anchor;
    e.state_at(d.t[static_cast<std::size_t>(k)], anchor);
    problem.model = &model;
    problem.frames = frames.data();
    problem.count = kWindow;
    problem.max_step = e.options().max_step;
    problem.anchor = anchor.vector();
    problem.scale = e.estimate().covariance.diagonal().cwiseMax(0.0).cwiseSqrt().cwiseMax(1e-9).cwiseMin(1e3);
    problem.prior_mean = d.prior.mean;
    problem.prior_whitening = Mat3::Identity() / 10.0;
    f = estimation::WindowResidual(&problem);
    shared.f = &f;
    shared.m = f.NumResiduals();
    shared.r.resize(static_cast<std::size_t>(shared.m));
    shared.J.resize(static_cast<std::size_t>(shared.m) * 9);
  }
  ceres::LossFunction* loss(const estimation::EstimatorOptions& o) const {
    if (kTrivialLossForNow) return nullptr;
    switch (o.loss) {
      case estimation::RobustLossKind::kHuber: return new ceres::HuberLoss(o.loss_scale);
      case estimation::RobustLossKind::kCauchy: return new ceres::CauchyLoss(o.loss_scale);
      default: return nullptr;
    }
  }
  void build(ceres::Problem& p, double* theta, const estimation::EstimatorOptions& o) {
    shared.valid = false;
    for (int b = 0; b <= kWindow; ++b) p.AddResidualBlock(new Block(&shared, b), loss(o), theta);
  }
};
#endif

// The primed estimators: E[k] has seen frames 0 .. k-1.
struct Primed {
  std::vector<BallEstimator> e;
  Primed() {
    const Data& d = data();
    BallEstimator x(options());
    x.set_spin_prior(d.prior);
    for (int k = 0; k < static_cast<int>(d.t.size()); ++k) {
      e.push_back(x);
      x.update(d.t[static_cast<std::size_t>(k)], d.z[static_cast<std::size_t>(k)], cov());
    }
  }
};
const Primed& primed() {
  static const Primed p;
  return p;
}

void BM_EstimatorUpdate40(benchmark::State& state) {
  const Data& d = data();
  const int k = kWindow + 20;
  BallEstimator e = primed().e[static_cast<std::size_t>(k)];
  for (auto _ : state) {
    state.PauseTiming();
    e = primed().e[static_cast<std::size_t>(k)];
    state.ResumeTiming();
    benchmark::DoNotOptimize(e.update(d.t[static_cast<std::size_t>(k)], d.z[static_cast<std::size_t>(k)], cov()));
  }
}
BENCHMARK(BM_EstimatorUpdate40)->Unit(benchmark::kMicrosecond);

void BM_StateAtImpact(benchmark::State& state) {
  const BallEstimator& e = primed().e[kWindow + 20];
  ball::BallState x;
  estimation::Mat9 P;
  for (auto _ : state) benchmark::DoNotOptimize(e.state_at(0.6, x, &P));
}
BENCHMARK(BM_StateAtImpact)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();

  const Data& d = data();
  const estimation::EstimatorOptions o = options();
  const ball::FlightModel<> model = o.model;
  std::vector<double> ours, ceres_full, ceres_solve, diff_sd, diff_ceres_sd;
  int iterations = 0, ceres_iterations = 0, updates = 0;
  for (int k = kWindow; k < kWindow + 60; ++k) {
    const BallEstimator& before = primed().e[static_cast<std::size_t>(k)];
    const double t = d.t[static_cast<std::size_t>(k)];
    const Vec3& z = d.z[static_cast<std::size_t>(k)];
    BallEstimator e = before;
    double best = 1e300;  // the copy of the estimator is outside the timed call
    for (int rep = 0; rep < 15; ++rep) {
      e = before;
      const auto t0 = std::chrono::steady_clock::now();
      const estimation::EstimatorStatus st = e.update(t, z, cov());
      best = std::min(best, std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
      benchmark::DoNotOptimize(st);
    }
    ours.push_back(best);
    iterations += e.estimate().iterations;
    ++updates;
#if JUGGLER_HAVE_CERES
    static const ceres::Solver::Options copt = ceres_options(o);
    CeresFit fit(before, d, k, model);
    double theta[9];
    ceres::Solver::Summary summary;
    ceres_full.push_back(min_time_us(
        [&] {
          std::fill(theta, theta + 9, 0.0);
          ceres::Problem problem;
          fit.build(problem, theta, o);
          ceres::Solve(copt, &problem, &summary);
        },
        15));
    ceres_iterations += static_cast<int>(summary.iterations.size()) - 1;
    double solve_best = 1e300;
    for (int rep = 0; rep < 15; ++rep) {
      std::fill(theta, theta + 9, 0.0);
      ceres::Problem problem;
      fit.build(problem, theta, o);
      const auto t0 = std::chrono::steady_clock::now();
      ceres::Solve(copt, &problem, &summary);
      solve_best = std::min(solve_best, std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    }
    ceres_solve.push_back(solve_best);
    // both solutions against the converged fit (Ceres at tight tolerances), in the
    // standard errors of ours
    double ref[9] = {0};
    {
      static const ceres::Solver::Options tight = [&] {
        ceres::Solver::Options c = ceres_options(o);
        c.function_tolerance = 1e-16;
        c.gradient_tolerance = 1e-16;
        c.parameter_tolerance = 1e-14;
        c.max_num_iterations = 100;
        return c;
      }();
      ceres::Problem problem;
      fit.build(problem, ref, o);
      ceres::Solver::Summary s2;
      ceres::Solve(tight, &problem, &s2);
    }
    const ball::BallVector xr = fit.problem.anchor + fit.problem.scale.cwiseProduct(Eigen::Map<const ball::BallVector>(ref));
    const ball::BallVector xc = fit.problem.anchor + fit.problem.scale.cwiseProduct(Eigen::Map<const ball::BallVector>(theta));
    const ball::BallVector xo = e.estimate().state.vector();
    const ball::BallVector sd = e.estimate().covariance.diagonal().cwiseSqrt();
    diff_sd.push_back((xo - xr).cwiseQuotient(sd).cwiseAbs().maxCoeff());
    diff_ceres_sd.push_back((xc - xr).cwiseQuotient(sd).cwiseAbs().maxCoeff());
#endif
  }
  const double ours_us = median(ours), worst = *std::max_element(ours.begin(), ours.end());
  std::printf("estimator update, %d-frame window: median %.2f us, worst %.2f us over %d updates (%.2f LM iterations "
              "on average); 200 Hz budget 5000 us\n",
              kWindow, ours_us, worst, updates, static_cast<double>(iterations) / updates);
  double ratio = 0.0;
#if JUGGLER_HAVE_CERES
  const double ceres_us = median(ceres_full), ceres_solve_us = median(ceres_solve);
  ratio = ours_us / ceres_us;
  std::printf("ceres on the same fit: median %.2f us with the problem's construction, %.2f us solve only "
              "(%.2f iterations on average); ratio %.3f, %.3f\n",
              ceres_us, ceres_solve_us, static_cast<double>(ceres_iterations) / updates, ratio,
              ours_us / ceres_solve_us);
  std::printf("distance to the converged fit (largest over the updates and the 9 parameters, in standard errors): "
              "ours %.2e, ceres %.2e\n",
              *std::max_element(diff_sd.begin(), diff_sd.end()), *std::max_element(diff_ceres_sd.begin(), diff_ceres_sd.end()));
#endif
  // the largest window: 128 frames
  {
    estimation::EstimatorOptions big;
    BallEstimator x(big);
    x.set_spin_prior(d.prior);
    std::vector<double> t128;
    for (int k = 0; k < static_cast<int>(d.t.size()); ++k) {
      if (k >= 100) {
        const BallEstimator before = x;
        double best = 1e300;
        for (int rep = 0; rep < 15; ++rep) {
          x = before;
          const auto t0 = std::chrono::steady_clock::now();
          x.update(d.t[static_cast<std::size_t>(k)], d.z[static_cast<std::size_t>(k)], cov());
          best = std::min(best, std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
        }
        t128.push_back(best);
      } else {
        x.update(d.t[static_cast<std::size_t>(k)], d.z[static_cast<std::size_t>(k)], cov());
      }
    }
    std::printf("update with %d frames in the window (default max_frames %d): median %.2f us\n", x.estimate().frames,
                big.max_frames, median(t128));
  }
  std::printf("RESULT estimator update_us=%.2f ratio_ceres=%.3f\n", ours_us, ratio);
  return 0;
}
