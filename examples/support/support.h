#pragma once
// What the example programs share (not part of the library): command-line flags, the
// per-impact table, the gnuplot figures drawn from a run's CSV files, run-and-report.
//
//   examples::Args args;   // --kinematic --linear --noise --out DIR --urdf FILE --no-figures --allow-outside-output
//   if (!args.parse(argc, argv)) return 2;
//   sim::Scenario s = sim::load_scenario(sim::data_file("scenarios/case1.yaml"));
//   args.apply(s);
//   const sim::SimResult r = examples::run_and_report(s, stdout, args.report());
#include <cstdio>
#include <string>
#include <vector>

#include <juggler/sim/recorder.h>
#include <juggler/sim/result.h>
#include <juggler/config/scenario.h>

namespace juggler::examples {

struct ReportOptions;

/// True when the command line asks for help (--help or -h anywhere).
bool help_requested(int argc, char** argv);
/// Prints a program's help on stdout; returns 0, the exit status of a help request.
int print_help(const char* text);

/// The options the programs built on Args share, for their --help texts.
inline constexpr const char* kSharedOptionsHelp =
    "  --kinematic              paddles follow the plan exactly (no robot, no CLIK)\n"
    "  --linear                 joint motion linear between ticks (default: cubic)\n"
    "  --noise                  the exact state sensor with noise: sigma 1 mm and 0.02 m/s\n"
    "  --urdf FILE              the robot's URDF instead of the scenario's\n"
    "  --out DIR                write DIR/<scenario name>/ (may be anywhere: the folder you name)\n"
    "  --allow-outside-output   let a scenario's own output: leave the working folder\n"
    "  --no-figures             no gnuplot figures (CSV files and the replay only)\n"
    "  -h, --help               this text\n";

struct Args {
  bool kinematic = false, linear = false, figures = true, noise = false;
  std::string out = "juggler_output", urdf, positional;
  bool out_given = false;
  /// --allow-outside-output: the output folder may resolve outside the working folder
  /// (docs/bad_input.md, "Outputs"); refused otherwise.
  bool allow_outside_output = false;
  /// Parses the shared flags; prints a usage line and returns false on an unknown one.
  bool parse(int argc, char** argv, const char* extra_usage = "");
  /// Applies the flags to a scenario; the output folder becomes out/<name> when --out is
  /// given or `use_default_out` is set.
  void apply(sim::Scenario& s, bool use_default_out = true) const;
  /// The report options of these flags (figures, allow_outside_output).
  ReportOptions report() const;
};

/// One line per impact: planned and actual times and points, the error, the paddle
/// speeds and (for a hit that came early, paper timing) by how much; then the summary.
void print_impacts(std::FILE* out, const std::string& name, const sim::SimResult& r);

/// Writes the gnuplot script `script` to dir/script_name and runs gnuplot on it in `dir`
/// (the figures of every program; no shell: viz::run_gnuplot). The script names its files
/// relative to `dir` and quotes every string with viz::gnuplot_quote. False (with the
/// reason in `why`) when the file cannot be written or gnuplot is missing or fails.
bool run_gnuplot(const std::string& dir, const std::string& script_name, const std::string& script,
                 std::string* why = nullptr);

/// The PNG figures (paths, errors per impact, joints) drawn by gnuplot from the CSV files
/// of run `name` in `dir`. False (with the reason in `why`) when gnuplot is missing or fails.
bool write_figures(const std::string& dir, const std::string& name, bool joints, std::string* why = nullptr);

struct ReportOptions {
  bool figures = true;      ///< draw the gnuplot figures
  bool replay = true;       ///< write the browser replay (docs/replay.md) when the viewer is found
  std::string viewer_dir;   ///< "" = sim::default_viewer_dir()
  bool require_replay = false;  ///< a replay that cannot be written is an error (throws)
  bool allow_outside_output = false;  ///< s.output_dir may resolve outside the working folder
};

/// Runs the scenario through sim::run_with_outputs (include/juggler/replay/outputs.h: the CSV
/// files, figures and replay in s.output_dir, if set, written whole or not at all), prints
/// the table and then what was written where. Setup errors throw (a busy or outside output
/// folder: viz::OutputError). `joint_names`: the robot's joints (for result_detail_line).
sim::SimResult run_and_report(const sim::Scenario& s, std::FILE* out, const ReportOptions& options,
                              std::vector<std::string>* joint_names = nullptr);
inline sim::SimResult run_and_report(const sim::Scenario& s, std::FILE* out = stdout, bool figures = true) {
  ReportOptions o;
  o.figures = figures;
  return run_and_report(s, out, o);
}

}  // namespace juggler::examples
