#pragma once
// Ball-ball contact (docs/patterns.md, "Ball-ball contact"): the impulse of two spheres'
// impact, instantaneous, at the point where the line of centres meets their surfaces.
//
// Normal: the relative normal velocity of the contact points is reversed and scaled by
// the restitution e, u_n+ = -e u_n-, with the impulse J_n = (1 + e) m* u_n-, m* = m_a m_b
// / (m_a + m_b). Tangential (optional, Coulomb friction mu): an impulse against the slip
// of the contact points, J_t = min(mu J_n, |u_t-| / k_t), k_t = 1/m_a + 1/m_b + r_a^2/I_a
// + r_b^2/I_b: the slip stops (sticking) when friction suffices, else it is reduced by
// mu J_n k_t (sliding). Linear and angular momentum are conserved; energy never grows.
//
//   ball::BallContactResult r = ball::ball_contact(params_a, xa, params_b, xb, {0.9, 0.1});
//   if (r.status == ball::ReboundStatus::kOk) { xa = r.a; xb = r.b; }
//
// No allocation, no throw. The spheres need not touch exactly: the normal is the line of
// their centres.
#include <juggler/ball/params.h>
#include <juggler/ball/state.h>
#include <juggler/ball/status.h>

namespace juggler::ball {

struct BallContactOptions {
  double restitution = 0.9;  ///< normal restitution e, in [0, 1]
  double friction = 0.0;     ///< Coulomb friction mu between the balls, >= 0 (0: frictionless)
};

struct BallContactResult {
  /// kOk; kNotApproaching (> 0): the contact points separate or slide past each other
  /// (no impact, a and b returned unchanged); kInvalidInput: non-finite state, coincident
  /// centres, or non-physical parameters or options (a and b unchanged).
  ReboundStatus status = ReboundStatus::kInvalidInput;
  BallState a, b;                    ///< after the impact
  Vec3 normal = Vec3::Zero();        ///< unit, from a's centre to b's
  double normal_speed = 0.0;         ///< approach speed of the contact points before (m/s, > 0)
  double normal_impulse = 0.0;       ///< J_n (N s), on b along +normal
  double tangential_impulse = 0.0;   ///< |J_t| (N s)
  bool sliding = false;              ///< friction could not stop the slip (J_t = mu J_n)
};

/// The impact of ball a (params pa, state xa) and ball b. See the file comment.
BallContactResult ball_contact(const BallParams& pa, const BallState& xa, const BallParams& pb, const BallState& xb,
                               const BallContactOptions& options = BallContactOptions());

}  // namespace juggler::ball
