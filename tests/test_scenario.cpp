// The YAML scenario loader: the shipped files against the case-study table of
// docs/model.md section 7 (typed in here), every key's errors naming the file and the
// key, values validated at load (NaN ball, a floor above the ball, escaping names, type
// errors), paths relative to the scenario file, the planner/world split.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <juggler/sim/scenario.h>

using namespace juggler;
using ::testing::HasSubstr;

namespace {
const std::string kScenarios = std::string(JUGGLER_SOURCE_DIR) + "/examples/scenarios/";
const std::string kOk =
    "ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\n"
    "schedule: {intervals: [0.3, 0.5]}\npaddles: kinematic\n";

void expect_error(const std::string& yaml, const char* part) {
  try {
    sim::parse_scenario(yaml, ".", "test.yaml");
    ADD_FAILURE() << "expected an error mentioning " << part << " for\n" << yaml;
  } catch (const std::exception& e) {
    EXPECT_THAT(e.what(), HasSubstr(part));
    EXPECT_THAT(e.what(), HasSubstr("test.yaml"));
  }
}
}  // namespace

TEST(Scenario, ShippedFilesAreTheCaseStudies) {
  struct Case {
    const char* file;
    const char* name;
    Vec3 p, v;
    std::vector<double> intervals;
    juggling::TargetRule rule;
    juggling::TimingMode timing;
    std::size_t targets;
  };
  const std::vector<double> i1 = {0.3, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5};
  const std::vector<double> i2 = {0.3, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5};
  const std::vector<double> i3 = {0.3, 0.6, 0.55, 0.5, 0.45, 0.4, 0.35, 0.3};
  const Case cases[] = {
      {"case1.yaml", "case1", Vec3(0.25, 0, 0.4), Vec3(1.65, -0.2, 0.05), i1, juggling::TargetRule::kPreviousImpact,
       juggling::TimingMode::kConsistent, 0},
      {"case2.yaml", "case2", Vec3(0.5, -0.2, 0.5), Vec3(1.0, -0.2, 0.05), i2, juggling::TargetRule::kExplicit,
       juggling::TimingMode::kConsistent, 7},
      {"case3_paper.yaml", "case3-paper", Vec3(0.25, 0, 0.4), Vec3(1.65, -0.2, 0.05), i3,
       juggling::TargetRule::kPreviousImpact, juggling::TimingMode::kPaper, 0},
      {"case3_consistent.yaml", "case3-consistent", Vec3(0.25, 0, 0.4), Vec3(1.65, -0.2, 0.05), i3,
       juggling::TargetRule::kPreviousImpact, juggling::TimingMode::kConsistent, 0},
      {"case1_noise.yaml", "case1-noise", Vec3(0.25, 0, 0.4), Vec3(1.65, -0.2, 0.05), i1,
       juggling::TargetRule::kPreviousImpact, juggling::TimingMode::kConsistent, 0},
  };
  for (const Case& c : cases) {
    const sim::Scenario s = sim::load_scenario(kScenarios + c.file);
    EXPECT_EQ(s.name, c.name);
    EXPECT_EQ(s.initial.p, c.p) << c.file;
    EXPECT_EQ(s.initial.v, c.v) << c.file;
    EXPECT_EQ(s.initial.w, Vec3::Zero()) << c.file;
    EXPECT_EQ(s.loop.schedule.intervals, c.intervals) << c.file;
    EXPECT_EQ(s.loop.schedule.rule, c.rule) << c.file;
    EXPECT_EQ(s.loop.schedule.timing, c.timing) << c.file;
    EXPECT_EQ(s.loop.schedule.targets.size(), c.targets) << c.file;
    EXPECT_EQ(s.loop.rest[0].position, Vec3(0, 0, -0.1)) << c.file;
    EXPECT_EQ(s.loop.rest[1].position, Vec3(0.7, 0, -0.1)) << c.file;
    EXPECT_EQ(s.mode, sim::PaddleMode::kRobot);
    ASSERT_EQ(s.robot.parts.size(), 1u);
    // Paths are relative to the scenario file.
    EXPECT_TRUE(std::filesystem::equivalent(s.robot.parts[0].urdf_path,
                                            std::string(JUGGLER_SOURCE_DIR) + "/examples/robot/semi_humanoid.urdf"));
    EXPECT_EQ(s.robot.paddles[0].frame, "right_paddle");
    EXPECT_EQ(s.robot.locked_joints.size(), 3u);
    EXPECT_DOUBLE_EQ(s.world.paddle_radius[0], 0.15);
    // The world is the planner's when the file says nothing else.
    EXPECT_EQ(s.world.ball.kd(), s.planner.ball.kd());
    EXPECT_EQ(s.world.rebound[1].restitution, 0.8);
  }
  const sim::Scenario c2 = sim::load_scenario(kScenarios + "case2.yaml");
  EXPECT_EQ(c2.loop.schedule.targets[2], Vec3(0.7, -0.085, 0.1026));
  const sim::Scenario n = sim::load_scenario(kScenarios + "case1_noise.yaml");
  EXPECT_DOUBLE_EQ(n.sensor.position_sigma, 1e-3);
  EXPECT_DOUBLE_EQ(n.sensor.velocity_sigma, 0.02);
}

