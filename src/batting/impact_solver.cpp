// The default impact solver, compiled once (impact_solver.h declares it `extern template`).
#include <juggler/batting/impact_solver.h>

namespace juggler::batting {

template class ImpactSolver<ball::FlightModel<>, ball::ReboundModel>;

ImpactSolver<> make_default_impact_solver(const ImpactOptions& options, const ball::BallParams& ball) {
  return ImpactSolver<>(ball::make_flight_model(ball), ball::elastic_racket(1.9e-3, 0.8, ball), ball, options);
}

}  // namespace juggler::batting
