// The RK4 flights in double of the default model (ball::FlightModel<>,
// constant coefficients), compiled once: the header declares these instantiations
// `extern template`, so a consumer's call links them instead of instantiating the
// integrator again. Any other flight model, event set, observer or scalar instantiates
// from the header's templates.
//
// One source per header on purpose: GCC caps inlining by the growth of the whole
// translation unit (--param inline-unit-growth), and one unit holding every integrator
// reaches the cap, leaving the right-hand side out of line in the step loops (~10% on
// bench_impact). Small units inline as the header-only code did.
#include <juggler/ball/rk4.h>

namespace juggler::ball {

template FlightStatus integrate_rk4<double, ConstantCoefficients>(const FlightModel<ConstantCoefficients>&,
                                                                  const BallState&, const double&, int, BallState&);
template FlightStatus flow_jacobian_rk4<ConstantCoefficients>(const FlightModel<ConstantCoefficients>&,
                                                              const BallState&, double, int, BallState&,
                                                              BallJacobian&);

}  // namespace juggler::ball
