// The cost of one interval choice (docs/timing.md) against the impact plan it wraps.
//
// The loop (juggling::TimedJuggler with the feasibility preview on the robot, as
// sim::make_loop assembles it) is driven along its own plans: after impact j the ball
// leaves with the planned post-impact state, and the loop plans impact j+1 from it, so
// every choice sees the contexts of a real run (paddles on their way back, the other
// paddle's next hit) without the simulator around it. Each drive is repeated; a choice's
// time is its IntervalDecision::time_us (the decision alone, steady clock), the minimum
// over the repetitions of the same impact (removes preemption noise, keeps the input's own
// cost); the median and the worst are over the impacts. plan_us is the impact solve the
// choice wraps (the loop's own solve at the schedule's interval, same inputs, minimum of
// the repetitions), median over the impacts.
//
// Scenarios: the case-study robot with the alternating pattern free in [0.3, 0.8] s
// (weighted joint speed + position margin, as Baxter's), case 3's tempo on the case-study
// robot (case3_auto.yaml), the shower pattern, and Baxter's alternating pattern free in
// [0.3, 0.8] s (baxter_alternating_free.yaml; skipped without the shared URDF).
// Google Benchmark times the first impact's plan, the loop's start (plan + choice) and one
// feasibility preview (two windows, 4 samples each) on each robot.
// Ends with
//   RESULT timing_bench choose_us=<median, case-study robot free> worst_us=<worst over all
//   case-study scenarios> plan_us=<median plan> ratio=<choose / plan> baxter_choose_us=...
//   baxter_worst_us=... evaluations=<median per choice> step_cpu_worst_us=<worst thread
//   CPU time of the loop's whole plan of an impact: solve + choice + segments>
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include <juggler/batting/impact_solver.h>
#include <juggler/juggling/timing.h>
#include <juggler/robot/feasibility.h>
#include <juggler/config/scenario.h>

#include "bench_support.h"

