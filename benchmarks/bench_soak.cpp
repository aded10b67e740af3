// The per-impact cost of the whole closed loop against the flight's real duration
// (docs/soak.md): how much faster than real time the loop runs.
//
// The soak scenario with model mismatch and online identification
// (examples/scenarios/soak_mismatch_camera.yaml: alternating pattern, fixed targets, 0.5 s
// flights, the robot in the loop, the 200 Hz camera, the estimator and the identification
// of drag and rebound, docs/identification.md) is run for `kImpacts` impacts per benchmark iteration by the simulator, made
// once (robot loaded, rest pose solved) outside the timed region. The wall time of a run
// covers, per flight: the camera's frames and the estimator's updates, the identification's
// flight and impact fits, the re-plans
// (impact solve, interval check, segments), the CLIK at 1 kHz along the flight, and also
// the simulator's own work (the true flight integrated tick by tick with its contact
// events, the camera's synthetic frames): the fraction is an upper bound of the loop's.
// Peers in the same run, the same loop with parts swapped:
//   - no identification (examples/scenarios/soak_alternating_camera.yaml, the matched world);
//   and, on that scenario:
//   - state sensor (the exact post-impact state, no camera, no estimator, no re-plans);
//   - kinematic paddles (the paddles follow the references exactly: no CLIK);
//   - both (planning and the simulated world only).
// realtime_fraction = (wall time per impact) / (simulated time per impact), per variant;
// the RESULT line gives the full loop's and each peer's, and the shares they imply.
//
//   RESULT soak_bench realtime_fraction=<full loop> no_identification_fraction=.. state_sensor_fraction=.. kinematic_fraction=..
//          kinematic_state_fraction=.. wall_ms_per_impact=.. flight_s=..
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include <benchmark/benchmark.h>

#include <juggler/config/scenario.h>

namespace {
using namespace juggler;

constexpr int kImpacts = 30;

enum Variant : int { kFull = 0, kStateSensor = 1, kKinematic = 2, kKinematicState = 3, kNoIdentification = 4, kVariants = 5 };
const char* kNames[kVariants] = {"full", "state_sensor", "kinematic", "kinematic_state", "no_identification"};

struct Tally {
  double wall = 0.0, sim = 0.0;
  long impacts = 0;
  int failures = 0;
  double fraction() const { return sim > 0 ? wall / sim : -1.0; }
};
Tally g_tally[kVariants];

sim::Scenario scenario(int v) {
  sim::Scenario s = sim::load_scenario(
      sim::data_file(v == kFull ? "scenarios/soak_mismatch_camera.yaml" : "scenarios/soak_alternating_camera.yaml"));
  s.options.max_impacts = kImpacts;
  s.output_dir.clear();
  if (v == kStateSensor || v == kKinematicState) {
    s.camera_sensor = false;
    s.sensor = sim::StateSensorOptions();
    s.sensor.position_sigma = s.sensor.velocity_sigma = 0.0;
    s.sensor.latency = 0.0;
  }
  if (v == kKinematic || v == kKinematicState) s.mode = sim::PaddleMode::kKinematic;
  return s;
}

void BM_SoakLoop(benchmark::State& state) {
  const int v = static_cast<int>(state.range(0));
  const sim::Scenario s = scenario(v);
  sim::Simulator simulator = sim::make_simulator(s);
  Tally& t = g_tally[v];
  for (auto _ : state) {
    const auto w0 = std::chrono::steady_clock::now();
    const sim::SimResult r = simulator.run(s.initial);
    t.wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    t.sim += r.sim_time;
    t.impacts += r.impact_count;
    if (r.impact_count != kImpacts || r.drops != 0) ++t.failures;
    benchmark::DoNotOptimize(r.max_error);
  }
  state.SetItemsProcessed(static_cast<long>(state.iterations()) * kImpacts);
  state.SetLabel(kNames[v]);
}
BENCHMARK(BM_SoakLoop)->Arg(kFull)->Arg(kNoIdentification)->Arg(kStateSensor)->Arg(kKinematic)->Arg(kKinematicState)
    ->Iterations(3)->Unit(benchmark::kMillisecond);
}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  try {
    benchmark::RunSpecifiedBenchmarks();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_soak: %s\n", e.what());
    return 2;
  }
  benchmark::Shutdown();
  const Tally& f = g_tally[kFull];
  if (f.impacts == 0) return 0;  // filtered out
  int failures = 0;
  for (const Tally& t : g_tally) failures += t.failures;
  std::printf(
      "RESULT soak_bench realtime_fraction=%.4f no_identification_fraction=%.4f state_sensor_fraction=%.4f "
      "kinematic_fraction=%.4f "
      "kinematic_state_fraction=%.4f wall_ms_per_impact=%.2f flight_s=%.3f impacts_per_run=%d failed_runs=%d\n",
      f.fraction(), g_tally[kNoIdentification].fraction(), g_tally[kStateSensor].fraction(), g_tally[kKinematic].fraction(),
      g_tally[kKinematicState].fraction(), 1e3 * f.wall / static_cast<double>(f.impacts),
      f.sim / static_cast<double>(f.impacts), kImpacts, failures);
  return 0;
}
