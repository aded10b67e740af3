#pragma once
// A run that writes the outputs its scenario asks for (docs/replay.md, docs/bad_input.md
// "Outputs"): the CSV traces and summary, the gnuplot figures and the browser replay, in
// the scenario's output: folder. run_scenario and Python's juggler.run(..., write=True)
// both go through it, so the two write the same files.
//
//   sim::Scenario s = sim::load_scenario("examples/scenarios/case1.yaml");
//   const sim::RunOutputs out = sim::run_with_outputs(s);
//   for (const std::string& note : out.notes) std::printf("  %s\n", note.c_str());
//
// The folder is a viz::OutputDir: locked for the run, written fresh and swapped in whole
// at the end (a killed run leaves the previous outputs). Without an output folder the run
// writes nothing (notes is empty).
#include <string>
#include <vector>

#include <juggler/sim/result.h>

namespace juggler::sim {

struct Scenario;

struct RunOutputOptions {
  bool figures = true;      ///< draw the gnuplot figures (a missing gnuplot is a note, not an error)
  bool replay = true;       ///< write the browser replay (docs/replay.md) when the viewer is found
  std::string viewer_dir;   ///< "" = default_viewer_dir()
  bool require_replay = false;  ///< a replay that cannot be written is an error (throws)
  bool allow_outside_output = false;  ///< s.output_dir may resolve outside the working folder
  /// "" = the scenario's output_dir; else this folder (e.g. run_scenario's --out DIR/<name>).
  std::string output_dir;
};

struct RunOutputs {
  SimResult result;
  std::vector<std::string> joint_names;  ///< the robot's joints (robot mode; names result_detail_line's joints)
  std::string dir;                       ///< the folder written ("" = none)
  std::vector<std::string> notes;        ///< what was written where, one line each ("figures: ...", "replay: ...")
  std::string replay_html;               ///< the replay page ("" = not written)
};

/// Runs the scenario and writes its outputs (see the file comment). Setup errors throw
/// (std::invalid_argument, std::runtime_error; a busy or outside folder: viz::OutputError);
/// the run itself reports through result.status. Files that could not be written throw
/// std::runtime_error after the run, and the folder keeps its previous outputs.
RunOutputs run_with_outputs(const Scenario& s, const RunOutputOptions& options = {});

/// The PNG figures (paths, errors per impact, joints) drawn by gnuplot from the CSV files
/// of run `name` in `dir`. False (with the reason in `why`) when gnuplot is missing or fails.
bool write_figures(const std::string& dir, const std::string& name, bool joints, std::string* why = nullptr);

/// Writes the gnuplot script `script` to dir/script_name and runs gnuplot on it in `dir`
/// (no shell: viz::run_gnuplot). False (with the reason in `why`) when the file cannot be
/// written or gnuplot is missing or fails.
bool run_gnuplot_script(const std::string& dir, const std::string& script_name, const std::string& script,
                        std::string* why = nullptr);

}  // namespace juggler::sim
