// Model mismatch and online identification (docs/identification.md).
//
//   mismatch_study [--impacts N] [--kinematic]
//
// Three runs of the soak's pattern (alternating, fixed targets, the robot in the loop, the
// camera and the estimator), N impacts (default 1000):
//   matched      examples/scenarios/soak_alternating_camera.yaml: the world is the planner's model;
//   identify=0   examples/scenarios/soak_mismatch_camera.yaml with the identification off:
//                the true drag is 20 % above the planner's, the true restitution 10 % below;
//   identify=1   the same with the identification on (the planner's model updated within
//                the safeguards).
// Each prints its errors per window of 100 impacts (and, identifying, the estimates of k_d,
// e, k_l, k_p with their sd every 100 impacts), and
//   RESULT mismatch identify=<0|1> impacts=.. drops=.. p95_error_mm=<impacts 200..N>
//          p95_ratio=<that / the matched run's> kd_error_pct=.. e_error_pct=..
//          kd_model_error_pct=.. e_model_error_pct=.. lift=<identified|held>
//          tangential=<identified|held> mean_error_mm=.. max_error_mm=.. status=.. wall_s=..
// (kd_error_pct: the identified k_d against the world's, in %; *_model_*: the planner's
// model at the end; p95 over impacts 200..N exactly, from the errors a recorder kept).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include <juggler/sim/recorder.h>
#include <juggler/config/scenario.h>

#include "support/support.h"

namespace {
using namespace juggler;

/// Keeps the errors of impacts from `first` on, prints the identification every 100 impacts.
class Probe final : public sim::Recorder {
 public:
  Probe(int first, int last) : first_(first) { errors.reserve(static_cast<std::size_t>(std::max(0, last - first + 1))); }
  std::vector<double> errors;
  void row(const sim::TraceRow&) override {}
  void impact(const sim::ImpactOutcome& o) override {
    if (o.index >= first_ && errors.size() < errors.capacity()) errors.push_back(o.error);
    if (o.identifying && o.index % 100 == 0) {
      const estimation::ModelEstimate& e = o.identification;
      std::printf("  impact %5d: k_d %.5f (sd %.5f, %s)  e %.4f (sd %.4f, %s)  k_l %s  k_p %.3e (%s)  "
                  "model k_d %.5f e %.4f  error %.3f mm\n",
                  o.index, e.drag.value, e.drag.sd, e.drag.identified ? "identified" : "held", e.restitution.value,
                  e.restitution.sd, e.restitution.identified ? "identified" : "held",
                  e.lift.identified ? "identified" : "held", e.tangential.value,
                  e.tangential.identified ? "identified" : "held", e.model_kd, e.model_e, 1e3 * o.error);
    }
  }
  /// The exact 95th percentile (type 7, as the error windows: sim::ErrorWindows).
  double p95() const {
    if (errors.empty()) return std::nan("");
    std::vector<double> x = errors;
    std::sort(x.begin(), x.end());
    return sim::ErrorWindows::sorted_quantile(x.data(), x.size(), 0.95);
  }

 private:
  int first_;
};

struct Run {
  sim::SimResult result;
  double p95 = 0.0;
};

Run run(sim::Scenario s, int impacts, bool kinematic, const char* label) {
  sim::set_impacts(s, impacts);
  if (kinematic) s.mode = sim::PaddleMode::kKinematic;
  s.output_dir.clear();
  sim::Simulator simulator = sim::make_simulator(s);
  Probe probe(std::min(200, impacts), impacts);
  std::printf("%s: %s, %d impacts, %s paddles, identification %s\n", label, s.name.c_str(), impacts,
              kinematic ? "kinematic" : "robot", s.camera.identification.enabled ? "on" : "off");
  Run out;
  out.result = simulator.run(s.initial, &probe, s.name);
  const sim::ErrorWindows& w = out.result.error_windows;
  std::printf("  %s\n", out.result.message.c_str());
  for (std::size_t i = 0; i < w.windows(); ++i) {
    const sim::ErrorWindow& x = w.window(i);
    std::printf("  impacts %5ld-%-5ld  p50 %8.3f  p95 %8.3f  max %8.3f mm\n", x.first, x.first + x.count - 1,
                1e3 * x.p50, 1e3 * x.p95, 1e3 * x.max);
  }
  out.p95 = probe.p95();
  std::fflush(stdout);
  return out;
}

void usage() { std::fprintf(stderr, "usage: mismatch_study [--impacts N >= 200] [--kinematic]\n"); }
}  // namespace

