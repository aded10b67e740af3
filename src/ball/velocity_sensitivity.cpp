// The fixed-mesh Dormand-Prince flights (with velocity sensitivities) of the default model (ball::FlightModel<>,
// constant coefficients), compiled once: the header declares these instantiations
// `extern template`, so a consumer's call links them instead of instantiating the
// integrator again. Any other flight model, event set, observer or scalar instantiates
// from the header's templates.
//
// One source per header on purpose: GCC caps inlining by the growth of the whole
// translation unit (--param inline-unit-growth), and one unit holding every integrator
// reaches the cap, leaving the right-hand side out of line in the step loops (~10% on
// bench_impact). Small units inline as the header-only code did.
#include <juggler/ball/velocity_sensitivity.h>

namespace juggler::ball {

template FlightStatus integrate_dopri5_fixed_dv<ConstantCoefficients>(const FlightModel<ConstantCoefficients>&,
                                                                      const BallState&, const FlightSteps&,
                                                                      BallState&, Mat3*, Mat3*);
template FlightStatus integrate_dopri5_fixed_dv<ConstantCoefficients>(const FlightModel<ConstantCoefficients>&,
                                                                      const BallState&, double, int, BallState&,
                                                                      Mat3*, Mat3*);
template bool integrate_dopri5_mesh<double, ConstantCoefficients>(const FlightModel<ConstantCoefficients>&,
                                                                  const Vec3&, const Vec3&, const Vec3&,
                                                                  const FlightSteps&, Vec3&, Vec3&);

}  // namespace juggler::ball
