// One ball-state estimator update (estimation::BallEstimator::update: a new camera frame
// into a window of 40 frames, warm-started LM fit with the Huber loss, covariance) beside
// Ceres solving the very same fit in the same run (the same problem: frames, robust loss
// on each frame's 3-D block and on the spin-prior block, start = our previous estimate
// propagated to the new frame, parameters in the previous fit's standard errors;
// LEVENBERG_MARQUARDT with DENSE_QR, one thread, default tolerances), in two ways:
//  (a) the way Ceres is used: automatic differentiation (ceres::Jet<double, 9>) through
//      the same flight model on the same fixed Dormand-Prince steps
//      (ball::integrate_dopri5_mesh, one step per frame interval). One residual block per
//      frame, as a per-frame loss needs; all blocks served by one flight per parameter
//      point (memoised), so the flight is not integrated once per block. This is
//      ratio_ceres.
//  (b) solver only: Ceres evaluating our very WindowResidual (same flights, same
//      analytic sensitivities), memoised the same way, so the difference is the solvers.
// Timed including the Problem's construction (a window changes every frame); the solve
// alone is printed beside. Inputs: a case-study-like flight (0.6 s, spin 37 rad/s),
// 200 Hz, sigma 1 mm; max_frames = 40, so from the 40th frame on every update slides
// the window; 60 updates, each timed as the minimum of 15 repetitions on a copy of the
// estimator (removes preemption, keeps the input's own cost); medians over the updates,
// and our worst. Both answers are compared with the converged fit (Ceres at tight
// tolerances), in standard errors. Ends with
//   RESULT estimator update_us=<median> ratio_ceres=<ours / ceres autodiff, medians>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <type_traits>
#include <vector>

#include <benchmark/benchmark.h>

#include <juggler/ball/dopri5.h>
#include <juggler/ball/velocity_sensitivity.h>
#include <juggler/estimation/ball_estimator.h>

#if JUGGLER_HAVE_CERES
#include <ceres/ceres.h>
#endif

#include "bench_support.h"

namespace {
using juggler::bench::min_time_us;
const auto median = juggler::bench::upper_median;  // the upper median, as these figures always were
using namespace juggler;
using estimation::BallEstimator;

constexpr double kSigma = 1e-3;
constexpr int kWindow = 40;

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

#if JUGGLER_HAVE_CERES
// One flight per parameter point serves every residual block: Window::eval computes
// all residuals (and the Jacobian when asked) and caches them for the point.
struct SharedWindow {
  const estimation::WindowProblem* problem = nullptr;
  bool autodiff = false;
  int m = 0;
  mutable double x[9] = {};
  mutable bool valid = false, has_jacobian = false;
  mutable std::vector<double> r, J;  // J column-major m x 9

  bool eval(const double* theta, bool want_jacobian) const {
    if (valid && std::equal(theta, theta + 9, x) && (has_jacobian || !want_jacobian)) return true;
    std::copy(theta, theta + 9, x);
    if (!autodiff) valid = estimation::WindowResidual(problem)(theta, r.data(), want_jacobian ? J.data() : nullptr);
    else valid = want_jacobian ? run<ceres::Jet<double, 9>>(theta) : run<double>(theta);
    has_jacobian = valid && want_jacobian;
    return valid;
  }

