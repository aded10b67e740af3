// The example programs' shared support (examples/support): the gnuplot figures.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include <juggler/sim/recorder.h>
#include <juggler/sim/scenario.h>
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
