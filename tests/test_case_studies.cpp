// The paper's three case studies (docs/model.md section 7) in the closed-loop simulator,
// robot in the loop (CLIK on the shipped semi-humanoid) and kinematic, from the shipped
// scenario files; the sensor noise; bit-identical outputs of two runs; honest statuses.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <juggler/sim/recorder.h>
#include <juggler/config/scenario.h>

using namespace juggler;

namespace {
sim::Scenario scenario(const char* file) {
  return sim::load_scenario(std::string(JUGGLER_SOURCE_DIR) + "/examples/scenarios/" + file);
}
void expect_no_drop(const sim::SimResult& r, int impacts) {
  EXPECT_TRUE(r.completed()) << r.message;
  EXPECT_EQ(r.drops, 0) << r.message;
  EXPECT_EQ(r.impact_count, impacts);
  for (const auto& i : r.impacts) EXPECT_EQ(i.paddle, i.planned_paddle) << "impact " << i.index;
}
std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
}  // namespace

TEST(CaseStudies, Case1RobotInTheLoop) {
  const sim::SimResult r = sim::run(scenario("case1.yaml"));
  expect_no_drop(r, 10);
  EXPECT_EQ(r.status, sim::SimStatus::kOk) << r.message;
  EXPECT_LE(r.mean_error, 1e-3);  // 20x better than the paper's ~2 cm
  EXPECT_LE(r.max_error, 3e-3);
  EXPECT_LT(r.max_tracking_error, 1e-3);
  std::printf("case1 robot: mean %.4f mm max %.4f mm\n", 1e3 * r.mean_error, 1e3 * r.max_error);
}

TEST(CaseStudies, Case2RobotInTheLoop) {
  const sim::SimResult r = sim::run(scenario("case2.yaml"));
  expect_no_drop(r, 8);
  EXPECT_LE(r.mean_error, 1e-3);
  EXPECT_LE(r.max_error, 3e-3);
  // The first flight (0.3 s) asks the left paddle for 0.3 m: the torso and neck joints
  // reach their velocity limits; CLIK saturates them and the other joints meet the task
  // (docs/timing.md). Whatever the envelope counts, the status says so, and every impact
  // is on time, on target, by the planned paddle.
  EXPECT_EQ(r.status, r.counts.total() > 0 ? sim::SimStatus::kOutOfEnvelope : sim::SimStatus::kOk);
  EXPECT_EQ(r.counts.target_impacts, 0);
  EXPECT_EQ(r.counts.timing_impacts, 0);
  EXPECT_EQ(r.counts.wrong_paddle, 0);
  std::printf("%s\n", sim::result_line("case2", r).c_str());
  // Two consecutive targets on the right side: impacts 2 and 3 by the right paddle.
  EXPECT_EQ(r.impacts[1].paddle, juggling::kRight);
  EXPECT_EQ(r.impacts[2].paddle, juggling::kRight);
  std::printf("case2 robot: mean %.4f mm max %.4f mm\n", 1e3 * r.mean_error, 1e3 * r.max_error);
}

TEST(CaseStudies, KinematicPaddlesOnlyNumerics) {
  for (const char* f : {"case1.yaml", "case2.yaml"}) {
    sim::Scenario s = scenario(f);
    s.mode = sim::PaddleMode::kKinematic;
    const sim::SimResult r = sim::run(s);
    expect_no_drop(r, s.loop.schedule.impacts());
    EXPECT_LE(r.mean_error, 1e-6) << f;  // 0.001 mm
    EXPECT_LE(r.max_error, 1e-5) << f;
  }
}

TEST(CaseStudies, Case3PaperTimingHitsEarlyAndSaysSo) {
  const sim::SimResult r = sim::run(scenario("case3_paper.yaml"));
  expect_no_drop(r, 8);
  // From impact 3 on the previous throw was planned with a 0.05 s longer flight than the
  // real one: the ball is hit 0.05 s early, centimetres short of its target.
  for (const auto& i : r.impacts) {
    if (i.index < 3) continue;
    EXPECT_NEAR(i.early_by_time, 0.05, 1e-3) << "impact " << i.index;
    EXPECT_GT(i.early_by_distance, 0.02) << "impact " << i.index;
    std::printf("case3-paper impact %d: %.3f s early, %.1f mm short of p_des\n", i.index, i.early_by_time,
                1e3 * i.early_by_distance);
  }
  EXPECT_LT(r.impacts[1].error, 3e-3);  // impact 2: the first throw used the right interval
  // Honest: the run completes, outside its envelope, with the six early hits counted.
  EXPECT_EQ(r.status, sim::SimStatus::kOutOfEnvelope);
  EXPECT_EQ(r.counts.target_impacts, 6);
  EXPECT_NE(sim::result_line("case3-paper", r).find("status=out_of_envelope"), std::string::npos);
}

TEST(CaseStudies, Case3ConsistentTimingMeetsTheCase1Bounds) {
  const sim::SimResult r = sim::run(scenario("case3_consistent.yaml"));
  expect_no_drop(r, 8);
  EXPECT_EQ(r.status, sim::SimStatus::kOk) << r.message;
  EXPECT_LE(r.mean_error, 1e-3);
  EXPECT_LE(r.max_error, 3e-3);
  for (const auto& i : r.impacts) EXPECT_NEAR(i.early_by_time, 0.0, 1e-3);
}

TEST(CaseStudies, Case1WithSensorNoiseCompletes) {
  const sim::SimResult r = sim::run(scenario("case1_noise.yaml"));
  expect_no_drop(r, 10);
  EXPECT_LT(r.max_error, 0.05);  // noise-driven errors: centimetres at most
  std::printf("case1 noise: mean %.3f mm max %.3f mm\n", 1e3 * r.mean_error, 1e3 * r.max_error);
}