TEST(Scenario, PlannerAndWorldAreSeparate) {
  const sim::Scenario s = sim::parse_scenario(
      kOk + "planner: {rebound: {restitution: 0.8}}\n"
            "world: {ball: {drag_scale: 1.2}, rebound: {right: {restitution: 0.72}}, paddle_radius: [0.15, 0.12],\n"
            "        paddle_offset: {left: {position: [0, 0, 0.002]}}, paddle_delay: 0.004, floor_height: -0.5}\n",
      ".", "test.yaml");
  EXPECT_NEAR(s.world.ball.kd(), 1.2 * s.planner.ball.kd(), 1e-15);
  EXPECT_EQ(s.world.rebound[0].restitution, 0.72);
  EXPECT_EQ(s.world.rebound[1].restitution, 0.8);
  EXPECT_EQ(s.planner.rebound.restitution, 0.8);
  EXPECT_EQ(s.world.paddle_radius[1], 0.12);
  EXPECT_EQ(s.world.paddle_offset[1].translation(), Vec3(0, 0, 0.002));
  EXPECT_EQ(s.world.paddle_delay, 0.004);
  const sim::World w = sim::make_world(s);
  EXPECT_EQ(w.floor_height, -0.5);
  // The world's rubber: restitution 0.72 on the right paddle, 0.8 on the left.
  const Vec3 vm(0, 0, -2);
  EXPECT_NEAR(w.rebound->apply(0, Mat3::Identity(), Vec3::Zero(), vm, Vec3::Zero()).v.z(), 1.44, 1e-12);
  EXPECT_NEAR(w.rebound->apply(1, Mat3::Identity(), Vec3::Zero(), vm, Vec3::Zero()).v.z(), 1.6, 1e-12);
}

TEST(Scenario, ErrorsNameTheFileAndTheKey) {
  EXPECT_NO_THROW(sim::parse_scenario(kOk, ".", "test.yaml"));
  expect_error(kOk + "colour: red\n", "colour: unknown key");
  expect_error("ball: {position: [0.25, 0], velocity: [1, 0, 0]}\nschedule: {intervals: [0.3]}\n", "ball.position");
  expect_error("ball: {position: [0, 0, 0.4], velocity: [1, 0, 0]}\nschedule: {intervals: [0.3], timing: fast}\n",
               "schedule.timing");
  expect_error("ball: {position: [0, 0, 0.4], velocity: [1, 0, 0]}\nschedule: {intervals: [0.3, x]}\n",
               "schedule.intervals");
  expect_error("ball: {position: [0, 0, 0.4], velocity: [1, 0, 0]}\nschedule: {intervals: [0.3, -1]}\npaddles: kinematic\n",
               "Schedule.intervals[1]");
  expect_error(kOk + "sensor: {latency: 5}\n", "StateSensorOptions.latency = 5");
  expect_error(kOk + "sensor: {seed: -3}\n", "sensor.seed");
  expect_error("ball: {position: [0, 0, 0.4], velocity: [1, 0, 0]}\nschedule: {intervals: [0.3]}\n", "robot");
  expect_error(kOk + "planner: {ball: {mass: -1}}\n", "BallParams.mass");
  expect_error(kOk + "world: {rebound: {restitution: 1.5}}\n", "rebound.restitution = 1.5");
  expect_error(kOk + "world: {rebound: {Avv: [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}}\n", "all four");
  expect_error(kOk + "planner: {impact: {orientation: sideways}}\n", "planner.impact.orientation");
  expect_error(kOk + "envelope: {tracking_error: 0}\n", "Envelope.tracking_error = 0");
  expect_error("{{{", "not valid YAML");
  EXPECT_THROW(sim::load_scenario("/nonexistent/x.yaml"), std::runtime_error);
}