  // The residuals of window_residual.h through ball::integrate_dopri5_mesh on scalar T.
  template <typename T>
  bool run(const double* theta) const {
    const estimation::WindowProblem& pb = *problem;
    Eigen::Matrix<T, 9, 1> xs;
    for (int j = 0; j < 9; ++j) {
      T th(theta[j]);
      if constexpr (!std::is_same_v<T, double>) th.v[j] = 1.0;
      xs[j] = T(pb.anchor[j]) + T(pb.scale[j]) * th;
    }
    Vec3T<T> p = xs.template segment<3>(0), v = xs.template segment<3>(3);
    const Vec3T<T> w = xs.template segment<3>(6);
    const int n = pb.count;
    double t = pb.frames[n - 1].t;
    auto store = [&](int row, const Vec3T<T>& e) {
      for (int i = 0; i < 3; ++i) {
        if constexpr (std::is_same_v<T, double>) {
          r[static_cast<std::size_t>(row + i)] = e[i];
        } else {
          r[static_cast<std::size_t>(row + i)] = e[i].a;
          for (int j = 0; j < 9; ++j) J[static_cast<std::size_t>(row + i + j * m)] = e[i].v[j];
        }
      }
    };
    for (int k = n - 1; k >= 0; --k) {
      const estimation::WindowFrame& f = pb.frames[k];
      const double dt = f.t - t;
      if (dt != 0.0) {
        const int steps = std::max(1, static_cast<int>(std::ceil(std::abs(dt) / pb.max_step - 1e-9)));
        Vec3T<T> p1, v1;
        if (!ball::integrate_dopri5_mesh<T>(*pb.model, p, v, w, ball::FlightSteps::equal(dt, steps), p1, v1))
          return false;
        p = p1;
        v = v1;
        t = f.t;
      }
      store(3 * k, f.whitening.cast<T>() * (p - f.world_p.cast<T>()));
    }
    store(3 * n, pb.prior_whitening.cast<T>() * (w - pb.prior_mean.cast<T>()));
    for (double ri : r)
      if (!std::isfinite(ri)) return false;
    return true;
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
  // Ceres' defaults otherwise (function_tolerance 1e-6, gradient 1e-10, parameter 1e-8);
  // both answers are compared with the converged fit below.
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
  CeresFit(const BallEstimator& e, const Data& d, int k, const ball::FlightModel<>& model, bool autodiff) {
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
    shared.problem = &problem;
    shared.autodiff = autodiff;
    shared.m = f.NumResiduals();
    shared.r.resize(static_cast<std::size_t>(shared.m));
    shared.J.resize(static_cast<std::size_t>(shared.m) * 9);
  }
  ceres::LossFunction* loss(const estimation::EstimatorOptions& o) const {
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
  std::vector<double> ours, diff_sd;
  int iterations = 0, updates = 0;
  // [0]: autodiff, [1]: our functor
  std::vector<double> ceres_full[2], ceres_solve[2], diff_ceres_sd[2];
  int ceres_iterations[2] = {0, 0};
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
    static const ceres::Solver::Options tight = [&] {
      ceres::Solver::Options c = ceres_options(o);
      c.function_tolerance = 1e-16;
      c.gradient_tolerance = 1e-16;
      c.parameter_tolerance = 1e-14;
      c.max_num_iterations = 100;
      return c;
    }();
    // the converged fit (tight tolerances, our functor), in the standard errors of ours
    CeresFit ref_fit(before, d, k, model, false);
    double ref[9] = {0};
    {
      ceres::Problem problem;
      ref_fit.build(problem, ref, o);
      ceres::Solver::Summary s2;
      ceres::Solve(tight, &problem, &s2);
    }
    const ball::BallVector xr =
        ref_fit.problem.anchor + ref_fit.problem.scale.cwiseProduct(Eigen::Map<const ball::BallVector>(ref));
    const ball::BallVector sd = e.estimate().covariance.diagonal().cwiseSqrt();
    diff_sd.push_back((e.estimate().state.vector() - xr).cwiseQuotient(sd).cwiseAbs().maxCoeff());
    for (int variant = 0; variant < 2; ++variant) {
      CeresFit fit(before, d, k, model, variant == 0);
      double theta[9];
      ceres::Solver::Summary summary;
      ceres_full[variant].push_back(min_time_us(
          [&] {
            std::fill(theta, theta + 9, 0.0);
            ceres::Problem problem;
            fit.build(problem, theta, o);
            ceres::Solve(copt, &problem, &summary);
          },
          15));
      ceres_iterations[variant] += static_cast<int>(summary.iterations.size()) - 1;
      double solve_best = 1e300;
      for (int rep = 0; rep < 15; ++rep) {
        std::fill(theta, theta + 9, 0.0);
        ceres::Problem problem;
        fit.build(problem, theta, o);
        const auto t0 = std::chrono::steady_clock::now();
        ceres::Solve(copt, &problem, &summary);
        solve_best =
            std::min(solve_best, std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
      }
      ceres_solve[variant].push_back(solve_best);
      const ball::BallVector xc = fit.problem.anchor + fit.problem.scale.cwiseProduct(Eigen::Map<const ball::BallVector>(theta));
      diff_ceres_sd[variant].push_back((xc - xr).cwiseQuotient(sd).cwiseAbs().maxCoeff());
    }
#endif
  }
  const double ours_us = median(ours), worst = *std::max_element(ours.begin(), ours.end());
  std::printf("estimator update, %d-frame window: median %.2f us, worst %.2f us over %d updates (%.2f LM iterations "
              "on average); 200 Hz budget 5000 us; distance to the converged fit %.2e standard errors at most\n",
              kWindow, ours_us, worst, updates, static_cast<double>(iterations) / updates,
              *std::max_element(diff_sd.begin(), diff_sd.end()));
  double ratio = 0.0;
#if JUGGLER_HAVE_CERES
  const char* names[2] = {"ceres, autodiff through the same flight", "ceres on our functor (solver only)"};
  for (int variant = 0; variant < 2; ++variant) {
    const double full = median(ceres_full[variant]), solve = median(ceres_solve[variant]);
    if (variant == 0) ratio = ours_us / full;
    std::printf("%s: median %.2f us with the problem's construction, %.2f us solve only (%.2f iterations on "
                "average), distance to the converged fit %.2e at most; ratio %.3f (%.3f to the solve alone)\n",
                names[variant], full, solve, static_cast<double>(ceres_iterations[variant]) / updates,
                *std::max_element(diff_ceres_sd[variant].begin(), diff_ceres_sd[variant].end()), ours_us / full,
                ours_us / solve);
  }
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
