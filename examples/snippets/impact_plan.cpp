// The per-impact computation from your code: case 1's first impact (docs/model.md
// section 3), planned from the ball's state at t = 0. Prints the throw's v+.
#include <cstdio>

#include <juggler/batting/impact_solver.h>

int main() {
  using namespace juggler;
  auto solver = batting::make_default_impact_solver();  // setup: may throw
  const ball::BallState measured(Vec3(0.25, 0.0, 0.4), Vec3(1.65, -0.2, 0.05));  // case 1's ball
  const Vec3 target = Vec3::Zero();                      // p_des of the throw
  batting::ImpactPlan plan;
  solver.solve(measured, /*dt_in=*/0.3, /*dt_out=*/0.5, target, plan);  // never throws
  if (!batting::usable(plan.status)) return 1;
  // plan.world_R_paddle, plan.world_v_paddle: the paddle at the impact instant
  std::printf("v_plus = (%.6f, %.6f, %.6f) m/s\n", plan.v_plus.x(), plan.v_plus.y(), plan.v_plus.z());
  return 0;
}
