// Your own flight model through the whole loop (docs/architecture.md, "Composition"): a
// drag that grows with speed, planned with by the impact solver (the template
// instantiated here, in your file) and flown by the simulated world. Case 1 with
// kinematic paddles: planner and world agree, so the errors are the numerics' only.
#include <cstdio>
#include <memory>

#include <juggler/batting/impact_solver.h>
#include <juggler/juggling/juggler.h>
#include <juggler/config/scenario.h>
#include <juggler/sim/simulator.h>

struct SpeedDrag {  // k_d(v) = k0 (1 + |v| / 10 m/s)
  double k0;
  template <typename V, typename W>
  auto operator()(const V& v, const W&) const {
    using std::sqrt;
    return k0 * (1.0 + sqrt(v.squaredNorm() + 1e-12) / 10.0);
  }
};
struct NoLift {
  template <typename V, typename W>
  auto operator()(const V&, const W&) const {
    return typename V::Scalar(0.0);
  }
};

int main() {
  using namespace juggler;
  sim::Scenario s = sim::load_scenario(sim::data_file("scenarios/case1.yaml"));
  s.mode = sim::PaddleMode::kKinematic;
  s.output_dir.clear();
  const ball::BallParams ball = s.planner.ball;
  const auto model = ball::make_flight_model(SpeedDrag{ball.kd()}, NoLift{});
  const auto rubber = ball::elastic_racket(s.planner.rebound.k_p, s.planner.rebound.restitution, ball);
  batting::ImpactSolver<std::decay_t<decltype(model)>> solver(model, rubber, ball);
  auto loop = std::make_unique<juggling::BasicJuggler<decltype(solver)>>(s.loop, solver);
  sim::World world = sim::make_world(s);       // the truth: the scenario's world...
  world.flight = sim::make_true_flight(model);  // ...flown with your model
  sim::Simulator simulator(world, std::move(loop), sim::make_paddles(s), sim::make_sensor(s), s.options);
  const sim::SimResult r = simulator.run(s.initial, nullptr, "own_model");
  std::printf("%s\n", sim::result_line("own_model", r).c_str());
  return sim::is_ok(r.status) ? 0 : 1;
}
