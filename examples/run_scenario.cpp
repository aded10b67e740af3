// Runs a juggling scenario from a YAML file (format: include/juggler/config/scenario.h),
// e.g. examples/scenarios/case1.yaml, without recompiling.
//   run_scenario FILE.yaml [--kinematic] [--linear] [--noise] [--out DIR] [--urdf FILE] [--no-figures]
// The scenario's own output folder is used unless --out is given.
// Ends with: RESULT <name> impacts=<k> mean_error_mm=<x> max_error_mm=<y> drops=<d> status=<s> ...
// and RESULT <name>_detail p95_error_mm=... (identified model, timing decisions, binding
// joints: sim::result_detail_line, include/juggler/sim/result.h).
// Exit status: 0 completed within the envelope, 1 completed outside it or failed
// (dropped, planning failed ...), 2 bad arguments or setup error.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <juggler/config/scenario.h>

#include "support/support.h"

int main(int argc, char** argv) {
  using namespace juggler;
  if (examples::help_requested(argc, argv))
    return examples::print_help(
        (std::string("usage: run_scenario FILE.yaml [options]\n"
                     "Runs a juggling scenario from YAML (every key: docs/scenario_keys.md) and prints one\n"
                     "line per impact, its RESULT line and a RESULT <name>_detail line (p95 error, identified\n"
                     "model with sd, timing decisions, the joint that binds in each infeasible plan).\n\noptions:\n") +
         examples::kSharedOptionsHelp +
         "\noutputs: in the scenario's output: folder (relative to the working folder; none when \"\"),\n"
         "or DIR/<name>/ with --out: <name>_impacts.csv, _ball.csv, _paddles.csv, _joints.csv,\n"
         "_summary.txt, the figures <name>_paths.png, _errors.png, _joints.png, and replay.html\n"
         "(docs/replay.md). The folder is written whole or not at all (docs/bad_input.md, \"Outputs\").\n"
         "exit status: 0 within the envelope, 1 outside it or failed, 2 bad arguments or setup error.\n")
            .c_str());
  examples::Args args;
  if (!args.parse(argc, argv, "FILE.yaml ") || args.positional.empty()) {
    if (args.positional.empty()) std::fprintf(stderr, "run_scenario: a scenario file is required\n");
    return 2;
  }
  try {
    sim::Scenario s = sim::load_scenario(args.positional);
    for (const std::string& w : s.warnings) std::fprintf(stderr, "run_scenario: warning: %s\n", w.c_str());
    args.apply(s, /*use_default_out=*/false);
    std::vector<std::string> joints;
    const sim::SimResult r = examples::run_and_report(s, stdout, args.report(), &joints);
    if (const int inaccurate = sim::preview_inaccurate_plans(r))  // docs/timing.md, "The feasibility preview"
      std::printf("  warning: the feasibility preview of %d plan(s) could not refine itself within its accuracy "
                  "(timing.preview.accuracy): their joint figures may be wrong by more than it\n", inaccurate);
    std::printf("%s\n", sim::result_line(s.name, r).c_str());
    std::printf("%s\n", sim::result_detail_line(s.name, r, joints).c_str());
    return sim::is_ok(r.status) ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "run_scenario: %s\n", e.what());
    return 2;
  }
}
