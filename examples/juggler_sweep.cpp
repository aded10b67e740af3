// Monte-Carlo sweep of a scenario (docs/sweep.md): some of its YAML values drawn
// per sample, the samples run on all cores, deterministic for a seed whatever the threads.
//
//   juggler_sweep SCENARIO.yaml --vary PATH=SPEC [--vary ...] [--samples N] [--seed S]
//                 [--threads T] [--impacts N] [--survive N] [--kinematic] [--bins B]
//                 [--out DIR] [--allow-outside-output] [--no-figures] [--quiet]
//
//   SPEC: uniform:LO:HI, normal:MEAN:SD, grid:V1,V2,..., or relative to the scenario's value:
//         scale:LO:HI, scale_normal:MEAN:SD, scale_grid:F1,F2,...   (include/juggler/study/sweep.h)
//   --samples 10, --seed 1, --threads all cores, --impacts the scenario's, --survive N the
//   envelope's impact count (default: every impact), --kinematic: paddles kinematic (no
//   robot), --bins 10 per parameter, --out sweep_output. Caps (docs/sweep.md, "Limits"):
//   --samples <= 100000, --threads <= 256, --impacts and --survive <= 1000000.
//
// Writes DIR/sweep.csv (one row per sample, the columns of sim::sweep_columns),
// DIR/survival.csv, DIR/bins_<path>.csv, and with gnuplot DIR/survival.png and
// DIR/p95_vs_<path>.png (dots of the path as _); prints the envelope and
//   RESULT sweep samples=N threads=T survived=K/N impacts=N p95_median_mm=.. wall_s=..
// Exit status: 0 the sweep ran, 1 every sample failed at setup, 2 bad options or spec.
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <juggler/study/sweep.h>
#include <juggler/viz/output_dir.h>
#include <juggler/viz/text.h>

#include "support/support.h"

