// The closed-form contact and fluid mappings of include/juggler/mujoco/world.h
// (docs/mujoco.md, "Contact in physical terms" and "Air").
#include "juggler/mujoco/world.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace juggler::mujoco {
namespace {

bool in_range(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

std::string field_error(const char* field, double value, const char* expected) {
  std::ostringstream os;
  os << field << " = " << value << " is invalid: expected " << expected;
  return os.str();
}

// e of the unilateral damped spring at damping ratio zeta (world.h).
double unilateral_restitution(double zeta) {
  return std::exp(-zeta * (kPi - 2.0 * std::asin(zeta)) / std::sqrt(1.0 - zeta * zeta));
}

// Its inverse by bisection (e decreases strictly with zeta on [0, 1)).
double unilateral_zeta(double e) {
  double lo = 0.0, hi = 1.0 - 1e-12;
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    const double mid = 0.5 * (lo + hi);
    (unilateral_restitution(mid) > e ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

ContactMapping map_contact(const ContactSetting& s) {
  ContactMapping out;
  auto invalid = [&](const char* field, double v, const char* expected) {
    out.status = WorldStatus::kInvalid;
    out.reason = field_error(field, v, expected);
    return out;
  };
  if (!in_range(s.restitution, 0.05, 1.0)) return invalid("contact.restitution", s.restitution, "a value in [0.05, 1]");
  if (!in_range(s.contact_time, 1e-6, 1.0)) return invalid("contact.contact_time", s.contact_time, "a time in [1e-6, 1] s");
  if (!in_range(s.friction, 0.0, 10.0)) return invalid("contact.friction", s.friction, "a coefficient in [0, 10]");
  if (!in_range(s.torsional_friction, 0.0, 1.0))
    return invalid("contact.torsional_friction", s.torsional_friction, "a value in [0, 1] m");
  if (!in_range(s.rolling_friction, 0.0, 1.0))
    return invalid("contact.rolling_friction", s.rolling_friction, "a value in [0, 1] m");
  if (!in_range(s.impedance, 0.9, 0.9999)) return invalid("contact.impedance", s.impedance, "a value in [0.9, 0.9999]");
  if (!in_range(s.timestep, 1e-6, 1e-2)) return invalid("contact.timestep", s.timestep, "a timestep in [1e-6, 0.01] s");
  if (!in_range(s.min_steps_per_contact, 4.0, 1e6))
    return invalid("contact.min_steps_per_contact", s.min_steps_per_contact, "a count in [4, 1e6]");

  const double zeta = unilateral_zeta(s.restitution);
  const double theta = std::asin(zeta);
  const double wd = (kPi - 2.0 * theta + std::sin(2.0 * theta)) / s.contact_time;
  const double w0 = wd / std::sqrt(1.0 - zeta * zeta);
  const double d = s.impedance;
  ContactParameters& p = out.params;
  p.zeta = zeta;
  p.omega0 = w0;
  p.stiffness = w0 * w0 / d;
  p.damping = 2.0 * zeta * w0 / d;
  p.solref = {{-p.stiffness, -p.damping}};
  p.solimp = {{d, d, 0.001, 0.5, 2.0}};
  p.friction = {{s.friction, s.torsional_friction, s.rolling_friction}};
  const double steps = s.contact_time / s.timestep;
  if (steps < s.min_steps_per_contact) {
    std::ostringstream os;
    os << "contact_time " << s.contact_time * 1e3 << " ms is " << steps << " timesteps of " << s.timestep * 1e3
       << " ms; a contact needs at least " << s.min_steps_per_contact
       << " (an under-resolved stiff spring gains energy: restitution above 1). Lengthen contact_time or shorten "
          "the timestep to at most "
       << s.contact_time / s.min_steps_per_contact * 1e3 << " ms";
    out.status = WorldStatus::kUnstable;
    out.reason = os.str();
    return out;
  }
  out.status = WorldStatus::kOk;
  return out;
}

void contact_response(double k, double b, double d, double& e, double& tc) {
  const double w0 = std::sqrt(d * k);
  const double zeta = d * b / (2.0 * w0);
  if (!(w0 > 0.0) || !(zeta < 1.0)) {
    e = 0.0;
    tc = std::numeric_limits<double>::infinity();
    return;
  }
  const double wd = w0 * std::sqrt(1.0 - zeta * zeta), theta = std::asin(zeta);
  e = unilateral_restitution(zeta);
  tc = (kPi - 2.0 * theta + std::sin(2.0 * theta)) / wd;
}

FluidSetting FluidSetting::mujoco_defaults(double density) {
  FluidSetting f;
  f.density = density;
  return f;
}

FluidSetting FluidSetting::from_planner(const ball::BallParams& ball, double kd, double kl) {
  ball.validate();
  if (!(ball.air_density > 0.0))
    throw std::invalid_argument("FluidSetting::from_planner: the ball's air_density must be > 0");
  if (!in_range(kd, 0.0, 1e3) || !in_range(kl, -1.0, 1.0))
    throw std::invalid_argument("FluidSetting::from_planner: k_d must be in [0, 1e3] 1/m and k_l in [-1, 1] m");
  FluidSetting f;
  f.density = ball.air_density;
  f.viscosity = 0.0;
  const double r = ball.radius, area = kPi * r * r, volume = 4.0 / 3.0 * kPi * r * r * r;
  f.blunt_drag = kd * ball.mass / (f.density * area);
  f.magnus_lift = 0.5 + kl * ball.mass / (f.density * volume);
  f.angular_drag = 0.0;
  return f;
}

std::string FluidSetting::check() const {
  if (!in_range(density, 0.0, 2e3)) return field_error("fluid.density", density, "a density in [0, 2000] kg/m^3");
  if (!in_range(viscosity, 0.0, 1.0)) return field_error("fluid.viscosity", viscosity, "a viscosity in [0, 1] Pa s");
  const double c[5] = {blunt_drag, slender_drag, angular_drag, kutta_lift, magnus_lift};
  const char* names[5] = {"fluid.blunt_drag", "fluid.slender_drag", "fluid.angular_drag", "fluid.kutta_lift",
                          "fluid.magnus_lift"};
  for (int i = 0; i < 5; ++i)
    if (!in_range(c[i], 0.0, 100.0)) return field_error(names[i], c[i], "a coefficient in [0, 100]");
  return "";
}

SphereAero sphere_aero(const FluidSetting& f, const ball::BallParams& ball) {
  const double r = ball.radius, m = ball.mass;
  const double area = kPi * r * r, volume = 4.0 / 3.0 * kPi * r * r * r;
  const double inertia = ball.inertia();
  SphereAero a;
  a.kd = f.blunt_drag * f.density * area / m;
  a.kl = (f.magnus_lift - 0.5) * f.density * volume / m;
  a.linear_drag = 6.0 * kPi * r * f.viscosity / m;
  a.spin_decay_quadratic = f.angular_drag * f.density * (8.0 * kPi / 15.0) * std::pow(r, 5) / inertia;
  a.spin_decay_linear = 8.0 * kPi * r * r * r * f.viscosity / inertia;
  return a;
}

void WorldSetting::validate() const {
  const ContactMapping c = map_contact(contact);
  if (c.status != WorldStatus::kOk) throw std::invalid_argument("mujoco::WorldSetting: " + c.reason);
  const std::string fe = fluid.check();
  if (!fe.empty()) throw std::invalid_argument("mujoco::WorldSetting: " + fe);
  ball.validate();
  auto require = [](bool ok, const char* field, double v, const char* expected) {
    if (!ok) throw std::invalid_argument("mujoco::WorldSetting: " + field_error(field, v, expected));
  };
  require(in_range(gravity, 0.0, 100.0), "gravity", gravity, "a value in [0, 100] m/s^2");
  require(in_range(floor_height, -100.0, 100.0), "floor_height", floor_height, "a height in [-100, 100] m");
  require(in_range(paddle_thickness, 1e-4, 0.1), "paddle_thickness", paddle_thickness, "a thickness in [1e-4, 0.1] m");
  require(in_range(armature, 0.0, 100.0), "armature", armature, "a value in [0, 100]");
  if (!ball_position.allFinite()) throw std::invalid_argument("mujoco::WorldSetting: ball_position is not finite");
}

}  // namespace juggler::mujoco
