// The NIST StRD problems of data/nist (both start points, 42 solves) through
//   ours:        juggler::nls::LevenbergMarquardt, default options, autodiff Jacobian;
//   ours_plain:  the same with the plain-Eigen column kernels (nls/detail/column_kernels.h,
//                PlainKernels: no Eigen::internal; what JUGGLER_NLS_PLAIN_KERNELS builds);
//   eigen:       Eigen's unsupported LevenbergMarquardt (the MINPACK lmder port), default
//                parameters, exact Jacobian (from the same templated model through juggler
//                Jets). It stops early: ~27/42 at LRE >= 6;
//   eigen_tight: the same with xtol = ftol = 1e-15, gtol = 0, maxfev = 4000: tight enough
//                to reach the certified values (41/42 at LRE >= 6, like ours);
//   ceres:       ceres::Solve, LEVENBERG_MARQUARDT + DENSE_QR, autodiff, tolerances 1e-18
//                as in Ceres' own NIST driver (when Ceres is found).
// Each solve is a Google Benchmark. The time of a solve is the thread's CPU time (the
// machine is shared: wall time would count other processes' slices), the mean over the
// benchmark's iterations, and the fastest of three passes over the whole suite (every
// solver alike: noise from other processes only adds time). The program ends with
//   RESULT nist solved6=<n>/42 median_us=<ours> ratio_eigen=<ours/eigen_tight> ratio_ceres=<ours/ceres>
// where medians are over the 42 per-solve times and solved6 counts LRE >= 6 (min over
// the parameters); ratio_eigen compares with eigen_tight, the peer at equal accuracy
// (the ratio against Eigen's defaults is printed beside it). Worst-case times and every
// peer's accuracy are printed too, and the plain kernels on a line of their own:
//   RESULT nist_plain solved6=<n>/42 median_us=<ours_plain> ratio_default=<ours_plain/ours>
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <map>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include <unsupported/Eigen/NonLinearOptimization>

#include "../tests/nist_problems.h"
#include "juggler/nls/levenberg_marquardt.h"

#ifdef JUGGLER_HAVE_CERES
#include <ceres/ceres.h>
#endif

#include "bench_support.h"

namespace {
using juggler::bench::thread_cpu_us;
using juggler::bench::median;

using juggler::nist::Problem;

struct Record {
  double us = 0;   // mean time per solve
  double lre = 0;  // min LRE over the parameters
};
// solver -> "name/start" -> record
std::map<std::string, std::map<std::string, Record>> g_records;

std::vector<Problem>& problems() {
  static std::vector<Problem> p = juggler::nist::load_all(std::string(JUGGLER_DATA_DIR) + "/nist");
  return p;
}

constexpr int kRounds = 3;         // passes over the whole suite
constexpr double kMinTime = 0.15;  // s of benchmark time per solve and pass

template <typename Solve>
void run(benchmark::State& state, const std::string& solver, const Problem& p, int start, Solve&& solve) {
  std::vector<double> x;
  long n_solves = 0;
  const double t0 = thread_cpu_us();
  for (auto _ : state) {
    x = p.start(start);
    solve(x);
    benchmark::DoNotOptimize(x.data());
    ++n_solves;
  }
  const double us = (thread_cpu_us() - t0) / static_cast<double>(std::max(1L, n_solves));
  const double lre = juggler::nist::min_lre(x, p.certified);
  // The fastest of the rounds (see main): noise on a shared machine only ever adds time.
  Record& rec = g_records[solver][p.name + "/" + std::to_string(start)];
  if (rec.us == 0 || us < rec.us) rec.us = us;
  rec.lre = lre;
  state.counters["LRE"] = lre;
}

// ---- ours -----------------------------------------------------------------------------
template <typename Model, typename Kernels = juggler::nls::detail::DefaultKernels>
void bench_ours(benchmark::State& state, const Problem* p, int start) {
  using F = juggler::nist::Residual<Model>;
  using Solver = juggler::nls::LevenbergMarquardt<F, Kernels>;
  F f{p};
  Solver solver;  // one workspace reused by every solve
  typename Solver::ParameterVector xv;
  const bool plain = std::is_same_v<Kernels, juggler::nls::detail::PlainKernels> &&
                     !std::is_same_v<juggler::nls::detail::DefaultKernels, juggler::nls::detail::PlainKernels>;
  run(state, plain ? "ours_plain" : "ours", *p, start, [&](std::vector<double>& x) {
    for (int j = 0; j < p->n; ++j) xv[j] = x[static_cast<size_t>(j)];
    solver.solve(f, xv);
    for (int j = 0; j < p->n; ++j) x[static_cast<size_t>(j)] = xv[j];
  });
}

// ---- Eigen (MINPACK) ------------------------------------------------------------------------
template <typename Model>
struct EigenFunctor {
  using Scalar = double;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
  using Jet = juggler::Jet<double, Model::kN>;
  const Problem* p;
  int inputs() const { return p->n; }
  int values() const { return p->m; }
  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& fvec) const {
    juggler::nist::Residual<Model>{p}(x.data(), fvec.data());
    return 0;
  }
  int df(const Eigen::VectorXd& x, Eigen::MatrixXd& fjac) const {
    Jet b[Model::kN];
    for (int j = 0; j < Model::kN; ++j) b[j] = Jet(x[j], j);
    const double* y = p->y.data();
    for (int i = 0; i < p->m; ++i) {
      const Jet r = Model::f(b, p->x1[static_cast<size_t>(i)], p->x2[static_cast<size_t>(i)]) - y[i];
      for (int j = 0; j < Model::kN; ++j) fjac(i, j) = r.v[j];
    }
    return 0;
  }
};

