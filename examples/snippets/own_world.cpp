// A flight model and a rubber of your own, for the planner and for the world
// (docs/architecture.md, "Compose your own"). The world here is the planner's own model;
// set `mismatch` to 1.2 for a world whose drag is 20 % above the planner's.
#include <cstdio>
#include <memory>

#include <juggler/juggling/juggler.h>
#include <juggler/sim/simulator.h>
using namespace juggler;

int main() {
  const double mismatch = 1.0;                                  // the world's drag / the planner's
  ball::BallParams bp;                                          // mass, radius (contact, placement)
  auto model = ball::make_flight_model(                         // k_d(v, w), k_l(v, w): generic
      [](const auto& v, const auto&) { return 0.12 + 0.002 * v.norm(); },   // lambdas, so Jets work
      [](const auto&, const auto&) { return 5.7e-3; });
  Mat3 Avv = Mat3(Vec3(0.3, 0.3, -0.78).asDiagonal());          // an identified rubber
  ball::ReboundModel rubber = ball::ReboundModel::from_matrices(Avv, Mat3::Zero(), Mat3::Zero(),
                                                                Mat3::Identity());
  batting::ImpactSolver<decltype(model)> solver(model, rubber, bp);   // the planner's model

  juggling::JugglerConfig config;                               // case 1
  config.schedule.intervals = {0.3, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5};
  auto loop = std::make_unique<juggling::BasicJuggler<decltype(solver)>>(config, solver);

  sim::World world = sim::matching_world(bp);                   // the truth
  world.flight = sim::make_true_flight(ball::make_flight_model(
      [mismatch](const auto& v, const auto&) { return mismatch * (0.12 + 0.002 * v.norm()); },
      [](const auto&, const auto&) { return 5.7e-3; }));
  world.rebound = sim::make_true_rebound(rubber);
  sim::Simulator simulator(std::move(world), std::move(loop), std::make_unique<sim::KinematicPaddles>(),
                           std::make_unique<sim::StateSensor>(sim::StateSensorOptions()), sim::SimOptions());
  sim::SimResult r = simulator.run(ball::BallState(Vec3(0.25, 0, 0.4), Vec3(1.65, -0.2, 0.05)));
  std::puts(sim::result_line("mine", r).c_str());
  return 0;
}
