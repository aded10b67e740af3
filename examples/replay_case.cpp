// A case study and its browser replay (docs/replay.md):
//   replay_case [1|2|3] [--paper] [--kinematic] [--out DIR] [--viewer DIR] [--allow-outside-output]
// Runs the case from its shipped scenario (robot in the loop unless --kinematic;
// --paper: case 3 in the paper's timing), writes its CSV files and DIR/<case>/replay.html
// with its data, and ends with the RESULT line of the case. The viewer folder defaults to
// sim::default_viewer_dir().
#include <cstdio>
#include <exception>
#include <string>

#include <juggler/replay/replay.h>
#include <juggler/config/scenario.h>

#include "support/support.h"

namespace {
const char* const kHelp =
    "usage: replay_case [1|2|3] [options]\n"
    "Runs a case study from its shipped scenario and writes its browser replay (docs/replay.md).\n"
    "\n"
    "  1|2|3                    the case (default 1)\n"
    "  --paper                  case 3 in the paper's timing (default: consistent)\n"
    "  --kinematic              paddles follow the plan exactly (no robot)\n"
    "  --out DIR                output folder (default juggler_output; may be anywhere)\n"
    "  --viewer DIR             the viewer bundle (default: the build tree's or the install's)\n"
    "  --allow-outside-output   let the output folder leave the working folder\n"
    "  -h, --help               this text\n"
    "\n"
    "outputs: DIR/<case>/ with the CSV files and replay.html (open it in a browser); the case's\n"
    "RESULT line on stdout.\n";
}  // namespace

int main(int argc, char** argv) {
  if (juggler::examples::help_requested(argc, argv)) return juggler::examples::print_help(kHelp);
  using namespace juggler;
  int n = 1;
  bool paper = false, kinematic = false, allow_outside = false;
  std::string out = "juggler_output", viewer = sim::default_viewer_dir();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "1" || a == "2" || a == "3") n = std::stoi(a);
    else if (a == "--paper") paper = true;
    else if (a == "--kinematic") kinematic = true;
    else if (a == "--allow-outside-output") allow_outside = true;
    else if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
      allow_outside = true;  // the folder the user named (docs/bad_input.md, "Outputs")
    }
    else if (a == "--viewer" && i + 1 < argc) viewer = argv[++i];
    else {
      std::fprintf(stderr, "usage: %s [1|2|3] [--paper] [--kinematic] [--out DIR] [--viewer DIR] [--allow-outside-output]\n", argv[0]);
      return 2;
    }
  }
  try {
    const std::string file = n == 3 ? (paper ? "scenarios/case3_paper.yaml" : "scenarios/case3_consistent.yaml")
                                    : "scenarios/case" + std::to_string(n) + ".yaml";
    sim::Scenario s = sim::load_scenario(sim::data_file(file));
    if (kinematic) s.mode = sim::PaddleMode::kKinematic;
    s.output_dir = out + "/" + s.name;
    examples::ReportOptions report;
    report.figures = false;
    report.viewer_dir = viewer;
    report.require_replay = true;
    report.allow_outside_output = allow_outside;
    const sim::SimResult r = examples::run_and_report(s, stdout, report);
    std::printf("%s\n", sim::result_line(s.name, r).c_str());
    return r.completed() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "replay_case: %s\n", e.what());
    return 2;
  }
}