namespace {
const char* const kHelp =
    "usage: mismatch_study [--impacts N] [--kinematic]\n"
    "Model mismatch and online identification (docs/identification.md): the soak's pattern\n"
    "matched, mismatched with the identification off, and with it on.\n"
    "\n"
    "  --impacts N              impacts per run (default 1000, at least 200)\n"
    "  --kinematic              paddles follow the plan exactly (no robot)\n"
    "  -h, --help               this text\n"
    "\n"
    "outputs: stdout only: errors and estimates per window of 100 impacts, then RESULT\n"
    "mismatch_matched and two RESULT mismatch lines (no files).\n";
}  // namespace

int main(int argc, char** argv) {
  if (juggler::examples::help_requested(argc, argv)) return juggler::examples::print_help(kHelp);
  int impacts = 1000;
  bool kinematic = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--impacts") && i + 1 < argc) {
      char* end = nullptr;
      const long v = std::strtol(argv[++i], &end, 10);
      if (!end || *end || v < 200 || v > 1000000) return usage(), 2;
      impacts = static_cast<int>(v);
    } else if (!std::strcmp(argv[i], "--kinematic")) {
      kinematic = true;
    } else {
      return usage(), 2;
    }
  }
  try {
    const sim::Scenario matched = sim::load_scenario(sim::data_file("scenarios/soak_alternating_camera.yaml"));
    const sim::Scenario mismatch = sim::load_scenario(sim::data_file("scenarios/soak_mismatch_camera.yaml"));
    const double kd_true = mismatch.world.ball.kd();
    const double e_true = mismatch.world.rebound[0].restitution;
    if (mismatch.world.rebound[1].restitution != e_true) {
      std::fprintf(stderr, "mismatch_study: the two paddles' true restitutions differ\n");
      return 2;
    }
    const Run m = run(matched, impacts, kinematic, "matched");
    std::printf("RESULT mismatch_matched impacts=%d drops=%d p95_error_mm=%.3f mean_error_mm=%.3f max_error_mm=%.3f "
                "status=%s wall_s=%.1f\n",
                m.result.impact_count, m.result.drops, 1e3 * m.p95, 1e3 * m.result.mean_error,
                1e3 * m.result.max_error, sim::to_string(m.result.status), m.result.wall_time);
    int code = 0;
    for (int identify = 0; identify <= 1; ++identify) {
      sim::Scenario s = mismatch;
      s.camera.identification.enabled = identify == 1;
      const Run r = run(s, impacts, kinematic, identify ? "identify=1" : "identify=0");
      const estimation::ModelEstimate& e = r.result.identification;
      const bool id = r.result.identifying;
      const double kd_err = id ? 100.0 * (e.drag.value / kd_true - 1.0) : std::nan("");
      const double e_err = id ? 100.0 * (e.restitution.value / e_true - 1.0) : std::nan("");
      const double kd_model = id ? 100.0 * (e.model_kd / kd_true - 1.0) : 100.0 * (mismatch.planner.ball.kd() / kd_true - 1.0);
      const double e_model =
          id ? 100.0 * (e.model_e / e_true - 1.0) : 100.0 * (mismatch.planner.rebound.restitution / e_true - 1.0);
      std::printf(
          "RESULT mismatch identify=%d impacts=%d drops=%d p95_error_mm=%.3f p95_ratio=%.3f kd_error_pct=%.2f "
          "e_error_pct=%.2f kd_model_error_pct=%.2f e_model_error_pct=%.2f lift=%s tangential=%s model_updates=%d "
          "mean_error_mm=%.3f max_error_mm=%.3f status=%s wall_s=%.1f\n",
          identify, r.result.impact_count, r.result.drops, 1e3 * r.p95, r.p95 / m.p95, kd_err, e_err, kd_model, e_model,
          id ? (e.lift.identified ? "identified" : "held") : "-",
          id ? (e.tangential.identified ? "identified" : "held") : "-", r.result.model_updates,
          1e3 * r.result.mean_error, 1e3 * r.result.max_error, sim::to_string(r.result.status), r.result.wall_time);
      std::fflush(stdout);
      if (identify == 1 && (r.result.impact_count != impacts || r.result.drops != 0)) code = 1;
    }
    return code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mismatch_study: %s\n", e.what());
    return 2;
  }
}
