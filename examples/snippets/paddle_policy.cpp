// A paddle policy of your own (docs/architecture.md, "Compose your own"): the left paddle
// first, then alternate, whatever the geometry. Case 1 with kinematic paddles; prints the
// paddle that took each impact.
#include <array>
#include <cstdio>
#include <memory>

#include <juggler/juggling/juggler.h>
#include <juggler/config/scenario.h>
#include <juggler/sim/simulator.h>
using namespace juggler;

struct AlternatePaddles {   // left first, then alternate, whatever the geometry
  int choose(int, const batting::ImpactPlan&, const std::array<planning::MotionState, 2>&,
             int last_paddle) const {
    return last_paddle == juggling::kLeft ? juggling::kRight : juggling::kLeft;
  }
};

int main() {
  sim::Scenario s = sim::load_scenario(sim::data_file("scenarios/case1.yaml"));
  const juggling::JugglerConfig& config = s.loop;
  using Loop = juggling::BasicJuggler<batting::ImpactSolver<>, juggling::MinAccelPlanner, AlternatePaddles>;
  auto loop = std::make_unique<Loop>(config, batting::make_default_impact_solver(), juggling::MinAccelPlanner(),
                                     AlternatePaddles());
  sim::Simulator simulator(sim::make_world(s), std::move(loop), std::make_unique<sim::KinematicPaddles>(),
                           sim::make_sensor(s), s.options);
  const sim::SimResult r = simulator.run(s.initial);
  std::printf("paddles:");
  for (const sim::ImpactOutcome& o : r.impacts) std::printf(" %s", juggling::paddle_name(o.paddle));
  std::printf("\n%s\n", sim::result_line("alternate", r).c_str());
  return 0;
}