template <typename Model, bool kTight>
void bench_eigen(benchmark::State& state, const Problem* p, int start) {
  EigenFunctor<Model> f{p};
  Eigen::VectorXd xv(p->n);
  run(state, kTight ? "eigen_tight" : "eigen", *p, start, [&](std::vector<double>& x) {
    for (int j = 0; j < p->n; ++j) xv[j] = x[static_cast<size_t>(j)];
    Eigen::LevenbergMarquardt<EigenFunctor<Model>> lm(f);
    if (kTight) {
      lm.parameters.xtol = 1e-15;
      lm.parameters.ftol = 1e-15;
      lm.parameters.gtol = 0.0;
      lm.parameters.maxfev = 4000;
    }
    lm.minimize(xv);
    for (int j = 0; j < p->n; ++j) x[static_cast<size_t>(j)] = xv[j];
  });
}

#ifdef JUGGLER_HAVE_CERES
// ---- Ceres ------------------------------------------------------------------------------------
template <typename Model>
void bench_ceres(benchmark::State& state, const Problem* p, int start) {
  using F = juggler::nist::Residual<Model>;
  ceres::Solver::Options options;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 1000;
  // Ceres' own NIST driver (examples/nist.cc) tightens every tolerance so that the solve
  // reaches the certified digits; its defaults stop near LRE 4-6.
  options.function_tolerance = 1e-18;
  options.gradient_tolerance = 1e-18;
  options.parameter_tolerance = 1e-18;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  run(state, "ceres", *p, start, [&](std::vector<double>& x) {
    ceres::Problem problem;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<F, ceres::DYNAMIC, Model::kN>(new F{p}, p->m),
                             nullptr, x.data());
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
  });
}
#endif

