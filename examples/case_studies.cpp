// The library's main job (README): the paper's three case studies with the robot in the
// loop, a table beside the paper's reported ~2 cm mean error, the figures. The scenarios
// are the shipped YAML files (source tree: examples/scenarios/, installed:
// share/juggler/scenarios/).
//   case_studies [--kinematic] [--linear] [--noise] [--out DIR] [--urdf FILE] [--no-figures]
// Writes DIR/<case>/ (CSV + PNG; default DIR = juggler_output) and ends with one RESULT
// line per case: case1, case2, case3-paper, case3-consistent.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include <juggler/config/scenario.h>

#include "support/support.h"

int main(int argc, char** argv) {
  using namespace juggler;
  if (examples::help_requested(argc, argv))
    return examples::print_help(
        (std::string("usage: case_studies [options]\n"
                     "The paper's three case studies (docs/model.md section 7), robot in the loop: case1,\n"
                     "case2, case3-paper, case3-consistent, a table beside the paper's errors and one RESULT\n"
                     "line per case.\n\noptions:\n") +
         examples::kSharedOptionsHelp +
         "\noutputs: DIR/<case>/ for each case (DIR = juggler_output, or --out): the CSV files, the\n"
         "figures and replay.html, as run_scenario writes them.\n"
         "exit status: 0 when every case ran, 1 when one failed, 2 bad arguments or setup error.\n")
            .c_str());
  examples::Args args;
  if (!args.parse(argc, argv)) return 2;
  try {
    struct Row { std::string name, paper; sim::SimResult r; };
    std::vector<Row> rows;
    const struct { const char* file; const char* paper; } cases[] = {
        {"scenarios/case1.yaml", "~20 (mean)"},
        {"scenarios/case2.yaml", "~20 (mean)"},
        {"scenarios/case3_paper.yaml", "hit early (Fig. 7)"},
        {"scenarios/case3_consistent.yaml", "-"},
    };
    std::printf("scenarios from %s\n\n",
                std::filesystem::path(sim::data_file(cases[0].file)).parent_path().string().c_str());
    for (const auto& c : cases) {
      sim::Scenario s = sim::load_scenario(sim::data_file(c.file));
      args.apply(s);
      rows.push_back({s.name, c.paper, examples::run_and_report(s, stdout, args.report())});
      std::printf("\n");
    }
    std::printf("| case | paddles | impacts | drops | mean error (mm) | max error (mm) | status | paper (mm) |\n");
    std::printf("|---|---|---|---|---|---|---|---|\n");
    bool ok = true;
    for (const auto& row : rows) {
      std::printf("| %s | %s | %d/%d | %d | %.3f | %.3f | %s | %s |\n", row.name.c_str(), sim::to_string(row.r.mode),
                  row.r.impact_count, row.r.scheduled_impacts, row.r.drops, 1e3 * row.r.mean_error,
                  1e3 * row.r.max_error, sim::to_string(row.r.status), row.paper.c_str());
      ok = ok && row.r.completed();
    }
    for (const auto& row : rows) std::printf("%s\n", sim::result_line(row.name, row.r).c_str());
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "case_studies: %s\n", e.what());
    return 2;
  }
}
