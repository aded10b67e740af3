// Soak study (issue 14, docs/soak.md): does the loop last, and does its memory stay flat?
//
//   soak_study [--impacts N] [--previous-impacts M] [--kinematic]
//
// 1. The soak: examples/scenarios/soak_alternating_camera.yaml, the alternating pattern
//    with fixed targets near the two rest positions, the robot in the loop, the camera of
//    case1_camera.yaml, the world matching the planner's model, N impacts (default 1000).
//    The resident memory (/proc/self/statm) is read when impact 100 and impact N happen.
//    Prints the error windows of 100 impacts (median, 95th percentile, max) and
//      RESULT soak impacts=1000 drops=0 nan=0 p50_error_mm=.. p95_error_mm=.. max_error_mm=..
//             worst_window_p95_mm=.. rss_growth_kb=.. rss_at_100_kb=.. max_drift_mm=.. status=.. wall_s=..
//    (p50 / p95 over the whole run: sim::ErrorWindows::quantile, within 1.2 % of the order
//    statistic; max exact; rss_growth_kb = RSS after impact N minus RSS after impact 100;
//    max_drift_mm as in 2. below).
// 2. Case 1's previous-impact rule (examples/scenarios/case1_camera.yaml stretched to M
//    impacts, default 1000) for as long as it survives: each throw aims at the previous
//    impact point, so the impact points random-walk. Prints how far they drift from the
//    rest position of the paddle that hits (horizontal distance, from impact 2 on: impact
//    1 is where the initial state goes), every 100 impacts, and
//      RESULT soak_previous_impact impacts=.. drops=.. status=.. max_drift_mm=..
//             final_drift_mm=.. p95_error_mm=.. max_error_mm=..
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

#include <juggler/sim/recorder.h>
#include <juggler/sim/scenario.h>

namespace {
using namespace juggler;

/// Resident set size (kB) from /proc/self/statm (its second field, in pages); -1 when
/// the file cannot be read (not Linux).
long rss_kb() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return -1;
  long size = 0, resident = 0;
  const int n = std::fscanf(f, "%ld %ld", &size, &resident);
  std::fclose(f);
  if (n != 2) return -1;
  return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

/// Reads the RSS at two impacts; tracks the impact points' drift from the hitting
/// paddle's rest position. Keeps nothing per impact.
class SoakProbe final : public sim::Recorder {
 public:
  SoakProbe(int first, int last, const std::array<planning::MotionState, 2>& rest, bool print_drift)
      : first_(first), last_(last), rest_(rest), print_drift_(print_drift) {}
  long rss_first = -1, rss_last = -1;
  double max_drift = 0.0, final_drift = 0.0;
  void row(const sim::TraceRow&) override {}
  void impact(const sim::ImpactOutcome& o) override {
    if (o.index == first_) rss_first = rss_kb();
    if (o.index == last_) rss_last = rss_kb();
    if (o.index >= 2 && (o.paddle == 0 || o.paddle == 1)) {  // impact 1 is where the initial state goes
      const Vec3 d = o.point - rest_[static_cast<std::size_t>(o.paddle)].position;
      final_drift = std::hypot(d.x(), d.y());
      max_drift = std::max(max_drift, final_drift);
    }
    if (print_drift_ && o.index % 100 == 0)
      std::printf("  impact %5d: drift %7.1f mm (max so far %7.1f mm), error %7.3f mm\n", o.index,
                  1e3 * final_drift, 1e3 * max_drift, 1e3 * o.error);
  }

 private:
  int first_, last_;
  std::array<planning::MotionState, 2> rest_;
  bool print_drift_;
};

void usage() { std::fprintf(stderr, "usage: soak_study [--impacts N >= 100] [--previous-impacts M >= 1] [--kinematic]\n"); }

bool parse_count(const char* s, int lo, int& out) {
  char* end = nullptr;
  const long v = std::strtol(s, &end, 10);
  if (!end || *end || v < lo || v > 10000000) return false;
  out = static_cast<int>(v);
  return true;
}
}  // namespace

