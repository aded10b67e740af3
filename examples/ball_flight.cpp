// The case-1 first flight (docs/model.md section 7): 0.3 s from p = (0.25, 0, 0.4) m,
// v = (1.65, -0.2, 0.05) m/s, no spin, docs/model.md default ball. Prints the end state drag-free
// (closed-form parabola and the adaptive integrator) and with drag, and where the ball
// would be caught by a paddle lying at z = -0.1 m (event location).
#include <cstdio>

#include <juggler/ball/ball.h>

#include "support/support.h"

namespace {
const char* const kHelp =
    "usage: ball_flight\n"
    "The case-1 first flight (docs/model.md section 7): the end state drag-free (closed form\n"
    "and the adaptive integrator) and with drag, and where a paddle at z = -0.1 m catches it.\n"
    "\n"
    "  -h, --help               this text\n"
    "\n"
    "outputs: stdout only.\n";
}  // namespace

int main(int argc, char** argv) {
  if (juggler::examples::help_requested(argc, argv)) return juggler::examples::print_help(kHelp);
  if (argc > 1) {
    std::fprintf(stderr, "ball_flight: unknown argument '%s' (see --help)\n", argv[1]);
    return 2;
  }
  using namespace juggler;
  using namespace juggler::ball;

  const BallParams ball;  // table-tennis ball, k_d = 0.12828 1/m
  const FlightModel<> drag = make_flight_model(ball);
  const FlightModel<> vacuum = drag_free_model();
  const BallState start(Vec3(0.25, 0.0, 0.4), Vec3(1.65, -0.2, 0.05));
  const double T = 0.3;

  Dopri5Options options;  // rtol = atol = 1e-10
  options.sensitivities = true;
  const FlightResult free_flight = integrate_dopri5(vacuum, start, 0.0, T, options);
  const FlightResult with_drag = integrate_dopri5(drag, start, 0.0, T, options);
  const BallState parabola = drag_free_flight(start, T);
  if (!usable(free_flight.status) || !usable(with_drag.status)) {
    std::fprintf(stderr, "integration failed: %s / %s\n", to_string(free_flight.status),
                 to_string(with_drag.status));
    return 1;
  }

  auto print = [](const char* name, const BallState& x) {
    std::printf("%-22s p = (%+.6f, %+.6f, %+.6f) m   v = (%+.6f, %+.6f, %+.6f) m/s\n", name,
                x.p.x(), x.p.y(), x.p.z(), x.v.x(), x.v.y(), x.v.z());
  };
  std::printf("ball flight, case-1 start, %.1f s (k_d = %.5f 1/m, k_l = %.3e)\n", T, ball.kd(), ball.kl());
  print("start", start);
  print("drag-free (parabola)", parabola);
  print("drag-free (DOPRI5)", free_flight.state);
  print("with drag (DOPRI5)", with_drag.state);
  std::printf("drag effect |dp| = %.3f mm, |dv| = %.3f mm/s;  DOPRI5 vs parabola %.1e\n",
              1e3 * (with_drag.state.p - parabola.p).norm(),
              1e3 * (with_drag.state.v - parabola.v).norm(),
              (free_flight.state.vector() - parabola.vector()).norm());
  std::printf("with drag: %d steps, %d rejected, %d evaluations, %.1f us; d p(T)/d v(0)_x = %.6f s\n",
              with_drag.steps, with_drag.rejected, with_drag.evaluations, 1e6 * with_drag.seconds,
              with_drag.sensitivity(0, 3));

  // where the ball meets a horizontal paddle surface at z = -0.1 m (ball radius 0.02 m)
  const auto paddle_plane = plane_contact_event(Vec3(0, 0, -0.1), Vec3::UnitZ(), ball.radius);
  const FlightResult contact = integrate_dopri5(drag, start, 0.0, 2.0, Dopri5Options(), paddle_plane);
  if (contact.event_hit())
    std::printf("contact with the plane z = -0.1 m at t = %.12f s, p = (%+.6f, %+.6f, %+.6f) m\n",
                contact.t, contact.state.p.x(), contact.state.p.y(), contact.state.p.z());
  return 0;
}