namespace {
const auto cpu_us = juggler::bench::thread_cpu_us;
using juggler::bench::median;
using namespace juggler;

sim::Scenario load(const std::string& relative) {
  sim::Scenario s = sim::load_scenario(std::string(JUGGLER_SOURCE_DIR) + "/examples/" + relative);
  s.output_dir.clear();
  return s;
}

/// The case-study robot's alternating pattern, every interval free in [0.3, 0.8] s.
sim::Scenario case_study_free() {
  sim::Scenario s = load("scenarios/patterns/alternating.yaml");
  juggling::Pattern p = *s.loop.schedule.pattern;
  for (juggling::Throw& t : p.throws) t = juggling::Throw::ranged(t.hand, 0.3, 0.8);
  s.loop.schedule.pattern = std::make_shared<const juggling::Pattern>(p);
  s.timing.options.mode = juggling::IntervalMode::kChosen;
  s.timing.options.choice.cost = juggling::IntervalCost::kWeighted;
  s.timing.options.choice.weight_speed = 1.0;
  s.timing.options.choice.weight_margin = 1.0;
  s.name = "case-study-free";
  return s;
}

bool have_robot(const sim::Scenario& s) {
  return !s.robot.parts.empty() && std::filesystem::exists(s.robot.parts[0].urdf_path);
}

std::unique_ptr<juggling::Loop> make(const sim::Scenario& s) { return sim::make_loop(s, sim::make_robot(s)); }

struct Inputs {
  ball::BallState state;
  double dt_in = 0.0, dt_out = 0.0;
  Vec3 target = Vec3::Zero();
};

struct Drive {
  std::vector<double> choose_us, plan_us, evaluations;  // per impact, min over repetitions
  std::vector<double> step_cpu_us;  // per impact: thread CPU time of the loop's whole plan of it (solve + choice + segments)
  int impacts = 0;
};

/// Drives the loop along its own plans for up to `impacts` impacts, `reps` times.
Drive drive(const sim::Scenario& s, int impacts, int reps) {
  Drive out;
  batting::ImpactSolver<> solver(ball::make_flight_model(s.planner.ball), s.planner.rebound.model(s.planner.ball),
                                 s.planner.ball, s.planner.impact);
  std::vector<Inputs> inputs;
  for (int r = 0; r < reps; ++r) {
    std::unique_ptr<juggling::Loop> loop = make(s);
    juggling::JugglerStatus st = loop->start(0.0, s.initial);
    double t_state = 0.0;
    ball::BallState state = s.initial;
    int j = 1;
    for (; j <= impacts && juggling::usable(st); ++j) {
      const juggling::ImpactRecord* rec = loop->record(j);
      if (!rec) break;
      if (r == 0) {
        inputs.push_back({state, rec->planned_time - t_state, 0.0, rec->target});
        out.choose_us.push_back(rec->timing.time_us);
        out.evaluations.push_back(rec->timing.evaluations);
      } else if (static_cast<std::size_t>(j - 1) < out.choose_us.size()) {
        out.choose_us[static_cast<std::size_t>(j - 1)] =
            std::min(out.choose_us[static_cast<std::size_t>(j - 1)], rec->timing.time_us);
      }
      if (r == 0) inputs.back().dt_out = s.loop.schedule.dt_out(j);
      // The ball leaves impact j as planned.
      const double t_imp = rec->planned_time;
      state = ball::BallState(rec->plan.p_imp, rec->plan.v_plus, rec->plan.w_plus);
      t_state = t_imp;
      const double c0 = cpu_us();
      st = loop->on_impact_state(j, t_imp, t_imp, state, t_imp).status;
      const double c = cpu_us() - c0;
      const std::size_t i = static_cast<std::size_t>(j - 1);
      if (r == 0) out.step_cpu_us.push_back(c);
      else if (i < out.step_cpu_us.size()) out.step_cpu_us[i] = std::min(out.step_cpu_us[i], c);
    }
    if (r == 0) out.impacts = j - 1;
  }
  // The plan each choice wraps: the loop's own solve at the schedule's interval.
  for (const Inputs& in : inputs) {
    double best = 1e300;
    for (int r = 0; r < reps; ++r) {
      batting::ImpactPlan plan;
      const auto t0 = std::chrono::steady_clock::now();
      solver.solve(in.state, in.dt_in, in.dt_out, in.target, plan);
      const auto t1 = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(plan.world_v_paddle);
      best = std::min(best, std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    out.plan_us.push_back(best);
  }
  return out;
}

double worst(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); }
int worst_at(const std::vector<double>& v) {  // the impact planned (entry i: after impact i + 1)
  return v.empty() ? 0 : 2 + static_cast<int>(std::max_element(v.begin(), v.end()) - v.begin());
}

void BM_PlanFirstImpact(benchmark::State& state) {
  const sim::Scenario s = case_study_free();
  batting::ImpactSolver<> solver(ball::make_flight_model(s.planner.ball), s.planner.rebound.model(s.planner.ball),
                                 s.planner.ball, s.planner.impact);
  batting::ImpactPlan plan;
  for (auto _ : state) {
    solver.solve(s.initial, s.loop.schedule.dt_in(1), 0.55, Vec3::Zero(), plan);
    benchmark::DoNotOptimize(plan.world_v_paddle);
  }
}
BENCHMARK(BM_PlanFirstImpact)->Unit(benchmark::kMicrosecond);

void BM_StartWithChoice(benchmark::State& state) {
  const sim::Scenario s = case_study_free();
  std::unique_ptr<juggling::Loop> loop = make(s);
  for (auto _ : state) benchmark::DoNotOptimize(loop->start(0.0, s.initial));
}
BENCHMARK(BM_StartWithChoice)->Unit(benchmark::kMicrosecond);

/// One preview check (two windows, the default 4 samples each) of a case-1-like hit: the
/// right paddle from rest to a hit 0.3 s later and back over 0.5 s, the left at rest.
void preview_bench(benchmark::State& state, const char* relative) {
  const sim::Scenario s = load(relative);
  if (!have_robot(s)) {
    state.SkipWithError("no URDF");
    return;
  }
  const auto robot = sim::make_robot(s);
  robot::FeasibilityPreview preview(robot, robot::JointLimits::of(*robot->model()));
  juggling::MinAccelPlanner planner;
  planner.options = s.planner.segment;
  std::array<planning::PaddleTrajectory, 2> traj;
  for (int k = 0; k < 2; ++k) planner.hold(traj[static_cast<std::size_t>(k)], 0.0, s.loop.rest[static_cast<std::size_t>(k)]);
  planning::MotionState hit = s.loop.rest[0];
  hit.position += Vec3(0.05, 0.0, 0.1);
  hit.linear_velocity = Vec3(0.3, 0.0, 0.8);
  planner.append(traj[0], hit, 0.3);
  planner.append(traj[0], s.loop.rest[0], 0.5);
  planner.append(traj[1], s.loop.rest[1], 0.8);
  preview.begin(0.0, traj[0], traj[1]);
  const juggling::MotionWindow windows[2] = {{0.0, 0.3}, {0.3, 0.8}};
  juggling::MotionFigures f;
  for (auto _ : state) {
    preview.check(traj[0], traj[1], windows, 2, f);
    benchmark::DoNotOptimize(f.joint_speed_ratio);
  }
}
BENCHMARK_CAPTURE(preview_bench, case_study, "scenarios/patterns/alternating.yaml")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(preview_bench, baxter, "scenarios/baxter_alternating_free.yaml")->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();

  const int reps = 5;
  const sim::Scenario free = case_study_free();
  const Drive a = drive(free, 100, reps);
  const Drive b = drive(load("scenarios/case3_auto.yaml"), 100, reps);
  const Drive c = drive(load("scenarios/patterns/shower.yaml"), 100, reps);
  std::printf("case-study robot, alternating free [0.3, 0.8]: %d impacts, choose median %.1f us worst %.1f us, "
              "plan median %.1f us, evaluations median %.0f; the loop's whole plan of an impact, thread CPU time: "
              "median %.1f us worst %.1f us (planning impact %d)\n",
              a.impacts, median(a.choose_us), worst(a.choose_us), median(a.plan_us), median(a.evaluations),
              median(a.step_cpu_us), worst(a.step_cpu_us), worst_at(a.step_cpu_us));
  std::printf("case-study robot, case 3 tempo: %d impacts, choose median %.1f us worst %.1f us\n", b.impacts,
              median(b.choose_us), worst(b.choose_us));
  std::printf("case-study robot, shower: %d impacts, choose median %.1f us worst %.1f us\n", c.impacts,
              median(c.choose_us), worst(c.choose_us));
  const double worst_us = std::max({worst(a.choose_us), worst(b.choose_us), worst(c.choose_us)});
  const double choose_us = median(a.choose_us), plan_us = median(a.plan_us);

  double bax_median = 0.0, bax_worst = 0.0, bax_evals = 0.0, bax_cpu_worst = 0.0;
  const sim::Scenario bax = load("scenarios/baxter_alternating_free.yaml");
  if (have_robot(bax)) {
    const Drive d = drive(bax, 100, reps);
    bax_median = median(d.choose_us);
    bax_worst = worst(d.choose_us);
    bax_evals = median(d.evaluations);
    std::printf("Baxter, alternating free [0.3, 0.8]: %d impacts, choose median %.1f us worst %.1f us, plan median "
                "%.1f us, evaluations median %.0f; the loop's whole plan of an impact, thread CPU time: median %.1f us "
                "worst %.1f us (planning impact %d)\n",
                d.impacts, bax_median, bax_worst, median(d.plan_us), bax_evals, median(d.step_cpu_us),
                worst(d.step_cpu_us), worst_at(d.step_cpu_us));
    bax_cpu_worst = worst(d.step_cpu_us);
  } else {
    std::printf("Baxter: %s missing, skipped\n", bax.robot.parts[0].urdf_path.c_str());
  }
  const double cpu_worst = std::max({worst(a.step_cpu_us), worst(b.step_cpu_us), worst(c.step_cpu_us)});
  std::printf("RESULT timing_bench choose_us=%.1f worst_us=%.1f plan_us=%.1f ratio=%.1f evaluations=%.0f "
              "step_cpu_worst_us=%.1f baxter_choose_us=%.1f baxter_worst_us=%.1f baxter_evaluations=%.0f "
              "baxter_step_cpu_worst_us=%.1f\n",
              choose_us, worst_us, plan_us, plan_us > 0.0 ? choose_us / plan_us : 0.0, median(a.evaluations),
              cpu_worst, bax_median, bax_worst, bax_evals, bax_cpu_worst);
  return 0;
}
