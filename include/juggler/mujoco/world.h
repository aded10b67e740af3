#pragma once
// MuJoCo's world in physical terms (docs/mujoco.md): the contact of ball and paddle set by
// a restitution and a contact time, the air by the planner's drag and lift, and the
// closed-form rules that turn them into MuJoCo's solref / solimp / fluidcoef.
//
// Contact. With solref negative, (-stiffness, -damping), and solimp's impedance d constant
// (d0 = dwidth), MuJoCo's soft contact makes the penetration x obey
//   x'' = -d (b x' + k x) + (1 - d) a0        (a0: the unconstrained acceleration)
// whatever the masses, while that force pushes (a contact never pulls): a damped spring of
// natural frequency w0 = sqrt(d k), damping ratio zeta = d b / (2 w0), damped frequency
// wd = w0 sqrt(1 - zeta^2). Entering at x = 0 with speed v0, x = (v0 / wd) e^(-zeta w0 t)
// sin(wd t); the force k x + b x' vanishes (x'' = 0, the fastest way out) at
// wd t_s = pi - 2 theta, theta = asin(zeta), where x' = -v0 exp(-zeta w0 t_s) exactly, and
// the ball then leaves the still-overlapping surface at that speed, sin(2 theta) / wd later:
//   e  = exp(-zeta (pi - 2 asin zeta) / sqrt(1 - zeta^2)),
//   contact_time = (pi - 2 theta + sin(2 theta)) / wd     (from touch to separation).
// (The two-sided spring's e = exp(-zeta pi / sqrt(1 - zeta^2)) would be 4 % low at e = 0.6.)
// Inverted: zeta from e by bisection, wd from the contact time, w0 = wd / sqrt(1 - zeta^2),
//   k = w0^2 / d,   b = 2 zeta w0 / d.
// A contact resolved by fewer than min_steps_per_contact timesteps is refused (the
// explicit spring gains energy: at 2 steps a contact, e came out 1.14).
//
// Air. MuJoCo's ellipsoid fluid model on a sphere of radius r (volume V, area A = pi r^2)
// gives the force
//   f = -(C_blunt rho A |v| + 6 pi r mu) v + (C_magnus - 1/2) rho V (w x v)
// (the -1/2 is the gyroscopic part of the added mass, which MuJoCo keeps; the blunt drag
// has no 1/2), and the torque -(C_angular rho (8 pi / 15) r^5 |w| + 8 pi r^3 mu) w.
// The planner's k_d |v| v and k_l (w x v) (ball/params.h) therefore map to
//   C_blunt = k_d m / (rho A)  (= C_D / 2),   C_magnus = 1/2 + k_l m / (rho V).
#include <array>
#include <string>

#include <juggler/ball/params.h>
#include <juggler/core/status.h>
#include <juggler/core/types.h>

