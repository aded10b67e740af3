// Calibrates the planner's model against a MuJoCo setting (docs/mujoco.md, "Calibration"):
// impacts on a fixed paddle (normal drops, oblique and spinning impacts) and free flights
// measured in MuJoCo, and the planner's e, k_p (reset map) and k_d, k_l (flight) fitted
// with the library's Levenberg-Marquardt, with their standard deviations.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <juggler/mujoco/calibrate.h>
#include <juggler/mujoco/model.h>
#include <juggler/nls/covariance.h>

#include "support/support.h"

namespace {
const char* const kHelp =
    "usage: mujoco_calibrate [options]\n"
    "Measures a MuJoCo setting (contact and air) with impacts on a fixed paddle and free\n"
    "flights, and fits the planner's parameters to it: restitution e and tangential gain k_p\n"
    "of the reset map (ball/rebound.h), drag k_d and lift k_l of the flight model, each with\n"
    "its standard deviation (docs/mujoco.md).\n"
    "\n"
    "  --restitution E          requested normal restitution (default 0.8)\n"
    "  --contact-time S         contact duration in s (default 0.0032)\n"
    "  --friction MU            sliding friction (default 0.8)\n"
    "  --timestep S             physics timestep in s (default 1e-4)\n"
    "  --fluid default|planner  MuJoCo's default fluid coefficients (default), or those that\n"
    "                           reproduce the planner's k_d and k_l (docs/model.md ball)\n"
    "  --density RHO            air density, kg/m^3 (default 1.225)\n"
    "  --viscosity MU           air viscosity, Pa s (default 0)\n"
    "  --angular-drag C         MuJoCo's angular drag coefficient (default: the fluid's)\n"
    "  --write-mjcf FILE        also write the calibration world's MJCF (MuJoCo's viewer)\n"
    "  -h, --help               this text\n"
    "\n"
    "outputs: stdout (the measurements, the fits and a RESULT line); FILE with --write-mjcf.\n";

bool number(const char* s, double& out) {
  char* end = nullptr;
  out = std::strtod(s, &end);
  return end != s && *end == '\0' && std::isfinite(out);
}
}  // namespace