TEST(Scenario, BadValuesAreRejectedAtLoad) {
  // Regression tests of the hardening review (issue 18): each was accepted before.
  expect_error("ball: {position: [.nan, 0, 0.4], velocity: [1, 0, 0]}\nschedule: {intervals: [0.3]}\npaddles: kinematic\n",
               "Scenario.ball");
  expect_error(kOk + "world: {floor_height: 10}\n", "Scenario.world.floor_height = 10");
  expect_error("name: ../../x\n" + kOk, "Scenario.name");
  expect_error("name: a/b\n" + kOk, "Scenario.name");
  // YAML type errors name the key.
  expect_error(kOk + "simulator: {log_every: [1, 2]}\n", "simulator.log_every");
  expect_error(kOk + "simulator: {dt: {a: 1}}\n", "simulator.dt");
  expect_error("ball: {position: [0, 0, 0.4], velocity: [1, 0, 0]}\nschedule: {intervals: 0.3}\n",
               "schedule.intervals");
  expect_error(kOk + "name: [1, 2]\n", "name");
  expect_error(kOk + "rest: {right: {position: yes}}\n", "rest.right.position");
}

TEST(Scenario, FilesThatAreNotScenarios) {
  const std::string dir = std::string(JUGGLER_BINARY_DIR) + "/test_scenario_files";
  std::filesystem::create_directories(dir);
  try {
    sim::load_scenario(dir);
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("is a folder"));
  }
  {
    std::ofstream f(dir + "/binary.yaml", std::ios::binary);
    const char bytes[] = {'\x7f', 'E', 'L', 'F', '\0', '\x01', '\x02'};
    f.write(bytes, sizeof bytes);
  }
  try {
    sim::load_scenario(dir + "/binary.yaml");
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("binary data"));
  }
}

TEST(Scenario, RobotDescriptionKeys) {
  const sim::Scenario s = sim::parse_scenario(
      "ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\nschedule: {intervals: [0.3]}\n"
      "robot:\n"
      "  parts: [{urdf: a.urdf, prefix: 'r_', position: [0, 0.3, 0], rpy: [0, 0, 1.5707963267948966]},\n"
      "          {urdf: /abs/b.urdf, prefix: 'l_'}]\n"
      "  paddles: {right: {frame: rp, link: r_tool0, position: [0, 0, 0.05], rpy: [0, 0, 0]}, left: {frame: lp}}\n"
      "  locked_joints: [x]\n  initial_guess: {j1: 0.5}\n  paddle_radius: 0.12\n"
      "  clik: {velocity_limit_fraction: 0.5}\n  interpolation: linear\n",
      "/base", "test.yaml");
  ASSERT_EQ(s.robot.parts.size(), 2u);
  EXPECT_EQ(s.robot.parts[0].urdf_path, "/base/a.urdf");
  EXPECT_EQ(s.robot.parts[1].urdf_path, "/abs/b.urdf");
  EXPECT_EQ(s.robot.parts[0].prefix, "r_");
  EXPECT_NEAR((s.robot.parts[0].world_T_root.linear() * Vec3::UnitX() - Vec3::UnitY()).norm(), 0.0, 1e-15);
  EXPECT_EQ(s.robot.paddles[0].link, "r_tool0");
  EXPECT_EQ(s.robot.paddles[0].link_T_paddle.translation(), Vec3(0, 0, 0.05));
  EXPECT_TRUE(s.robot.paddles[1].link.empty());
  EXPECT_EQ(s.robot.initial_guess.at(0).second, 0.5);
  EXPECT_EQ(s.world.paddle_radius[0], 0.12);  // the world's radius defaults to the robot's
  EXPECT_EQ(s.robot.clik.velocity_limit_fraction, 0.5);
  EXPECT_EQ(s.robot_paddles.interpolation, sim::JointInterpolation::kLinear);
  expect_error("ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\nschedule: {intervals: [0.3]}\n"
               "robot: {urdf: a.urdf, paddles: {right: {frame: rp, position: [0, 0, 1]}, left: {frame: lp}}}\n",
               "give the link too");
  expect_error("ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\nschedule: {intervals: [0.3]}\n"
               "robot: {urdf: a.urdf, paddles: {right: {frame: rp}}}\n",
               "robot.paddles.left");
}

TEST(Scenario, DataFilesAreFound) {
  const std::string f = sim::data_file("scenarios/case1.yaml");
  EXPECT_TRUE(std::filesystem::equivalent(f, kScenarios + "case1.yaml"));
  EXPECT_THROW(sim::data_file("scenarios/none.yaml"), std::runtime_error);
}