TEST(CaseStudies, JointSpeedLimitsThatBindAreReported) {
  // The robot's velocity limits cut to 15 %: CLIK slows the paddles, the run leaves its
  // envelope (or drops), and the limited steps are counted.
  sim::Scenario s = scenario("case1.yaml");
  s.robot.clik.velocity_limit_fraction = 0.15;
  const sim::SimResult r = sim::run(s);
  EXPECT_NE(r.status, sim::SimStatus::kOk) << r.message;
  EXPECT_GT(r.counts.limited_steps, 0);
  EXPECT_GT(r.counts.tracking_steps, 0);
  EXPECT_LT(r.min_velocity_scale, 1.0);
  const std::string line = sim::result_line("case1", r);
  EXPECT_EQ(line.find("status=ok"), std::string::npos) << line;
  EXPECT_NE(line.find("limited_steps=" + std::to_string(r.counts.limited_steps)), std::string::npos) << line;
  std::printf("%s\n", line.c_str());
}

TEST(CaseStudies, RestPosesOutOfReachAreASetupError) {
  sim::Scenario s = scenario("case1.yaml");
  s.loop.rest[0].position.z() -= 0.6;
  try {
    sim::make_simulator(s);
    ADD_FAILURE() << "expected an error";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("out of reach"), std::string::npos) << m;
    // It names the paddle that misses (the right one was moved 0.6 m down: it ends about
    // 0.18 m away; the left one, which shares the saturated torso, by micrometres), the
    // tolerance, and the joints the solve left at a position limit.
    EXPECT_NE(m.find("the right paddle ends 0.1"), std::string::npos) << m;
    EXPECT_NE(m.find("tolerance 1e-06 m"), std::string::npos) << m;
    EXPECT_NE(m.find("at a position limit: '"), std::string::npos) << m;
  }
}

TEST(CaseStudies, TheRestToleranceIsTheAcceptanceNotTheAim) {
  // A leftover above the solve's aim (1e-10) but within the tolerance is accepted; the
  // rest configuration of a reachable pose is the same whatever the tolerance (the solve
  // aims at 1e-10 regardless), so the run's figures do not depend on it.
  sim::Scenario a = scenario("case1.yaml"), b = scenario("case1.yaml");
  b.robot.rest_tolerance.position = 1e-3;
  b.robot.rest_tolerance.orientation = 1e-3;
  const sim::SimResult ra = sim::run(a), rb = sim::run(b);
  EXPECT_EQ(ra.mean_error, rb.mean_error);
  EXPECT_EQ(ra.max_error, rb.max_error);
  sim::Scenario bad = scenario("case1.yaml");
  bad.robot.rest_tolerance.position = 0.0;
  EXPECT_THROW(sim::make_simulator(bad), std::invalid_argument);
}

TEST(CaseStudies, TwoRunsGiveBitIdenticalCsv) {
  const std::string base = std::string(JUGGLER_BINARY_DIR) + "/test_case_studies_determinism";
  std::filesystem::remove_all(base);
  const sim::Scenario s = scenario("case1_noise.yaml");  // the seeded generator too
  sim::OutputFiles f[2];
  for (int k = 0; k < 2; ++k) {
    sim::CsvRecorder csv(base + (k == 0 ? "/a" : "/b"), "case1");
    sim::run(s, &csv);
    f[k] = csv.files();
  }
  for (const auto& [x, y] : {std::pair{f[0].ball, f[1].ball}, std::pair{f[0].paddles, f[1].paddles},
                             std::pair{f[0].joints, f[1].joints}, std::pair{f[0].impacts, f[1].impacts},
                             std::pair{f[0].summary, f[1].summary}}) {
    const std::string fx = slurp(x), fy = slurp(y);
    EXPECT_GT(fx.size(), 100u) << x;
    EXPECT_EQ(fx, fy) << x << " vs " << y;
  }
  // One impact row per impact, plus the header.
  const std::string imp = slurp(f[0].impacts);
  EXPECT_EQ(std::count(imp.begin(), imp.end(), '\n'), 11);
}

TEST(CaseStudies, PublicRobotsJuggleCase1) {
  // Baxter and two UR5 arms from the public URDFs in examples/robot, paddles attached
  // by the scenario files: case 1's pattern within the envelope, mean <= 1 mm, max <= 3 mm.
  for (const char* f : {"baxter_case1.yaml", "dual_ur5_case1.yaml"}) {
    const sim::Scenario s = scenario(f);
    const sim::SimResult r = sim::run(s);
    expect_no_drop(r, 10);
    EXPECT_EQ(r.status, sim::SimStatus::kOk) << f << ": " << r.message;
    EXPECT_LE(r.mean_error, 1e-3) << f;
    EXPECT_LE(r.max_error, 3e-3) << f;
    std::printf("%s\n", sim::result_line(s.name, r).c_str());
  }
}

TEST(CaseStudies, AMismatchedWorldIsReportedHonestly) {
  // True drag +20 %, true restitution -10 %: the plans miss by centimetres and the ball is
  // eventually dropped; the status says so, never ok.
  const sim::Scenario s = scenario("case1_mismatch.yaml");
  EXPECT_NEAR(s.world.ball.kd(), 1.2 * s.planner.ball.kd(), 1e-15);
  EXPECT_EQ(s.world.rebound[0].restitution, 0.72);
  const sim::SimResult r = sim::run(s);
  EXPECT_NE(r.status, sim::SimStatus::kOk) << r.message;
  EXPECT_GT(r.mean_error, 0.01);
  EXPECT_EQ(r.counts.target_impacts + r.drops > 0, true);
  std::printf("%s\n  %s\n", sim::result_line(s.name, r).c_str(), r.message.c_str());
}
