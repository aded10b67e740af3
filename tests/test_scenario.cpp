// The YAML scenario loader: the shipped files against the case-study table of
// docs/model.md section 7 (typed in here), every key's errors naming the file and the
// key, values validated at load (NaN ball, a floor above the ball, escaping names, type
// errors), paths relative to the scenario file, the planner/world split.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <juggler/robot/juggling_robot.h>
#include <juggler/config/scenario.h>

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
               "schedule.intervals[1] = -1: expected a number in (0.05, 5] s");
  expect_error(kOk + "sensor: {latency: 5}\n", "sensor.latency = 5: expected a number in [0, 0.2] s");
  expect_error(kOk + "sensor: {seed: -3}\n", "sensor.seed");
  expect_error("ball: {position: [0, 0, 0.4], velocity: [1, 0, 0]}\nschedule: {intervals: [0.3]}\n", "robot");
  expect_error(kOk + "planner: {ball: {mass: -1}}\n", "planner.ball.mass = -1: expected a number in (0, 10] kg");
  expect_error(kOk + "world: {rebound: {restitution: 1.5}}\n", "rebound.restitution = 1.5");
  expect_error(kOk + "world: {rebound: {Avv: [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}}\n", "all four");
  expect_error(kOk + "planner: {impact: {orientation: sideways}}\n", "planner.impact.orientation");
  expect_error(kOk + "envelope: {tracking_error: 0}\n", "envelope.tracking_error = 0: expected a number in (0, 100] m");
  expect_error("{{{", "not valid YAML");
  EXPECT_THROW(sim::load_scenario("/nonexistent/x.yaml"), std::runtime_error);
}