namespace {
using namespace juggler;

void usage() {
  std::fprintf(stderr,
               "usage: juggler_sweep SCENARIO.yaml --vary PATH=SPEC [--vary ...] [--samples N] [--seed S] [--threads T]\n"
               "                     [--impacts N] [--survive N] [--kinematic] [--bins B] [--out DIR] [--allow-outside-output]\n"
               "                     [--no-figures] [--quiet]\n"
               "  SPEC: uniform:LO:HI | normal:MEAN:SD | grid:V1,V2,.. | scale:LO:HI | scale_normal:MEAN:SD | scale_grid:F1,F2,..\n");
}

/// An integer option in [lo, hi]; prints a message naming the option otherwise.
bool parse_int(const char* option, const char* text, long long lo, long long hi, long long& out) {
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(text, &end, 10);
  if (!*text || !end || *end || errno || v < lo || v > hi) {
    std::fprintf(stderr, "juggler_sweep: %s '%s': expected an integer in [%lld, %lld]\n", option, text, lo, hi);
    return false;
  }
  out = v;
  return true;
}

std::string file_key(const std::string& path) {
  std::string s = path;
  for (char& ch : s)
    if (ch == '.') ch = '_';
  return s;
}

std::size_t column_of(const std::vector<std::string>& cols, const std::string& name) {
  for (std::size_t i = 0; i < cols.size(); ++i)
    if (cols[i] == name) return i + 1;  // gnuplot: 1-based
  return 0;
}

/// survival.png and one p95_vs_<path>.png per parameter (the samples' p95 errors against
/// the value, survivors and failures apart, and the bins' survival fraction on the right axis).
/// gnuplot runs in `dir` (the output folder being written): file names relative to it, and
/// every string through viz::gnuplot_quote (a parameter path cannot become a command).
bool draw_figures(const std::string& dir, const sim::SweepSpec& spec, const sim::SweepSummary& sum, std::string* why) {
  const auto q = [](const std::string& x) { return "'" + viz::gnuplot_quote(x) + "'"; };
  const std::vector<std::string> cols = sim::sweep_columns(spec);
  const std::size_t imp = column_of(cols, "impacts"), p95 = column_of(cols, "p95_error_mm");
  std::ostringstream gp;
  gp << "set datafile separator ','\n"
     << "set terminal pngcairo size 900,550 font 'Sans,11'\n"
     << "set output 'survival.png'\n"
     << "set title 'Survival: fraction of " << sum.samples << " samples with at least n impacts before the first drop' noenhanced\n"
     << "set xlabel 'impacts n'\nset ylabel 'fraction of samples'\nset grid\nset yrange [0:1.05]\nset key off\n"
     << "plot 'survival.csv' every ::1 using 1:2 with steps lw 2 lc rgb '#1f77b4'\n"
     << "unset output\nreset\n";
  for (std::size_t i = 0; i < spec.vary.size(); ++i) {
    const std::string& path = spec.vary[i].path;
    const std::size_t vc = column_of(cols, path);
    const std::string csv = q("sweep.csv"), bins = q("bins_" + file_key(path) + ".csv");
    gp << "set datafile separator ','\n"
       << "set terminal pngcairo size 900,550 font 'Sans,11'\n"
       << "set output " << q("p95_vs_" + file_key(path) + ".png") << "\n"
       << "set title " << q("95th-percentile error against " + path + " (" + std::to_string(sum.samples) + " samples)")
       << " noenhanced\n"
       << "set xlabel " << q(path) << " noenhanced\nset ylabel 'p95 error (mm)'\nset logscale y\nset grid\n"
       << "set y2label 'survived " << sum.survive << " impacts (fraction per bin)'\nset y2range [0:1.05]\nset y2tics\n"
       << "set key outside bottom center horizontal\n"
       << "plot " << csv << " every ::1 using " << vc << ":(column(" << imp << ") >= " << sum.survive << " && column("
       << p95 << ") > 0 ? column(" << p95 << ") : 1/0) with points pt 7 ps 0.8 lc rgb '#1f77b4' title 'survived', "
       << csv << " every ::1 using " << vc << ":(column(" << imp << ") < " << sum.survive << " && column(" << p95
       << ") > 0 ? column(" << p95 << ") : 1/0) with points pt 6 ps 1.0 lc rgb '#d62728' title 'did not survive', "
       << bins << " every ::1 using (($1+$2)/2):($3 > 0 ? $5 : 1/0) axes x1y2 with linespoints lw 1.5 pt 5 lc rgb "
          "'#2ca02c' title 'survival per bin'\n"
       << "unset output\nreset\n";
  }
  return examples::run_gnuplot(dir, "sweep_figures.gp", gp.str(), why);
}
}  // namespace

namespace {
const char* const kHelp =
    "usage: juggler_sweep SCENARIO.yaml --vary PATH=SPEC [--vary ...] [options]\n"
    "A Monte-Carlo sweep of a scenario (docs/sweep.md): some of its YAML values drawn per\n"
    "sample, the samples run on all cores, the table the same for a seed whatever the threads.\n"
    "\n"
    "  --vary PATH=SPEC         a scenario key (docs/scenario_keys.md) and its draw:\n"
    "                           uniform:LO:HI, normal:MEAN:SD, grid:V1,V2,..., or relative to the\n"
    "                           scenario's value: scale:LO:HI, scale_normal:MEAN:SD, scale_grid:F1,..\n"
    "  --samples N              samples (default 10, at most 100000)\n"
    "  --seed S                 the sweep's seed (default 1)\n"
    "  --threads T              threads (default all cores, at most 256)\n"
    "  --impacts N              impacts per sample (default the scenario's, at most 1000000)\n"
    "  --survive N              the impacts a sample must reach to survive (default every impact)\n"
    "  --kinematic              paddles kinematic (no robot)\n"
    "  --bins B                 bins per parameter (default 10)\n"
    "  --out DIR                output folder (default sweep_output; may be anywhere)\n"
    "  --allow-outside-output   (kept for symmetry with the other programs)\n"
    "  --no-figures             no gnuplot figures\n"
    "  --quiet                  no per-sample lines\n"
    "  -h, --help               this text\n"
    "\n"
    "outputs: DIR/sweep.csv (a row per sample), DIR/survival.csv, DIR/bins_<path>.csv, and with\n"
    "gnuplot DIR/survival.png and DIR/p95_vs_<path>.png; the envelope and the RESULT sweep line\n"
    "on stdout. The folder is written whole or not at all (docs/bad_input.md, \"Outputs\").\n"
    "exit status: 0 the sweep ran, 1 every sample failed at setup, 2 bad options or spec.\n";
}  // namespace

