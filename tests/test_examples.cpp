// The example programs' shared support (examples/support): the gnuplot figures.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <vector>

#include <juggler/sim/recorder.h>
#include <juggler/config/scenario.h>
#include <juggler/viz/spawn.h>

#include "support/support.h"

using namespace juggler;

TEST(Examples, FiguresArePngFiles) {
  if (!viz::gnuplot_available()) GTEST_SKIP() << "gnuplot not installed";
  const std::string dir = std::string(JUGGLER_BINARY_DIR) + "/test_examples_figures";
  sim::Scenario s = sim::load_scenario(std::string(JUGGLER_SOURCE_DIR) + "/examples/scenarios/case1.yaml");
  s.output_dir = dir;
  examples::ReportOptions o;
  o.allow_outside_output = true;  // an absolute folder in the build tree, whatever the working folder
  const sim::SimResult r = examples::run_and_report(s, stdout, o);
  ASSERT_TRUE(r.completed()) << r.message;
  for (const char* png : {"case1_paths.png", "case1_errors.png", "case1_joints.png"}) {
    std::ifstream f(dir + "/" + png, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    const std::string data = ss.str();
    ASSERT_GT(data.size(), 5000u) << png;
    EXPECT_EQ(data.substr(1, 3), "PNG") << png;
  }
}

TEST(Examples, EveryProgramHasHelpAndRefusesAnUnknownOption) {
  // --help prints the program's usage, its options and its outputs on stdout and exits 0;
  // an unknown option is an error (exit 2), never run as if it were not there.
  const std::string bin = std::string(JUGGLER_BINARY_DIR) + "/examples/";
  std::vector<const char*> programs = {"case_studies", "run_scenario", "juggler_sweep", "perception_study", "replay_case",
                                       "soak_study",   "mismatch_study", "timing_study", "ball_flight"};
#ifdef JUGGLER_WITH_MUJOCO
  programs.push_back("mujoco_calibrate");  // docs/mujoco.md
#endif
  for (const char* p : programs) {
    viz::RunOptions o;
    o.capture_output = true;
    const viz::RunResult help = viz::run_program({bin + p, "--help"}, o);
    EXPECT_EQ(help.exit_code, 0) << p << ": " << help.error << help.output;
    EXPECT_EQ(help.output.rfind(std::string("usage: ") + p, 0), 0u) << p << ": " << help.output;
    EXPECT_NE(help.output.find("--help"), std::string::npos) << p;
    EXPECT_NE(help.output.find("outputs:"), std::string::npos) << p << " does not say what it writes";
    const viz::RunResult bad = viz::run_program({bin + p, "--no-such-option"}, o);
    EXPECT_EQ(bad.exit_code, 2) << p << ": " << bad.output;
  }
}
