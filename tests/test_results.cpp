// The figures a run reports without code (include/juggler/sim/result.h: result_detail,
// result_detail_line): the p95 error, the identified model, the timing decisions and the
// joint that binds in each infeasible plan.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <juggler/replay/outputs.h>
#include <juggler/sim/result.h>
#include <juggler/config/scenario.h>

using namespace juggler;

namespace {

/// The number after " key=" in a RESULT line (NaN when absent).
double field(const std::string& line, const std::string& key) {
  const std::size_t at = line.find(" " + key + "=");
  if (at == std::string::npos) return std::nan("");
  return std::stod(line.substr(at + key.size() + 2));
}

sim::Scenario shipped(const std::string& name) {
  return sim::load_scenario(std::string(JUGGLER_SOURCE_DIR) + "/examples/scenarios/" + name);
}

}  // namespace

TEST(ResultDetail, P95IsNumpysQuantileOfEveryError) {
  // Errors 1 .. 20 mm: numpy's default (type 7) 95th percentile sits at rank 0.95 * 19 =
  // 18.05, between 19 and 20 mm: 19.05 mm.
  sim::SimResult r;
  for (int i = 20; i >= 1; --i) {
    r.errors.push_back(1e-3 * i);
    r.error_windows.add(1e-3 * i);
  }
  EXPECT_NEAR(sim::result_detail(r).p95_error, 19.05e-3, 1e-12);
  EXPECT_TRUE(sim::result_detail(r).p95_exact);
  EXPECT_NEAR(field(sim::result_detail_line("x", r), "p95_error_mm"), 19.05, 1e-4);
  // Only the last 5 kept (keep_impacts): the whole-run histogram's order statistic
  // x_(round(0.95 * 19)) = 19 mm, within its 1.16 % (docs/soak.md).
  r.errors.erase(r.errors.begin(), r.errors.end() - 5);
  EXPECT_FALSE(sim::result_detail(r).p95_exact);
  EXPECT_NEAR(sim::result_detail(r).p95_error, 19e-3, 0.0116 * 19e-3);
  // Without identification or timing: said, not made up.
  const std::string line = sim::result_detail_line("x", r);
  EXPECT_NE(line.find("identification=off"), std::string::npos) << line;
  EXPECT_NE(line.find("intervals=0 "), std::string::npos) << line;
  EXPECT_NE(line.find("binding_joints=none"), std::string::npos) << line;
  EXPECT_EQ(line.find("kd="), std::string::npos) << line;
}

TEST(ResultDetail, InfeasibleBaxterPlansNameTheJointThatBinds) {
  // Fixed case 3 on Baxter (docs/timing.md): the last plans are beyond the limits, a joint
  // run at its speed limit (the preview models CLIK's velocity bounds, so the ratio it
  // reports is that joint's, at 1 of its limit); the detail names each, as the decisions do.
  sim::Scenario s = shipped("baxter_case3_fixed.yaml");
  s.output_dir.clear();
  const sim::RunOutputs out = sim::run_with_outputs(s);
  const sim::SimResult& r = out.result;
  const sim::ResultDetail d = sim::result_detail(r);
  ASSERT_EQ(d.binding.size(), static_cast<std::size_t>(r.counts.infeasible_plans));
  ASSERT_GE(d.binding.size(), 1u);
  int first_infeasible = 0;
  for (const sim::ImpactOutcome& o : r.impacts)
    if (first_infeasible == 0 && o.timing.status == juggling::IntervalStatus::kInfeasible) first_infeasible = o.index;
  EXPECT_EQ(d.binding[0].impact, first_infeasible);
  for (const sim::BindingJoint& b : d.binding) {
    ASSERT_GE(b.joint, 0);
    ASSERT_LT(static_cast<std::size_t>(b.joint), out.joint_names.size());
    EXPECT_EQ(b.limit, juggling::BindingLimit::kJointSpeed);
    EXPECT_GE(b.ratio, 1.0 - 1e-9) << "impact " << b.impact;
    const sim::ImpactOutcome& o = r.impacts[static_cast<std::size_t>(b.impact - 1)];
    EXPECT_EQ(o.timing.speed_joint, b.joint);
    EXPECT_EQ(o.timing.joint_speed_ratio, b.ratio);
  }
  EXPECT_GT(r.counts.limited_steps, 0);  // the robot really ran at its limits
  EXPECT_EQ(d.timing.decisions, 8);
  EXPECT_EQ(d.timing.fixed, 8);
  EXPECT_EQ(d.timing.infeasible, r.counts.infeasible_plans);
  const std::string line = sim::result_detail_line(s.name, r, out.joint_names);
  EXPECT_NE(line.find("binding_joints=" + std::to_string(d.binding[0].impact) + ":" +
                      out.joint_names[static_cast<std::size_t>(d.binding[0].joint)] + ":speed:"),
            std::string::npos)
      << line;
}

TEST(ResultDetail, IdentifiedModelMatchesTheMismatchedWorld) {
  // The mismatch soak (docs/identification.md): the world's drag is 1.2 x the planner's
  // and its restitution 0.72. After 60 impacts the estimates lie within 3 sd of the truth.
  sim::Scenario s = shipped("soak_mismatch_camera.yaml");
  s.output_dir.clear();
  sim::set_impacts(s, 60);
  const sim::SimResult r = sim::run(s);
  ASSERT_TRUE(r.completed()) << r.message;
  const sim::ResultDetail d = sim::result_detail(r);
  ASSERT_TRUE(d.identifying);
  const estimation::ModelEstimate& m = d.identification;
  ASSERT_TRUE(m.drag.identified && m.restitution.identified);
  const double kd_true = s.world.ball.kd();
  EXPECT_NEAR(kd_true, 1.2 * s.planner.ball.kd(), 1e-12);
  EXPECT_NEAR(m.drag.value, kd_true, 3.0 * m.drag.sd);
  EXPECT_NEAR(m.restitution.value, 0.72, 3.0 * m.restitution.sd);
  const std::string line = sim::result_detail_line(s.name, r);
  EXPECT_NEAR(field(line, "kd"), m.drag.value, 1e-5 * m.drag.value) << line;
  EXPECT_NEAR(field(line, "kd_sd"), m.drag.sd, 1e-2 * m.drag.sd) << line;
  EXPECT_NEAR(field(line, "e"), m.restitution.value, 1e-5) << line;
  EXPECT_NEAR(field(line, "e_sd"), m.restitution.sd, 1e-2 * m.restitution.sd) << line;
  EXPECT_NE(line.find("identified=kd,e"), std::string::npos) << line;
}