int main(int argc, char** argv) {
  if (juggler::examples::help_requested(argc, argv)) return juggler::examples::print_help(kHelp);
  sim::SweepSpec spec;
  int threads = 0, bins = 10;
  std::string out = "sweep_output";
  bool figures = true, quiet = false;
  viz::OutputOptions output;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    long long v = 0;
    const auto need_value = [&]() {
      if (has_value) return true;
      std::fprintf(stderr, "juggler_sweep: %s needs a value\n", a.c_str());
      usage();
      return false;
    };
    if (a == "--vary") {
      if (!need_value()) return 2;
      try {
        spec.vary.push_back(sim::parse_sweep_parameter(argv[++i]));
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "juggler_sweep: --vary: %s\n", e.what());
        return 2;
      }
    } else if (a == "--samples") {
      if (!need_value() || !parse_int("--samples", argv[++i], 1, sim::kMaxSweepSamples, v)) return 2;
      spec.samples = static_cast<int>(v);
    } else if (a == "--seed") {
      if (!need_value()) return 2;
      const char* text = argv[++i];
      char* end = nullptr;
      errno = 0;
      const unsigned long long s = std::strtoull(text, &end, 10);
      if (!*text || *text == '-' || !end || *end || errno) {
        std::fprintf(stderr, "juggler_sweep: --seed '%s': expected a non-negative integer\n", text);
        return 2;
      }
      spec.seed = s;
    } else if (a == "--threads") {
      if (!need_value() || !parse_int("--threads", argv[++i], 1, sim::kMaxSweepThreads, v)) return 2;
      threads = static_cast<int>(v);
    } else if (a == "--impacts") {
      if (!need_value() || !parse_int("--impacts", argv[++i], 1, 1000000, v)) return 2;
      spec.impacts = static_cast<int>(v);
    } else if (a == "--survive") {
      if (!need_value() || !parse_int("--survive", argv[++i], 1, 1000000, v)) return 2;
      spec.survive = static_cast<int>(v);
    } else if (a == "--bins") {
      if (!need_value() || !parse_int("--bins", argv[++i], 1, 1000, v)) return 2;
      bins = static_cast<int>(v);
    } else if (a == "--out") {
      if (!need_value()) return 2;
      out = argv[++i];
      output.allow_outside = true;  // the folder the user named (docs/bad_input.md, "Outputs")
      if (out.empty()) {
        std::fprintf(stderr, "juggler_sweep: --out: empty folder name\n");
        return 2;
      }
    } else if (a == "--allow-outside-output") {
      output.allow_outside = true;
    } else if (a == "--kinematic") {
      spec.kinematic = true;
    } else if (a == "--no-figures") {
      figures = false;
    } else if (a == "--quiet") {
      quiet = true;
    } else if (a.rfind("--", 0) == 0 || !spec.scenario_path.empty()) {
      if (a.rfind("--", 0) == 0) std::fprintf(stderr, "juggler_sweep: unknown option '%s'\n", a.c_str());
      else std::fprintf(stderr, "juggler_sweep: '%s': one scenario file only (got %s already)\n", a.c_str(), spec.scenario_path.c_str());
      usage();
      return 2;
    } else {
      spec.scenario_path = a;
    }
  }
  if (spec.scenario_path.empty()) {
    std::fprintf(stderr, "juggler_sweep: a scenario file is required\n");
    usage();
    return 2;
  }
  try {
    spec.validate();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "juggler_sweep: %s\n", e.what());
    return 2;
  }
  if (threads <= 0)
    threads = std::min(sim::kMaxSweepThreads, static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  // The output folder: locked for the sweep, written fresh, swapped in whole at the end
  // (docs/bad_input.md, "Outputs"): refused before any sample runs when busy or outside.
  std::unique_ptr<viz::OutputDir> folder;
  try {
    folder = std::make_unique<viz::OutputDir>(out, output);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "juggler_sweep: --out: %s\n", e.what());
    return 2;
  }
  std::printf("sweep: %s, %d samples, seed %llu, %d threads, %s impacts%s\n", spec.scenario_path.c_str(), spec.samples,
              static_cast<unsigned long long>(spec.seed), threads,
              spec.impacts > 0 ? std::to_string(spec.impacts).c_str() : "the scenario's",
              spec.kinematic ? ", paddles kinematic" : "");
  for (const sim::SweepParameter& p : spec.vary) std::printf("  vary %s\n", sim::to_string(p).c_str());
  std::fflush(stdout);

  const auto t0 = std::chrono::steady_clock::now();
  std::vector<sim::SweepRow> rows;
  try {
    rows = sim::run_sweep(spec, threads, [&](const sim::SweepRow& r, int done) {
      if (quiet) return;
      std::printf("  [%4d/%d] sample %4d: %-15s impacts %5d/%d  p95 %8.3f mm  max %8.3f mm  %.1f s\n", done,
                  spec.samples, r.sample, r.status.c_str(), r.impacts, r.scheduled_impacts, r.p95_error_mm,
                  r.max_error_mm, r.wall_s);
      if (r.status == "setup_error" || r.status == "run_error") std::printf("           %s\n", r.message.c_str());
      std::fflush(stdout);
    });
  } catch (const std::exception& e) {
    std::fprintf(stderr, "juggler_sweep: %s\n", e.what());
    return 2;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const sim::SweepSummary sum = sim::summarize_sweep(spec, rows, bins);

  try {
    const auto write = [&](const std::string& name, const auto& fn) {
      std::ostringstream text;
      fn(text);
      folder->write_file(name, text.str());
    };
    write("sweep.csv", [&](std::ostream& o) { sim::write_sweep_csv(o, spec, rows); });
    write("survival.csv", [&](std::ostream& o) { sim::write_survival_csv(o, sum); });
    for (const sim::SweepParameterSummary& p : sum.parameters)
      write("bins_" + file_key(p.path) + ".csv", [&](std::ostream& o) { sim::write_bins_csv(o, p); });
    if (figures) {
      std::string why;
      if (!draw_figures(folder->staging(), spec, sum, &why)) std::fprintf(stderr, "juggler_sweep: no figures: %s\n", why.c_str());
    }
    folder->commit();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "juggler_sweep: %s\n", e.what());
    return 2;
  }
  std::printf("wrote %s/sweep.csv, survival.csv, bins_*.csv%s\n", folder->target().c_str(),
              figures ? ", survival.png, p95_vs_*.png" : "");
  for (const sim::SweepParameterSummary& p : sum.parameters) {
    std::printf("  %s: bins (value range: samples, survived, median p95 mm)\n", p.path.c_str());
    for (const sim::SweepBin& b : p.bins)
      std::printf("    [%.6g, %.6g]: %3d, %3d, %8.3f\n", b.lo, b.hi, b.count, b.survived, b.p95_median_mm);
  }
  std::printf("envelope (docs/sweep.md): %s", sim::envelope_text(sum).c_str());
  std::printf("RESULT sweep samples=%d threads=%d survived=%d/%d impacts=%d p95_median_mm=%.3f setup_errors=%d wall_s=%.1f\n",
              sum.samples, threads, sum.survived, sum.samples, sum.survive, sum.p95_median_mm, sum.setup_errors, wall);
  return sum.setup_errors == sum.samples ? 1 : 0;
}
