// A user's program built against the installed (or build-tree) package: it links every
// part (the maths, the per-impact solver, the compiled robot, loop and scenario
// libraries) and checks a figure from each, so a broken export (a missing include path,
// library or dependency) fails this test.
#include <cmath>
#include <cstdio>
#include <cstring>

#include <juggler/batting/impact_solver.h>
#include <juggler/juggling/juggler.h>
#include <juggler/robot/urdf_loader.h>
#include <juggler/config/scenario.h>

#include <juggler/core/version.h>

int main() {
  using namespace juggler;
  // The per-impact computation: the first impact of case 1 (independent reference value of v+).
  auto solver = batting::make_default_impact_solver();
  batting::ImpactPlan plan;
  solver.solve(ball::BallState(Vec3(0.25, 0.0, 0.4), Vec3(1.65, -0.2, 0.05)), 0.3, 0.5, Vec3::Zero(), plan);
  const double dv = (plan.v_plus - Vec3(-1.550312, 0.123286, 2.549615)).cwiseAbs().maxCoeff();
  // Compiled robot library (KDL, urdfdom): a one-joint URDF.
  const robot::RobotDescription d = robot::load_urdf_string(
      "<robot name='r'><link name='a'/><link name='b'/>"
      "<joint name='j' type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/>"
      "<limit lower='-1' upper='1' effort='1' velocity='1'/></joint></robot>");
  // Compiled scenario and simulator libraries (yaml-cpp): two impacts with kinematic
  // paddles, which land where the plan says (below 1e-6 m).
  const sim::Scenario s = sim::parse_scenario(
      "name: t\nball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\n"
      "schedule: {intervals: [0.3, 0.5], rule: previous_impact, first_target: [0, 0, 0]}\npaddles: kinematic\n");
  const sim::SimResult r = sim::run(s);
  std::printf("juggler %s consumer: |v+ - reference| = %.1e, joints %u, %s\n", version(), dv, d.tree.getNrOfJoints(),
              sim::result_line(s.name, r).c_str());
  // The library's version is the package's (jugglerConfigVersion.cmake, passed in by CMake).
  const bool version_ok = std::strcmp(version(), JUGGLER_PACKAGE_VERSION) == 0;
  if (!version_ok) std::printf("version() = %s, package version %s\n", version(), JUGGLER_PACKAGE_VERSION);
  return (version_ok && batting::usable(plan.status) && dv < 1e-6 && d.tree.getNrOfJoints() == 1 &&
          r.status == sim::SimStatus::kOk && r.impact_count == 2 && r.max_error < 1e-6)
             ? 0
             : 1;
}
