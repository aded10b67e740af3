// Soak study (docs/soak.md): does the loop last, and does its memory stay flat?
//
//   soak_study [--impacts N] [--previous-impacts M] [--kinematic]
//
// (N above the scenario's 1,000 repeats the pattern for longer: --kinematic --impacts
// 10000 is the 10,000-impact check of memory and time per impact, docs/soak.md.)
//
// 1. The soak: examples/scenarios/soak_alternating_camera.yaml, the alternating pattern
//    with fixed targets near the two rest positions, the robot in the loop, the camera of
//    case1_camera.yaml, the world matching the planner's model, N impacts (default 1000).
//    The resident memory (/proc/self/statm) is read when impact 100 and impact N happen.
//    Prints the error windows of 100 impacts (median, 95th percentile, max, the thread's
//    CPU time per impact) and
//      RESULT soak impacts=1000 drops=0 nan=0 p50_error_mm=.. p95_error_mm=.. max_error_mm=..
//             worst_window_p95_mm=.. rss_growth_kb=.. rss_at_100_kb=.. max_drift_mm=..
//             time_per_impact_ratio=<last window's CPU time per impact / impacts 101-200's>
//             status=.. wall_s=..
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
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include <juggler/sim/recorder.h>
#include <juggler/config/scenario.h>

#include "support/support.h"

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

/// This thread's CPU time (s).
double cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// Reads the RSS at two impacts; tracks the impact points' drift from the hitting
/// paddle's rest position. Keeps nothing per impact.
class SoakProbe final : public sim::Recorder {
 public:
  SoakProbe(int first, int last, const std::array<planning::MotionState, 2>& rest, bool print_drift)
      : first_(first), last_(last), rest_(rest), print_drift_(print_drift) {
    stamps.reserve(static_cast<std::size_t>(last / 100 + 2));
  }
  /// CPU time per impact (ms) over window i (impacts 100 i + 1 .. 100 (i + 1)); -1 unknown.
  double ms_per_impact(std::size_t i) const {
    if (i + 1 >= stamps.size()) return -1.0;
    return 1e3 * (stamps[i + 1] - stamps[i]) / 100.0;
  }
  long rss_first = -1, rss_last = -1;
  /// The thread's CPU time (s) at every 100th impact (reserved up front: nothing grows
  /// during the run). CPU time, not wall time: the machine's other load leaves it alone.
  std::vector<double> stamps;
  void begin(const sim::RunInfo&) override { stamps.assign(1, cpu_s()); }
  double max_drift = 0.0, final_drift = 0.0;
  void row(const sim::TraceRow&) override {}
  void impact(const sim::ImpactOutcome& o) override {
    if (o.index % 100 == 0 && stamps.size() < stamps.capacity()) stamps.push_back(cpu_s());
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

namespace {
const char* const kHelp =
    "usage: soak_study [--impacts N] [--previous-impacts M] [--kinematic]\n"
    "Does the loop last, and does its memory stay flat (docs/soak.md)?\n"
    "\n"
    "  --impacts N              impacts of the soak (default 1000, at least 100)\n"
    "  --previous-impacts M     impacts of case 1's previous-impact rule (default 1000, at least 1)\n"
    "  --kinematic              paddles follow the plan exactly (no robot)\n"
    "  -h, --help               this text\n"
    "\n"
    "outputs: stdout only: error windows of 100 impacts, then RESULT soak and RESULT\n"
    "soak_previous_impact lines (no files).\n";
}  // namespace

int main(int argc, char** argv) {
  if (juggler::examples::help_requested(argc, argv)) return juggler::examples::print_help(kHelp);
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
    sim::set_impacts(s, impacts);  // a longer soak repeats the pattern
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
    std::printf("  window   impacts        p50 mm   p95 mm   max mm   cpu ms/impact\n");
    const std::size_t first_kept = static_cast<std::size_t>(w.dropped_windows());
    for (std::size_t i = 0; i < w.windows(); ++i) {
      const sim::ErrorWindow& x = w.window(i);
      std::printf("  %6zu  %5ld-%-5ld  %8.3f %8.3f %8.3f   %8.2f\n", first_kept + i + 1, x.first, x.first + x.count - 1,
                  1e3 * x.p50, 1e3 * x.p95, 1e3 * x.max, probe.ms_per_impact(first_kept + i));
    }
    std::printf("  kept: %zu impacts' outcomes, %zu errors (SimOptions::keep_impacts = %d)\n", r.impacts.size(),
                r.errors.size(), s.options.keep_impacts);
    // CPU time per impact of the last full window over that of impacts 101-200 (after the
    // start-up): 1 when the time per impact stays flat.
    const std::size_t last_window = static_cast<std::size_t>(r.impact_count / 100) - 1;
    const double t2 = probe.ms_per_impact(1), tl = probe.ms_per_impact(last_window);
    const double time_ratio = t2 > 0 && tl > 0 ? tl / t2 : -1.0;
    const long growth = probe.rss_first >= 0 && probe.rss_last >= 0 ? probe.rss_last - probe.rss_first : -1;
    std::printf(
        "RESULT soak impacts=%d drops=%d nan=%ld p50_error_mm=%.3f p95_error_mm=%.3f max_error_mm=%.3f "
        "worst_window_p95_mm=%.3f rss_growth_kb=%ld rss_at_100_kb=%ld max_drift_mm=%.1f time_per_impact_ratio=%.2f "
        "status=%s wall_s=%.1f\n",
        r.impact_count, r.drops, w.non_finite(), 1e3 * w.quantile(0.5), 1e3 * w.quantile(0.95), 1e3 * w.max(),
        1e3 * w.worst().p95, growth, probe.rss_first, 1e3 * probe.max_drift, time_ratio, sim::to_string(r.status),
        r.wall_time);
    std::fflush(stdout);

    // ---- 2. Case 1's previous-impact rule, for as long as it survives ---------------
    sim::Scenario c = sim::load_scenario(sim::data_file("scenarios/case1_camera.yaml"));
    sim::set_impacts(c, previous_impacts);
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
