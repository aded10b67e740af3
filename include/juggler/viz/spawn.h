#pragma once
// Running a helper program (gnuplot, python3) without a shell (docs/bad_input.md,
// "Outputs"): posix_spawnp with an argument vector, so no path or name is ever parsed as
// a command line.
//
//   viz::RunOptions o;
//   o.cwd = out.staging();            // the script names its files relative to this folder
//   o.stdin_path = "figures.gp";     // relative to cwd
//   const viz::RunResult r = viz::run_program({"gnuplot"}, o);
//   if (!r.ok()) std::fprintf(stderr, "%s\n", r.error.c_str());
#include <string>
#include <vector>

namespace juggler::viz {

struct RunOptions {
  std::string cwd;          ///< "" = this process's working folder
  std::string stdin_path;   ///< "" = /dev/null; a relative path is relative to cwd
  bool capture_output = false;  ///< stdout and stderr into RunResult::output (else /dev/null)
  std::size_t max_output = 1 << 20;  ///< bytes kept of the output (the rest is read and dropped)
};

struct RunResult {
  int exit_code = -1;    ///< the program's exit status; -1 when it did not start or was killed
  std::string error;     ///< "" when it exited 0; else what happened ("gnuplot: not found on PATH")
  std::string output;    ///< with capture_output
  bool ok() const { return exit_code == 0; }
};

/// Runs argv[0] (looked up on PATH) with the argument vector argv; waits for it. Never
/// throws for a program that is missing or fails (RunResult says so).
RunResult run_program(const std::vector<std::string>& argv, const RunOptions& options = {});

/// Whether `gnuplot --version` runs.
bool gnuplot_available();

/// Runs gnuplot in folder `dir` on the script file `script_name` there (its stdin). The
/// script names its files relative to `dir` and quotes every string with gnuplot_quote
/// (include/juggler/viz/text.h). "" on success, else why not.
std::string run_gnuplot(const std::string& dir, const std::string& script_name);

}  // namespace juggler::viz
