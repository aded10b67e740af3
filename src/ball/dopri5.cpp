// The adaptive and fixed-step Dormand-Prince flights of the default model (ball::FlightModel<>,
// constant coefficients), compiled once: the header declares these instantiations
// `extern template`, so a consumer's call links them instead of instantiating the
// integrator again. Any other flight model, event set, observer or scalar instantiates
// from the header's templates.
//
// One source per header on purpose: GCC caps inlining by the growth of the whole
// translation unit (--param inline-unit-growth), and one unit holding every integrator
// reaches the cap, leaving the right-hand side out of line in the step loops (~10% on
// bench_impact). Small units inline as the header-only code did.
#include <juggler/ball/dopri5.h>

namespace juggler::ball {

template FlightResult integrate_dopri5<ConstantCoefficients, NoEvents, NoObserver>(
    const FlightModel<ConstantCoefficients>&, const BallState&, double, double, const Dopri5Options&,
    const NoEvents&, NoObserver&&);
template FlightResult integrate_dopri5<ConstantCoefficients, EventSet<1, PlaneClearance>, NoObserver>(
    const FlightModel<ConstantCoefficients>&, const BallState&, double, double, const Dopri5Options&,
    const EventSet<1, PlaneClearance>&, NoObserver&&);
template FlightResult integrate_dopri5<ConstantCoefficients, NoEvents, SampleRecorder&>(
    const FlightModel<ConstantCoefficients>&, const BallState&, double, double, const Dopri5Options&,
    const NoEvents&, SampleRecorder&);
template FlightResult integrate_dopri5<ConstantCoefficients, EventSet<1, PlaneClearance>, SampleRecorder&>(
    const FlightModel<ConstantCoefficients>&, const BallState&, double, double, const Dopri5Options&,
    const EventSet<1, PlaneClearance>&, SampleRecorder&);
template FlightStatus integrate_dopri5_fixed<ConstantCoefficients>(const FlightModel<ConstantCoefficients>&,
                                                                   const BallState&, double, int, BallState&);

}  // namespace juggler::ball