namespace juggler::mujoco {

/// Outcome of mapping a world setting to MuJoCo's parameters.
enum class WorldStatus : int {
  kUnstable = -2,  ///< the setting is valid but unstable for the timestep (reason given)
  kInvalid = -1,   ///< a field out of its range (reason given)
  kOk = 0,
};
JUGGLER_STATUS_NAMES(WorldStatus,
                     JUGGLER_STATUS_ROW(kUnstable, "unstable for the timestep"),
                     JUGGLER_STATUS_ROW(kInvalid, "invalid setting"),
                     JUGGLER_STATUS_ROW(kOk, "ok"));

/// The ball-paddle contact in physical terms.
struct ContactSetting {
  double restitution = 0.8;        ///< normal restitution e, in [0.05, 1]
  double contact_time = 3.2e-3;    ///< s, duration of a contact (half a damped period), > 0
  double friction = 0.8;           ///< sliding (Coulomb) coefficient, >= 0
  double torsional_friction = 5e-3;  ///< MuJoCo's torsional coefficient (m), >= 0
  double rolling_friction = 1e-4;  ///< MuJoCo's rolling coefficient (m), >= 0
  double impedance = 0.99;         ///< solimp's d (constant over the penetration), in [0.9, 0.9999]
  double timestep = 1e-4;          ///< physics timestep (s), in [1e-6, 1e-2]
  /// Contacts shorter than this many timesteps are refused, >= 4.
  double min_steps_per_contact = 10.0;
};

/// MuJoCo's numbers for a contact setting.
struct ContactParameters {
  std::array<double, 2> solref{{0.0, 0.0}};   ///< (-stiffness, -damping), direct form
  std::array<double, 5> solimp{{0.99, 0.99, 0.001, 0.5, 2.0}};
  std::array<double, 3> friction{{0.8, 5e-3, 1e-4}};
  double stiffness = 0.0;  ///< k (1/s^2)
  double damping = 0.0;    ///< b (1/s)
  double zeta = 0.0;       ///< damping ratio of the effective spring
  double omega0 = 0.0;     ///< natural frequency of the effective spring (rad/s)
};

struct ContactMapping {
  WorldStatus status = WorldStatus::kInvalid;
  std::string reason;      ///< why a setting is refused ("" when ok)
  ContactParameters params;
};

/// The closed-form rule of the file comment. Never throws.
ContactMapping map_contact(const ContactSetting& setting);

/// The inverse: the restitution and contact time MuJoCo's direct solref (-k, -b) gives at
/// impedance d (underdamped springs; e = 0 and an infinite time otherwise).
void contact_response(double stiffness, double damping, double impedance, double& restitution,
                      double& contact_time);

/// The air and the ball's fluid coefficients (MuJoCo's fluidcoef order).
struct FluidSetting {
  double density = 1.225;     ///< kg/m^3, >= 0 (MuJoCo's option density)
  double viscosity = 0.0;     ///< Pa s, >= 0 (air: 1.8e-5; 0 keeps the planner's quadratic drag exact)
  double blunt_drag = 0.5;    ///< C_blunt (MuJoCo's default 0.5)
  double slender_drag = 0.25; ///< no effect on a sphere
  double angular_drag = 1.5;  ///< spin decay (the planner keeps the spin: 0 matches it)
  double kutta_lift = 1.0;    ///< no effect on a sphere
  double magnus_lift = 1.0;   ///< C_magnus, its added-mass part included (see the file comment)

  /// MuJoCo's defaults (0.5 0.25 1.5 1.0 1.0) in air of this density.
  static FluidSetting mujoco_defaults(double density = 1.225);
  /// The coefficients that give the planner's k_d and k_l for this ball (spin kept:
  /// angular drag 0, viscosity 0). Throws std::invalid_argument on a ball without air.
  static FluidSetting from_planner(const ball::BallParams& ball, double kd, double kl);
  /// "" when valid, else the field and its range.
  std::string check() const;
};

/// What a fluid setting does to a free sphere, in the planner's terms.
struct SphereAero {
  double kd = 0.0;           ///< quadratic drag, 1/m (planner's k_d)
  double kl = 0.0;           ///< Magnus lift, m (planner's k_l)
  double linear_drag = 0.0;  ///< Stokes drag 6 pi r mu / m, 1/s (not in the planner's model)
  double spin_decay_quadratic = 0.0;  ///< w' = -(this |w| + spin_decay_linear) w, 1/rad
  double spin_decay_linear = 0.0;     ///< 1/s
};
SphereAero sphere_aero(const FluidSetting& fluid, const ball::BallParams& ball);

/// Everything the generated world needs besides the robot.
struct WorldSetting {
  ContactSetting contact;
  FluidSetting fluid;
  ball::BallParams ball;          ///< mass, radius, inertia ratio (its air fields unused here)
  double gravity = kGravity;      ///< m/s^2 along -z
  double floor_height = -1.5;     ///< z of the floor plane (m)
  double paddle_thickness = 0.01; ///< m, the cylinder's height, in (0, 0.1]
  double armature = 0.01;         ///< rotor inertia added to every robot joint (kg m^2 or kg), >= 0
  Vec3 ball_position = Vec3(0.0, 0.0, 1.0);  ///< initial ball position (the plant resets it)
  /// Throws std::invalid_argument naming the bad field (the contact mapping included:
  /// an unstable contact names its reason).
  void validate() const;
};

}  // namespace juggler::mujoco
