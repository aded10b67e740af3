#pragma once
// Physical parameters of the ball (docs/model.md section 1) and the aerodynamic coefficients they
// imply. Defaults: a table-tennis ball in sea-level air.
//
//   k_d = rho C_D pi r^2 / (2 m)   (1/m)      drag:   -k_d |v| v
//   k_l = rho C_M pi r^3 / (2 m)   (m/rad)    Magnus:  k_l (w x v)
//   I   = inertia_ratio m r^2                 (2/3: thin spherical shell)
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include <juggler/core/types.h>

namespace juggler::ball {

struct BallParams {
  double mass = 2.7e-3;             ///< kg, > 0
  double radius = 0.02;             ///< m, > 0
  double air_density = 1.225;       ///< kg/m^3, >= 0 (0: vacuum)
  double drag_coefficient = 0.45;   ///< C_D, >= 0 (measured 0.40-0.50)
  double magnus_coefficient = 1.0;  ///< C_M, >= 0 (weakly known; irrelevant without spin)
  double inertia_ratio = 2.0 / 3.0; ///< I / (m r^2), in (0, 2/3]: 2/3 thin shell, 2/5 solid

  /// Drag coefficient k_d = rho C_D pi r^2 / (2 m), 1/m. Default 0.12828.
  double kd() const { return air_density * drag_coefficient * kPi * radius * radius / (2.0 * mass); }
  /// Magnus coefficient k_l = rho C_M pi r^3 / (2 m), m. Default 5.70e-3.
  double kl() const {
    return air_density * magnus_coefficient * kPi * radius * radius * radius / (2.0 * mass);
  }
  /// Moment of inertia about a diameter, kg m^2. Default (2/3) m r^2 = 7.2e-7.
  double inertia() const { return inertia_ratio * mass * radius * radius; }

  /// Throws std::invalid_argument naming the first non-physical field and its range.
  void validate() const {
    check("mass", mass, mass > 0.0, "a finite value > 0 (kg)");
    check("radius", radius, radius > 0.0, "a finite value > 0 (m)");
    check("air_density", air_density, air_density >= 0.0, "a finite value >= 0 (kg/m^3)");
    check("drag_coefficient", drag_coefficient, drag_coefficient >= 0.0, "a finite value >= 0");
    check("magnus_coefficient", magnus_coefficient, magnus_coefficient >= 0.0,
          "a finite value >= 0");
    check("inertia_ratio", inertia_ratio, inertia_ratio > 0.0 && inertia_ratio <= 2.0 / 3.0 + 1e-15,
          "a value in (0, 2/3] (2/3 thin shell, 2/5 solid sphere)");
  }

 private:
  static void check(const char* field, double value, bool ok, const char* expected) {
    if (std::isfinite(value) && ok) return;
    std::ostringstream os;
    os << "juggler::ball::BallParams." << field << " = " << value << " is invalid: expected "
       << expected;
    throw std::invalid_argument(os.str());
  }
};

}  // namespace juggler::ball