struct Stats {
  int solved6 = 0;
  double median_us = 0, worst_us = 0;
  std::string worst;
};
Stats stats(const std::string& solver) {
  Stats s;
  std::vector<double> t;
  for (const auto& [key, r] : g_records[solver]) {
    t.push_back(r.us);
    s.solved6 += r.lre >= 6.0;
    if (r.us > s.worst_us) { s.worst_us = r.us; s.worst = key; }
  }
  s.median_us = median(t);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  // kRounds passes over all solves (each pass has every solver's solve of a problem back
  // to back); each solve keeps its fastest pass.
  for (int round = 1; round <= kRounds; ++round)
  for (const Problem& p : problems()) {
    for (int start = 1; start <= 2; ++start) {
      const std::string tag = p.name + "/start" + std::to_string(start) + "/pass" + std::to_string(round);
      juggler::nist::visit_model(p.name, [&](auto t) {
        using Model = typename decltype(t)::type;
        benchmark::RegisterBenchmark(("ours/" + tag).c_str(), bench_ours<Model>, &p, start)->Unit(benchmark::kMicrosecond)->MinTime(kMinTime);
#if !JUGGLER_NLS_PLAIN_KERNELS
        benchmark::RegisterBenchmark(("ours_plain/" + tag).c_str(), bench_ours<Model, juggler::nls::detail::PlainKernels>, &p, start)->Unit(benchmark::kMicrosecond)->MinTime(kMinTime);
#endif
        benchmark::RegisterBenchmark(("eigen/" + tag).c_str(), bench_eigen<Model, false>, &p, start)->Unit(benchmark::kMicrosecond)->MinTime(kMinTime);
        benchmark::RegisterBenchmark(("eigen_tight/" + tag).c_str(), bench_eigen<Model, true>, &p, start)->Unit(benchmark::kMicrosecond)->MinTime(kMinTime);
#ifdef JUGGLER_HAVE_CERES
        benchmark::RegisterBenchmark(("ceres/" + tag).c_str(), bench_ceres<Model>, &p, start)->Unit(benchmark::kMicrosecond)->MinTime(kMinTime);
#endif
      });
    }
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();

  const Stats ours = stats("ours"), eigen = stats("eigen"), tight = stats("eigen_tight");
  auto line = [](const char* name, const Stats& st, size_t count) {
    std::printf("%-12s solved6 %d/%zu  median %.1f us  worst %.1f us (%s)\n", name, st.solved6, count, st.median_us,
                st.worst_us, st.worst.c_str());
  };
  line("ours", ours, g_records["ours"].size());
  line("eigen", eigen, g_records["eigen"].size());
  line("eigen_tight", tight, g_records["eigen_tight"].size());
  double ratio_ceres = 0;
#ifdef JUGGLER_HAVE_CERES
  const Stats ceres_s = stats("ceres");
  line("ceres", ceres_s, g_records["ceres"].size());
  ratio_ceres = ceres_s.median_us > 0 ? ours.median_us / ceres_s.median_us : 0;
#endif
  // Per-solve ratios (ours / peer), median over the problems every solver ran.
  auto per_solve = [](const std::string& peer) {
    std::vector<double> re;
    for (const auto& [key, r] : g_records["ours"])
      if (g_records[peer].count(key)) re.push_back(r.us / g_records[peer][key].us);
    return median(re);
  };
  std::printf("ratio of medians ours/eigen (defaults, fewer solved): %.2f\n",
              eigen.median_us > 0 ? ours.median_us / eigen.median_us : 0.0);
  std::printf("per-solve ratio medians: ours/eigen_tight %.2f  ours/eigen %.2f\n", per_solve("eigen_tight"),
              per_solve("eigen"));
  std::printf("RESULT nist solved6=%d/%zu median_us=%.1f ratio_eigen=%.2f ratio_ceres=%.2f\n", ours.solved6,
              g_records["ours"].size(), ours.median_us, tight.median_us > 0 ? ours.median_us / tight.median_us : 0.0,
              ratio_ceres);
#if !JUGGLER_NLS_PLAIN_KERNELS
  // The plain-Eigen kernels: the same solves, their own medians (and per-solve ratios).
  const Stats plain = stats("ours_plain");
  line("ours_plain", plain, g_records["ours_plain"].size());
  std::vector<double> per;
  for (const auto& [key, r] : g_records["ours_plain"])
    if (g_records["ours"].count(key)) per.push_back(r.us / g_records["ours"][key].us);
  std::printf("RESULT nist_plain solved6=%d/%zu median_us=%.1f ratio_default=%.2f per_solve_ratio=%.2f ratio_eigen=%.2f "
              "ratio_ceres=%.2f\n",
              plain.solved6, g_records["ours_plain"].size(), plain.median_us,
              ours.median_us > 0 ? plain.median_us / ours.median_us : 0.0, median(per),
              tight.median_us > 0 ? plain.median_us / tight.median_us : 0.0,
              ratio_ceres > 0 ? plain.median_us / stats("ceres").median_us : 0.0);
#else
  std::printf("RESULT nist_plain: this build's default kernels are the plain ones (JUGGLER_NLS_PLAIN_KERNELS)\n");
#endif
  return 0;
}