int main(int argc, char** argv) {
  using namespace juggler;
  if (examples::help_requested(argc, argv)) return examples::print_help(kHelp);
  mujoco::CalibrationOptions o;
  std::string fluid = "default", mjcf_out;
  double density = 1.225, viscosity = 0.0, angular = std::nan("");
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    double v = 0.0;
    auto value = [&](double& target) {
      if (!has_value || !number(argv[i + 1], v)) {
        std::fprintf(stderr, "mujoco_calibrate: %s needs a number (see --help)\n", a.c_str());
        return false;
      }
      target = v;
      ++i;
      return true;
    };
    if (a == "--restitution") {
      if (!value(o.world.contact.restitution)) return 2;
    } else if (a == "--contact-time") {
      if (!value(o.world.contact.contact_time)) return 2;
    } else if (a == "--friction") {
      if (!value(o.world.contact.friction)) return 2;
    } else if (a == "--timestep") {
      if (!value(o.world.contact.timestep)) return 2;
    } else if (a == "--density") {
      if (!value(density)) return 2;
    } else if (a == "--viscosity") {
      if (!value(viscosity)) return 2;
    } else if (a == "--angular-drag") {
      if (!value(angular)) return 2;
    } else if (a == "--fluid" && has_value) {
      fluid = argv[++i];
      if (fluid != "default" && fluid != "planner") {
        std::fprintf(stderr, "mujoco_calibrate: --fluid is default or planner, not '%s'\n", fluid.c_str());
        return 2;
      }
    } else if (a == "--write-mjcf" && has_value) {
      mjcf_out = argv[++i];
    } else {
      std::fprintf(stderr, "mujoco_calibrate: unknown argument '%s' (see --help)\n", a.c_str());
      return 2;
    }
  }
  try {
    ball::BallParams planner_ball = o.world.ball;
    planner_ball.air_density = density;
    o.world.fluid = fluid == "planner" ? mujoco::FluidSetting::from_planner(planner_ball, planner_ball.kd(), planner_ball.kl())
                                       : mujoco::FluidSetting::mujoco_defaults(density);
    o.world.fluid.viscosity = viscosity;
    if (std::isfinite(angular)) o.world.fluid.angular_drag = angular;
    const mujoco::ContactMapping c = mujoco::map_contact(o.world.contact);
    if (c.status != mujoco::WorldStatus::kOk) {
      std::fprintf(stderr, "mujoco_calibrate: setting refused (%s): %s\n", mujoco::to_string(c.status), c.reason.c_str());
      return 1;
    }
    o.validate();
    if (!mjcf_out.empty()) mujoco::Model::load(mujoco::generate_mjcf(o.world)).write_mjcf(mjcf_out);

    std::printf("MuJoCo %s\n", mujoco::mujoco_version().c_str());
    std::printf("setting: e = %.4f, contact time = %.3f ms, friction = %.3f, timestep = %.2e s (%.0f steps a contact)\n",
                o.world.contact.restitution, 1e3 * o.world.contact.contact_time, o.world.contact.friction,
                o.world.contact.timestep, o.world.contact.contact_time / o.world.contact.timestep);
    std::printf("         solref = (%.6g, %.6g), solimp d = %.4f; spring zeta = %.5f, w0 = %.1f rad/s\n",
                c.params.solref[0], c.params.solref[1], o.world.contact.impedance, c.params.zeta, c.params.omega0);
    const mujoco::FluidSetting& f = o.world.fluid;
    std::printf("air:     density %.4g, viscosity %.3g, fluidcoef = %.5g %.5g %.5g %.5g %.5g (%s)\n", f.density,
                f.viscosity, f.blunt_drag, f.slender_drag, f.angular_drag, f.kutta_lift, f.magnus_lift, fluid.c_str());

    const mujoco::Calibration r = mujoco::calibrate(o);
    if (!mujoco::usable(r.status)) {
      std::fprintf(stderr, "mujoco_calibrate: %s\n", mujoco::to_string(r.status));
      return 1;
    }
    std::printf("\nmeasured: %zu impacts, %zu flight samples\n", r.impacts.size(), r.flight_samples.size());
    std::printf("  normal drops: e = %.5f (spread %.5f), contact %.3f ms, deepest penetration %.3f mm\n",
                r.restitution_measured, r.restitution_spread, 1e3 * r.contact_time_measured, 1e3 * r.penetration_max);
    std::printf("  %-28s %-10s %-6s %-10s %-10s\n", "impact", "v- (m/s)", "w- rad/s", "v+ (m/s)", "w+ (rad/s)");
    for (const auto& s : r.impacts)
      std::printf("  v- (%+.3f %+.3f %+.3f) w- (%+6.1f %+6.1f)  v+ (%+.3f %+.3f %+.3f) w+ (%+6.1f %+6.1f)\n",
                  s.v_minus.x(), s.v_minus.y(), s.v_minus.z(), s.w_minus.x(), s.w_minus.y(), s.v_plus.x(),
                  s.v_plus.y(), s.v_plus.z(), s.w_plus.x(), s.w_plus.y());
    const auto sdi = nls::standard_deviations(r.impact_cov);
    const auto sdf = nls::standard_deviations(r.flight_cov);
    std::printf("\nfitted planner parameters (Levenberg-Marquardt, 1-sigma):\n");
    std::printf("  reset map   e   = %.5f +- %.5f      k_p = %.4e +- %.1e kg   (rms %.4f m/s)\n", r.e, sdi[0], r.kp,
                sdi[1], r.impact_rms);
    std::printf("  flight      k_d = %.5f +- %.5f 1/m  k_l = %.4e +- %.1e m    (rms %.1e m/s^2)\n", r.kd, sdf[0], r.kl,
                sdf[1], r.flight_rms);
    const auto sdt = nls::standard_deviations(r.trajectory_cov);
    std::printf("  whole flights k_d = %.5f +- %.5f 1/m  k_l = %.4e +- %.1e m    (rms %.2f mm)\n", r.kd_flight, sdt[0],
                r.kl_flight, sdt[1], 1e3 * r.trajectory_rms);
    std::printf("  the planner's flight with the whole-flight fit misses MuJoCo's end points by %.2f mm at most\n",
                1e3 * r.trajectory_prediction_error);
    std::printf("  the planner's flight with the instantaneous fit misses them by %.2f mm at most after %.2f s\n",
                1e3 * r.flight_prediction_error, r.flight_duration);
    std::printf("  closed form k_d = %.5f 1/m, k_l = %.4e m (docs/mujoco.md), Stokes %.2e 1/s, spin decay %.3e 1/rad\n",
                r.truth.kd, r.truth.kl, r.truth.linear_drag, r.truth.spin_decay_quadratic);
    std::printf("RESULT mujoco_calibrate e=%.4f e_sd=%.1e kp=%.3e kp_sd=%.1e kd=%.5f kd_sd=%.1e kd_truth=%.5f kl=%.3e "
                "kl_sd=%.1e kl_truth=%.3e kd_flight=%.5f kl_flight=%.3e flight_error_mm=%.2f status=%s\n",
                r.e, sdi[0], r.kp, sdi[1], r.kd, sdf[0], r.truth.kd, r.kl, sdf[1], r.truth.kl, r.kd_flight, r.kl_flight, 1e3 * r.trajectory_prediction_error,
                mujoco::to_string(r.status));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mujoco_calibrate: %s\n", e.what());
    return 1;
  }
}
