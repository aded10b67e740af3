// The executive's cost (docs/runtime.md): what tick() and a planning service() take, over
// whole runs of case 1 on the robot with the camera (the simulator drives the executive
// as a robot driver would), against the bare CLIK step measured in the same run.
//
//   RESULT runtime_bench ticks=... tick_p50_us=... tick_p99_us=... tick_worst_us=...
//          service_p99_us=... service_worst_us=... clik_step_us=... tick_per_clik=...
//
// tick() is one or two CLIK steps (cubic: the node velocity) and four trajectory samples;
// a planning service() call is the impact solve, the segments and the publication.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include <juggler/config/scenario.h>
#include <juggler/robot/clik.h>

using namespace juggler;

namespace {
runtime::CallTiming g_timing;
double g_clik_us = 0.0;

void BM_ExecutiveInTheLoop(benchmark::State& state) {
  sim::Scenario s = sim::load_scenario(std::string(JUGGLER_SOURCE_DIR) + "/examples/scenarios/case1_camera.yaml");
  sim::set_impacts(s, 30);
  for (auto _ : state) {
    sim::Simulator simulator = sim::make_simulator(s);
    simulator.executive().set_timing(true);
    const sim::SimResult r = simulator.run(s.initial);
    if (r.status != sim::SimStatus::kOk) state.SkipWithError(r.message.c_str());
    const runtime::CallTiming t = simulator.executive().timing();
    g_timing.ticks += t.ticks;
    g_timing.services += t.services;
    g_timing.tick_p50_us = std::max(g_timing.tick_p50_us, t.tick_p50_us);
    g_timing.tick_p99_us = std::max(g_timing.tick_p99_us, t.tick_p99_us);
    g_timing.tick_worst_us = std::max(g_timing.tick_worst_us, t.tick_worst_us);
    g_timing.service_p99_us = std::max(g_timing.service_p99_us, t.service_p99_us);
    g_timing.service_worst_us = std::max(g_timing.service_worst_us, t.service_worst_us);
  }
}
BENCHMARK(BM_ExecutiveInTheLoop)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_ClikStep(benchmark::State& state) {
  // The peer: one CLIK step of the same robot at its rest pose with a small offset target.
  sim::Scenario s = sim::load_scenario(std::string(JUGGLER_SOURCE_DIR) + "/examples/scenarios/case1.yaml");
  auto robot = sim::make_robot(s);
  auto clik = robot->make_clik();
  robot::VecX q = robot->rest_configuration(), next = q;
  std::array<robot::PoseTarget, 2> targets;
  for (int k = 0; k < 2; ++k) {
    targets[static_cast<std::size_t>(k)].world_p = s.loop.rest[static_cast<std::size_t>(k)].position + Vec3(0.01, 0, 0.01);
    targets[static_cast<std::size_t>(k)].world_q = Quat(s.loop.rest[static_cast<std::size_t>(k)].rotation);
    targets[static_cast<std::size_t>(k)].world_v = Vec3(0.5, 0.0, 0.5);
  }
  robot::GazeTarget gaze;
  gaze.active = clik->gaze_frame() >= 0;
  gaze.world_p = Vec3(0.3, 0.0, 0.5);
  long n = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    const robot::ClikResult r = clik->step(q, targets, gaze, next);
    benchmark::DoNotOptimize(r);
    q.swap(next);
    if (++n % 50 == 0) q = robot->rest_configuration();
  }
  g_clik_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() /
              static_cast<double>(state.iterations());
}
BENCHMARK(BM_ClikStep);
}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::printf(
      "RESULT runtime_bench ticks=%ld tick_p50_us=%.0f tick_p99_us=%.0f tick_worst_us=%.1f service_p99_us=%.0f "
      "service_worst_us=%.1f clik_step_us=%.3f tick_per_clik=%.2f\n",
      g_timing.ticks, g_timing.tick_p50_us, g_timing.tick_p99_us, g_timing.tick_worst_us, g_timing.service_p99_us,
      g_timing.service_worst_us, g_clik_us, g_clik_us > 0 ? g_timing.tick_p50_us / g_clik_us : 0.0);
  return 0;
}
