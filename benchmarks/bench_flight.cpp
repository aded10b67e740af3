// One 0.5 s flight from the case-1 start (p = (0.25, 0, 0.4), v = (1.65, -0.2, 0.05),
// w = 0, docs/model.md default ball) at rtol = atol = 1e-10: ours (integrate_dopri5) against
// Boost.Odeint's controlled runge_kutta_dopri5 at the same tolerances, in the same run.
// Ours runs with its defaults (RMS error norm as in Hairer's DOPRI5, I controller); a
// second variant uses odeint's own max-norm error definition, reported on a separate
// line. Same starting step (ours, Hairer's heuristic, handed to odeint, which has none).
// Every endpoint is compared with a 1e-14 reference and with the others. The benchmarks
// are interleaved at random (15 repetitions each) so machine load hits all alike; times
// are CPU-time medians.
// Ends with
//   RESULT flight ours_us=<median> odeint_us=<median> ratio=<ours/odeint>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include <benchmark/benchmark.h>

#include <juggler/ball/ball.h>

#if JUGGLER_HAVE_BOOST
#include <boost/numeric/odeint.hpp>
#endif

namespace {
using namespace juggler;
using namespace juggler::ball;

constexpr double kTol = 1e-10;
constexpr double kDuration = 0.5;

const FlightModel<>& model() {
  static const FlightModel<> m = make_flight_model(BallParams());
  return m;
}
BallState start() { return BallState(Vec3(0.25, 0.0, 0.4), Vec3(1.65, -0.2, 0.05)); }
Dopri5Options ours_options(ErrorNorm norm = ErrorNorm::kRms) {
  Dopri5Options o;
  o.rtol = kTol;
  o.atol = kTol;
  o.norm = norm;
  return o;
}

FlightResult run_ours(ErrorNorm norm = ErrorNorm::kRms) {
  return integrate_dopri5(model(), start(), 0.0, kDuration, ours_options(norm));
}

#if JUGGLER_HAVE_BOOST
using State6 = std::array<double, 6>;
struct OdeintSystem {
  double kd, kl, g;
  void operator()(const State6& x, State6& dx, double) const {
    const double vx = x[3], vy = x[4], vz = x[5];
    const double speed = std::sqrt(vx * vx + vy * vy + vz * vz);
    dx[0] = vx;
    dx[1] = vy;
    dx[2] = vz;
    dx[3] = -kd * speed * vx;  // w = 0: no Magnus term
    dx[4] = -kd * speed * vy;
    dx[5] = -g - kd * speed * vz;
    (void)kl;
  }
};
double odeint_dt0() {
  // our automatic starting step, handed to odeint (which has no heuristic of its own)
  const Dopri5Options o = ours_options(ErrorNorm::kMax);
  const detail::PlainSystem<FlightModel<>> f{model(), Vec3::Zero()};
  detail::VecN<6> y, f0;
  y << start().p, start().v;
  f(y, f0);
  return detail::initial_step<detail::PlainSystem<FlightModel<>>, 6>(f, y, f0, kDuration, 1.0, o);
}
State6 run_odeint(double dt0, std::size_t* steps = nullptr) {
  namespace odeint = boost::numeric::odeint;
  State6 x = {0.25, 0.0, 0.4, 1.65, -0.2, 0.05};
  const OdeintSystem sys{model().coefficients.drag, model().coefficients.lift, model().gravity};
  auto stepper = odeint::make_controlled(kTol, kTol, odeint::runge_kutta_dopri5<State6>());
  const std::size_t n = odeint::integrate_adaptive(stepper, sys, x, 0.0, kDuration, dt0);
  if (steps) *steps = n;
  return x;
}
#endif

void BM_FlightOurs(benchmark::State& st) {
  for (auto _ : st) {
    FlightResult r = run_ours();
    benchmark::DoNotOptimize(r);
  }
}
double max_of(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }
BENCHMARK(BM_FlightOurs)->Repetitions(15)->ReportAggregatesOnly(true)->ComputeStatistics("max", max_of)->Unit(benchmark::kMicrosecond);

void BM_FlightOursMaxNorm(benchmark::State& st) {
  for (auto _ : st) {
    FlightResult r = run_ours(ErrorNorm::kMax);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_FlightOursMaxNorm)->Repetitions(15)->ReportAggregatesOnly(true)->ComputeStatistics("max", max_of)->Unit(benchmark::kMicrosecond);

#if JUGGLER_HAVE_BOOST
void BM_FlightOdeint(benchmark::State& st) {
  const double dt0 = odeint_dt0();
  for (auto _ : st) {
    State6 x = run_odeint(dt0);
    benchmark::DoNotOptimize(x);
  }
}
BENCHMARK(BM_FlightOdeint)->Repetitions(15)->ReportAggregatesOnly(true)->ComputeStatistics("max", max_of)->Unit(benchmark::kMicrosecond);
#endif

// Collects the median and the worst repetition of each benchmark for the RESULT line.
class Collector : public benchmark::ConsoleReporter {
 public:
  double ours_median = NAN, ours_max = NAN, odeint_median = NAN, odeint_max = NAN;
  double maxnorm_median = NAN, maxnorm_max = NAN;
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Aggregate) continue;
      const double us = r.GetAdjustedCPUTime();  // CPU time, us: robust to a loaded machine
      const std::string name = r.benchmark_name();
      const bool maxnorm = name.find("OursMaxNorm") != std::string::npos;
      const bool ours = !maxnorm && name.find("Ours") != std::string::npos;
      double& median = maxnorm ? maxnorm_median : ours ? ours_median : odeint_median;
      double& worst = maxnorm ? maxnorm_max : ours ? ours_max : odeint_max;
      if (r.aggregate_name == "median") median = us;
      if (r.aggregate_name == "max") worst = us;
    }
    ConsoleReporter::ReportRuns(runs);
  }
};
}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  static char interleave[] = "--benchmark_enable_random_interleaving=true";
  args.insert(args.begin() + 1, interleave);
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  Collector reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  // accuracy against a tight reference: ours at rtol = atol = 1e-14
  Dopri5Options tight;
  tight.rtol = tight.atol = 1e-14;
  const FlightResult ref = integrate_dopri5(model(), start(), 0.0, kDuration, tight);
  const FlightResult mine = run_ours(), mine_max = run_ours(ErrorNorm::kMax);
  std::printf("ours (rms norm):    status=%s steps=%d rejected=%d evaluations=%d |x - ref|=%.3e\n",
              to_string(mine.status), mine.steps, mine.rejected, mine.evaluations,
              (mine.state.vector() - ref.state.vector()).norm());
  std::printf("ours (max norm):    status=%s steps=%d rejected=%d evaluations=%d |x - ref|=%.3e\n",
              to_string(mine_max.status), mine_max.steps, mine_max.rejected, mine_max.evaluations,
              (mine_max.state.vector() - ref.state.vector()).norm());
  double ratio = NAN;
  const double ours_us = reporter.ours_median;
  double odeint_us = NAN;
#if JUGGLER_HAVE_BOOST
  std::size_t odeint_steps = 0;
  const State6 xo = run_odeint(odeint_dt0(), &odeint_steps);
  BallState so(Vec3(xo[0], xo[1], xo[2]), Vec3(xo[3], xo[4], xo[5]));
  std::printf("odeint (max norm):  steps=%zu |x - ref|=%.3e  |ours - odeint|=%.3e\n", odeint_steps,
              (so.vector() - ref.state.vector()).norm(),
              (so.vector() - mine.state.vector()).norm());
  odeint_us = reporter.odeint_median;
  ratio = ours_us / odeint_us;
#endif
  std::printf("worst repetition: ours_us=%.3f ours_maxnorm_us=%.3f odeint_us=%.3f\n",
              reporter.ours_max, reporter.maxnorm_max, reporter.odeint_max);
  std::printf("same error norm as odeint: ours_maxnorm_us=%.3f ratio=%.3f\n",
              reporter.maxnorm_median, reporter.maxnorm_median / odeint_us);
  std::printf("RESULT flight ours_us=%.3f odeint_us=%.3f ratio=%.3f\n", ours_us, odeint_us, ratio);
  return 0;
}