TEST(Scenario, BadValuesAreRejectedAtLoad) {
  // Regression tests of the hardening review (docs/bad_input.md): each was accepted before.
  expect_error("ball: {position: [.nan, 0, 0.4], velocity: [1, 0, 0]}\nschedule: {intervals: [0.3]}\npaddles: kinematic\n",
               "ball.position = .nan: expected a number in [-100, 100] m");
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

// ---- the hardening of docs/bad_input.md ----------------------------------------------
TEST(Scenario, DuplicateKeysAndSecondDocumentsAreRefused) {
  expect_error(kOk + "name: a\nname: b\n", "name: duplicate key");
  expect_error(kOk + "planner: {ball: {mass: 0.003, radius: 0.02, mass: 0.004}}\n", "planner.ball.mass: duplicate key");
  expect_error(kOk + "---\nname: other\n", "a second YAML document");
  expect_error(kOk + "---\n", "a second YAML document");
  EXPECT_NO_THROW(sim::parse_scenario("---\n" + kOk, ".", "test.yaml"));  // one document, explicit start
}

TEST(Scenario, LimitsOfSizeAndNodes) {
  // Over 1 MiB: refused before parsing.
  expect_error(kOk + "# " + std::string(1u << 20, 'x') + "\n", "larger than 1048576 bytes");
  // 100,001 nodes in 200 kB: refused by the pre-scan (no node is built).
  std::string list = "targets: [0";
  for (int i = 0; i < 100000; ++i) list += ",0";
  expect_error(kOk + list + "]\n", "more than 100000 YAML nodes");
  // Aliases expanded (a "billion laughs"): refused by the walk, in bounded time.
  std::string laughs = "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n";
  const char* names[] = {"a", "b", "c", "d", "e", "f"};
  for (int k = 1; k < 6; ++k) {
    laughs += std::string(names[k]) + ": &" + names[k] + " [";
    for (int i = 0; i < 10; ++i) laughs += std::string(i ? ", " : "") + "*" + names[k - 1];
    laughs += "]\n";
  }
  expect_error(kOk + laughs, "more than 100000 YAML nodes with aliases expanded");
}

TEST(Scenario, NamesWithControlCharactersAreRefused) {
  expect_error("name: \"case\\tone\"\n" + kOk, "name: 'case\\x09one': control characters");
  expect_error(kOk + "\"a\\nb\": 1\n", "a\\x0ab: a key with control characters");
  const std::string robot =
      "ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\nschedule: {intervals: [0.3]}\n"
      "robot: {urdf: a.urdf, paddles: {right: {frame: rp}, left: {frame: lp}}, ";
  expect_error(robot + "locked_joints: [\"x\\ny\"]}\n", "robot.locked_joints: 'x\\x0ay': control characters");
  expect_error(robot + "initial_guess: {\"j\\r1\": 0}}\n", "robot.initial_guess.j\\x0d1: a key with control characters");
  expect_error("ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\nschedule: {intervals: [0.3]}\n"
               "robot: {parts: [{urdf: a.urdf, prefix: \"r\\x1b\"}], paddles: {right: {frame: rp}, left: {frame: lp}}}\n",
               "robot.parts[0].prefix");
  expect_error("ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\nschedule: {intervals: [0.3]}\n"
               "robot: {urdf: a.urdf, paddles: {right: {frame: rp, link: \"l\\x7f\"}, left: {frame: lp}}}\n",
               "robot.paddles.right.link");
}

TEST(Scenario, EveryNumberHasARange) {
  // An apex is a height above the floor (world z of the ball centre).
  const std::string pattern = "ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\npaddles: kinematic\n"
                              "timing: {mode: chosen}\npattern: {throws: [{hand: right, apex: ";
  EXPECT_NO_THROW(sim::parse_scenario(pattern + "0.6}, {hand: left, apex: 0.6}]}\n", ".", "test.yaml"));
  expect_error(pattern + "-1}]}\n", "Scenario.pattern.throws[0].apex = -1: expected a height above the floor");
  expect_error(pattern + "1e9}]}\n", "pattern.throws[0].apex = 1e9: expected a number in [-100, 100] m");
  // Rest poses: in the world's range, and within 3 m of the initial ball (kinematic too).
  expect_error(kOk + "rest: {right: {position: [1e9, 0, 0]}}\n", "rest.right.position = 1e9: expected a number in [-100, 100] m");
  expect_error(kOk + "rest: {left: {position: [50, 0, 0]}}\n", "Scenario.rest.left.position: is 49.75");
  EXPECT_NO_THROW(sim::parse_scenario(kOk + "rest: {left: {position: [2.5, 0, 0.4]}}\n", ".", "test.yaml"));
  // Degrees where radians are expected: out of [-7, 7] rad.
  expect_error(kOk + "rest: {right: {rpy: [0, 0, 90]}}\n", "rest.right.rpy = 90: expected a number in [-7, 7] rad");
  // Counts, integers, lists, pairs, per-joint values.
  expect_error(kOk + "simulator: {log_every: -1}\n", "simulator.log_every = -1: expected an integer in [0, 1000000]");
  expect_error("ball: {position: [0, 0, 0.4], velocity: [1, 0, 0]}\nschedule: {intervals: [0.3], repeat: 2000000}\n"
               "paddles: kinematic\n",
               "schedule.repeat = 2000000: expected an integer in [1, 1000000] impacts");
  expect_error(kOk + "timing: {range: [0.3, 9]}\n", "timing.range = 9: expected a number in (0.05, 5] s");
  expect_error(kOk + "limits: {velocity: {j1: -2}}\n", "limits.velocity.j1 = -2: expected a number in (0, 1000]");
  expect_error(kOk + "world: {paddle_radius: [0.15, 3]}\n", "world.paddle_radius = 3");
  expect_error(kOk + "world: {ball: {drag_scale: -1}}\n", "world.ball.drag_scale = -1");
  expect_error(kOk + "sensor: {kind: camera, noise_sigma: [0.001, 0.001, 1]}\n", "sensor.noise_sigma = 1");
}

// ---- the key reference (docs/scenario_keys.md) ------------------------------------------
namespace {
const std::string kKeysFile = std::string(JUGGLER_SOURCE_DIR) + "/docs/scenario_keys.md";

/// A documented key: its section (YAML path of the mapping), the section's variant, the
/// key, its type and range columns.
struct DocKey {
  std::string section, variant, key, type, range;
};

std::vector<DocKey> documented_keys(const std::string& md) {
  std::vector<DocKey> out;
  std::istringstream in(md);
  std::string line, section, variant;
  const auto cells = [](const std::string& l) {
    std::vector<std::string> c;
    std::string cur;
    for (std::size_t i = 1; i < l.size(); ++i) {
      if (l[i] == '|') {
        const auto b = cur.find_first_not_of(' '), e = cur.find_last_not_of(' ');
        c.push_back(b == std::string::npos ? "" : cur.substr(b, e - b + 1));
        cur.clear();
      } else {
        cur += l[i];
      }
    }
    return c;
  };
  while (std::getline(in, line)) {
    if (line.rfind("## `", 0) == 0) {
      const std::size_t close = line.find('`', 4);
      section = line.substr(4, close - 4);
      if (section == "(top level)") section.clear();
      const std::size_t paren = line.find(" (", close);
      variant = paren == std::string::npos ? "" : line.substr(paren + 2, line.size() - paren - 3);
    } else if (line.rfind("| `", 0) == 0) {
      const std::vector<std::string> c = cells(line);
      if (c.size() < 5) continue;
      out.push_back({section, variant, c[0].substr(1, c[0].size() - 2), c[1], c[2]});
    }
  }
  return out;
}

/// A YAML mapping built by paths (flow style); a list segment "x[]" holds one element.
struct Tree {
  std::string scalar;  // a leaf when non-empty
  bool list = false;
  std::vector<std::pair<std::string, Tree>> map;
  Tree& at(const std::string& k) {
    for (auto& kv : map)
      if (kv.first == k) return kv.second;
    map.emplace_back(k, Tree{});
    return map.back().second;
  }
  void erase(const std::string& k) {
    for (auto it = map.begin(); it != map.end(); ++it)
      if (it->first == k) return (void)map.erase(it);
  }
  std::string text() const {
    if (!scalar.empty()) return scalar;
    std::string s = "{";
    for (std::size_t i = 0; i < map.size(); ++i) s += (i ? ", " : "") + map[i].first + ": " + map[i].second.text();
    s += "}";
    return list ? "[" + s + "]" : s;
  }
};

/// The node of a section path ("pattern.throws[].interval"), made on the way.
Tree& section_node(Tree& root, const std::string& section) {
  Tree* t = &root;
  std::stringstream ss(section);
  std::string seg;
  while (!section.empty() && std::getline(ss, seg, '.')) {
    const bool list = seg.size() > 2 && seg.compare(seg.size() - 2, 2, "[]") == 0;
    t = &t->at(list ? seg.substr(0, seg.size() - 2) : seg);
    t->scalar.clear();
    t->list = t->list || list;
  }
  return *t;
}

/// A scenario with the scaffolding `section` needs, and the error path of its key `key`.
Tree scaffold(const DocKey& k) {
  Tree root;
  root.at("ball").scalar = "{position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}";
  root.at("paddles").scalar = "kinematic";
  if (k.section.rfind("pattern", 0) == 0) {
    section_node(root, "pattern.throws[]").at("interval").scalar = "0.5";
  } else {
    root.at("schedule").scalar = "{intervals: [0.3, 0.5]}";
  }
  if (k.section.rfind("robot", 0) == 0) {
    Tree& r = root.at("robot");
    if (k.section.rfind("robot.parts[]", 0) == 0) section_node(root, "robot.parts[]").at("urdf").scalar = "a.urdf";
    else r.at("urdf").scalar = "a.urdf";
    r.at("paddles").scalar = "{right: {frame: rp}, left: {frame: lp}}";
    if (k.section.rfind("robot.paddles.", 0) == 0) {
      Tree& p = section_node(root, "robot.paddles");
      p.scalar.clear();
      p.at("right").scalar = "{frame: rp}";
      p.at("left").scalar = "{frame: lp}";
    }
    if (k.section == "robot.gaze") section_node(root, "robot.gaze").at("frame").scalar = "g";
  }
  if (k.section.rfind("sensor", 0) == 0)
    section_node(root, "sensor").at("kind").scalar = k.variant == "kind: state" ? "state" : "camera";
  return root;
}

/// A value of the documented type and range.
std::string sample_value(const DocKey& k) {
  double v = 1.0;
  if (!k.range.empty()) {
    const double lo = std::strtod(k.range.c_str() + 1, nullptr);
    const std::string hi_text = k.range.substr(k.range.find(", ") + 2);
    const double hi = hi_text.rfind("inf", 0) == 0 ? lo + 2.0 : std::strtod(hi_text.c_str(), nullptr);
    v = k.range[0] == '[' ? lo : 0.5 * (lo + hi);
    if (k.type == "integer") v = std::ceil(v);
  }
  std::ostringstream o;
  o.precision(17);
  o << v;
  const std::string x = o.str();
  if (k.type == "true/false") return "true";
  if (k.type == "text") return "a.urdf";
  if (k.type.rfind("one of: ", 0) == 0) return k.type.substr(8, k.type.find(',') == std::string::npos ? std::string::npos : k.type.find(',') - 8);
  if (k.type == "[x, y, z]") return "[" + x + ", " + x + ", " + x + "]";
  if (k.type == "[lo, hi]") {
    std::ostringstream h;
    h.precision(17);
    h << v * 1.001 + 1e-9;
    return "[" + x + ", " + h.str() + "]";
  }
  if (k.type == "3x3 rows") return "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]";
  if (k.type == "list of numbers") return "[0.5]";
  if (k.type == "mapping") return "{}";
  if (k.type == "list") return "[]";
  return x;
}

std::string error_of(const std::string& yaml) {
  try {
    sim::parse_scenario(yaml, ".", "keys.yaml");
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ScenarioKeys, TheReferenceIsCurrent) {
  const std::string generated = sim::scenario_key_reference();
  if (const char* w = std::getenv("JUGGLER_WRITE_KEYS"); w && std::string(w) == "1") {
    std::ofstream(kKeysFile, std::ios::binary) << generated;
  }
  std::ifstream f(kKeysFile, std::ios::binary);
  ASSERT_TRUE(f) << kKeysFile << " is missing: regenerate it with\n"
                 << "  JUGGLER_WRITE_KEYS=1 build/tests/test_scenario --gtest_filter='ScenarioKeys.*'";
  std::stringstream committed;
  committed << f.rdbuf();
  EXPECT_TRUE(committed.str() == generated)
      << "docs/scenario_keys.md is stale (the schema tables of src/config/scenario_schema.cpp changed): regenerate it with\n"
      << "  JUGGLER_WRITE_KEYS=1 build/tests/test_scenario --gtest_filter='ScenarioKeys.*'";
}

TEST(ScenarioKeys, EveryDocumentedKeyIsAcceptedAndNoOther) {
  std::ifstream f(kKeysFile, std::ios::binary);
  ASSERT_TRUE(f);
  std::stringstream md;
  md << f.rdbuf();
  const std::vector<DocKey> keys = documented_keys(md.str());
  ASSERT_GT(keys.size(), 200u);  // the parser's keys, all of them (a count to notice a lost section)
  std::set<std::string> sections_checked;
  for (const DocKey& k : keys) {
    // The documented key, with a value of its type and range: no "unknown key".
    const std::string key = k.key == "<joint>" ? "j1" : k.key;
    std::string path = k.section.empty() ? key : k.section + "." + key;
    for (std::size_t p; (p = path.find("[]")) != std::string::npos;) path.replace(p, 2, "[0]");
    Tree t = scaffold(k);
    if (k.section.empty()) t.erase(key);
    section_node(t, k.section).at(key).scalar = sample_value(k);
    if (k.section.empty() && key == "pattern") t.erase("schedule");
    if (k.section.empty() && key == "schedule") t.erase("pattern");
    std::string yaml;
    for (const auto& kv : t.map) yaml += kv.first + ": " + kv.second.text() + "\n";
    const std::string e = error_of(yaml);
    EXPECT_EQ(e.find(path + ": unknown key"), std::string::npos) << path << " is documented but refused:\n" << yaml << e;
    // An undocumented key at the same place: refused, naming it (each section once).
    if (k.key == "<joint>" || !sections_checked.insert(k.section + "|" + k.variant).second) continue;
    Tree u = scaffold(k);
    section_node(u, k.section).at("zz_undocumented").scalar = "1";
    std::string uyaml;
    for (const auto& kv : u.map) uyaml += kv.first + ": " + kv.second.text() + "\n";
    std::string upath = k.section.empty() ? "zz_undocumented" : k.section + ".zz_undocumented";
    for (std::size_t p; (p = upath.find("[]")) != std::string::npos;) upath.replace(p, 2, "[0]");
    EXPECT_NE(error_of(uyaml).find(upath + ": unknown key"), std::string::npos)
        << upath << " is not documented but accepted:\n" << uyaml << error_of(uyaml);
  }
  EXPECT_EQ(sections_checked.size(), 41u);  // every section without <joint> keys (docs/scenario_keys.md)
}

TEST(Scenario, StrictUrdfIsTheScenariosChoice) {
  // pr2.urdf has placeholder inertias that break the triangle inequality: refused by the
  // default strict loading, naming the link and the key that accepts it; loaded with
  // robot.strict_urdf: false (the kinematics are the file's either way).
  const std::string head =
      "ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\nschedule: {intervals: [0.3]}\n"
      "robot:\n  urdf: " + std::string(JUGGLER_ROBOT_DIR) + "/pr2.urdf\n"
      "  paddles: {right: {frame: r_gripper_palm_link}, left: {frame: l_gripper_palm_link}}\n";
  const sim::Scenario strict = sim::parse_scenario(head, ".", "pr2.yaml");
  ASSERT_EQ(strict.robot.parts.size(), 1u);
  EXPECT_TRUE(strict.robot.parts[0].strict_urdf);
  try {
    robot::assemble_robot(strict.robot.parts);
    ADD_FAILURE() << "pr2.urdf loaded strictly";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("triangle inequality"));
    EXPECT_THAT(e.what(), HasSubstr("robot.strict_urdf: false"));
  }
  const sim::Scenario lenient = sim::parse_scenario(head + "  strict_urdf: false\n", ".", "pr2.yaml");
  EXPECT_FALSE(lenient.robot.parts[0].strict_urdf);
  const robot::RobotDescription d = robot::assemble_robot(lenient.robot.parts);
  EXPECT_EQ(d.joints.size(), 30u);  // pr2.urdf's 25 revolute, 4 continuous and 1 prismatic joints (counted in the XML)
  expect_error(kOk + "robot: {parts: [{urdf: a.urdf}], strict_urdf: false, paddles: {right: {frame: a}, left: {frame: b}}}\n",
               "strict_urdf");
}

TEST(ScenarioWarnings, RpyThatLooksLikeDegreesIsWarnedAbout) {
  auto warnings = [](const std::string& rpy) {
    return sim::parse_scenario(kOk + "rest:\n  right: {position: [0, 0, -0.1], rpy: " + rpy + "}\n", ".", "test.yaml")
        .warnings;
  };
  // Radians: no warning (a half turn, a quarter turn, small whole numbers of radians).
  EXPECT_TRUE(warnings("[3.141592653589793, 0, 0]").empty());
  EXPECT_TRUE(warnings("[0, 0, -1.5707963267948966]").empty());
  EXPECT_TRUE(warnings("[0, 1, 0]").empty());
  // Beyond 2 pi (the schema refuses |angle| > 7 outright), or whole numbers like degrees.
  const std::vector<std::string> w = warnings("[0, 0, 6.5]");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_THAT(w[0], HasSubstr("rest.right.rpy"));
  EXPECT_THAT(w[0], HasSubstr("looks like degrees"));
  EXPECT_EQ(warnings("[0, 5, 0]").size(), 1u);
  EXPECT_EQ(warnings("[2, 0, 3]").size(), 1u);
  EXPECT_THROW(warnings("[0, 0, 90]"), std::invalid_argument);
  // Every shipped scenario parses without a warning.
  for (const auto& e : std::filesystem::directory_iterator(kScenarios)) {
    if (e.path().extension() == ".yaml") {
      EXPECT_TRUE(sim::load_scenario(e.path().string()).warnings.empty()) << e.path();
    }
  }
}