int main(int argc, char** argv) {
  int impacts = 1000, previous_impacts = 1000;
  bool kinematic = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--impacts") && i + 1 < argc) {
      if (!parse_count(argv[++i], 100, impacts)) return usage(), 2;
    } else if (!std::strcmp(argv[i], "--previous-impacts") && i + 1 < argc) {
      if (!parse_count(argv[++i], 1, previous_impacts)) return usage(), 2;
    } else if (!std::strcmp(argv[i], "--kinematic")) {
      kinematic = true;
    } else {
      return usage(), 2;
    }
  }
  try {
    // ---- 1. The soak ---------------------------------------------------------------
    sim::Scenario s = sim::load_scenario(sim::data_file("scenarios/soak_alternating_camera.yaml"));
    s.options.max_impacts = impacts;
    if (kinematic) s.mode = sim::PaddleMode::kKinematic;
    s.output_dir.clear();
    sim::Simulator simulator = sim::make_simulator(s);
    if (simulator.loop().total_impacts() < impacts) {
      std::fprintf(stderr, "soak_study: the scenario has %d impacts, fewer than %d\n", simulator.loop().total_impacts(),
                   impacts);
      return 2;
    }
    SoakProbe probe(100, impacts, s.loop.rest, false);
    std::printf("soak: %s, %d impacts, %s paddles, camera sensor\n", s.name.c_str(), impacts,
                kinematic ? "kinematic" : "robot");
    const sim::SimResult r = simulator.run(s.initial, &probe, s.name);
    const sim::ErrorWindows& w = r.error_windows;
    std::printf("  %s\n", r.message.c_str());
    std::printf("  window   impacts        p50 mm   p95 mm   max mm\n");
    for (std::size_t i = 0; i < w.windows(); ++i) {
      const sim::ErrorWindow& x = w.window(i);
      std::printf("  %6zu  %5ld-%-5ld  %8.3f %8.3f %8.3f\n", i + 1, x.first, x.first + x.count - 1, 1e3 * x.p50,
                  1e3 * x.p95, 1e3 * x.max);
    }
    std::printf("  kept: %zu impacts' outcomes, %zu errors (SimOptions::keep_impacts = %d)\n", r.impacts.size(),
                r.errors.size(), s.options.keep_impacts);
    const long growth = probe.rss_first >= 0 && probe.rss_last >= 0 ? probe.rss_last - probe.rss_first : -1;
    std::printf(
        "RESULT soak impacts=%d drops=%d nan=%ld p50_error_mm=%.3f p95_error_mm=%.3f max_error_mm=%.3f "
        "worst_window_p95_mm=%.3f rss_growth_kb=%ld rss_at_100_kb=%ld max_drift_mm=%.1f status=%s wall_s=%.1f\n",
        r.impact_count, r.drops, w.non_finite(), 1e3 * w.quantile(0.5), 1e3 * w.quantile(0.95), 1e3 * w.max(),
        1e3 * w.worst().p95, growth, probe.rss_first, 1e3 * probe.max_drift, sim::to_string(r.status), r.wall_time);
    std::fflush(stdout);

    // ---- 2. Case 1's previous-impact rule, for as long as it survives ---------------
    sim::Scenario c = sim::load_scenario(sim::data_file("scenarios/case1_camera.yaml"));
    c.loop.schedule.intervals.resize(static_cast<std::size_t>(previous_impacts), c.loop.schedule.intervals.back());
    c.options.keep_impacts = 100;
    if (kinematic) c.mode = sim::PaddleMode::kKinematic;
    c.output_dir.clear();
    sim::Simulator previous = sim::make_simulator(c);
    SoakProbe drift(100, previous_impacts, c.loop.rest, true);
    std::printf("previous-impact rule: %s stretched to %d impacts\n", c.name.c_str(), previous_impacts);
    const sim::SimResult p = previous.run(c.initial, &drift, c.name);
    std::printf("  %s\n", p.message.c_str());
    std::printf(
        "RESULT soak_previous_impact impacts=%d drops=%d nan=%ld status=%s max_drift_mm=%.1f final_drift_mm=%.1f "
        "p95_error_mm=%.3f max_error_mm=%.3f wall_s=%.1f\n",
        p.impact_count, p.drops, p.error_windows.non_finite(), sim::to_string(p.status), 1e3 * drift.max_drift,
        1e3 * drift.final_drift, 1e3 * p.error_windows.quantile(0.95), 1e3 * p.error_windows.max(), p.wall_time);
    return r.impact_count == impacts && r.drops == 0 && w.non_finite() == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "soak_study: %s\n", e.what());
    return 2;
  }
}
