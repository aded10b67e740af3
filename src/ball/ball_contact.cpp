// Ball-ball contact (see include/juggler/ball/ball_contact.h, docs/patterns.md).
#include "juggler/ball/ball_contact.h"

#include <algorithm>
#include <cmath>

namespace juggler::ball {
namespace {
bool physical(const BallParams& p) {
  return std::isfinite(p.mass) && p.mass > 0.0 && std::isfinite(p.radius) && p.radius > 0.0 &&
         std::isfinite(p.inertia_ratio) && p.inertia_ratio > 0.0;
}
}  // namespace

BallContactResult ball_contact(const BallParams& pa, const BallState& xa, const BallParams& pb, const BallState& xb,
                               const BallContactOptions& o) {
  BallContactResult r;
  r.a = xa;
  r.b = xb;
  if (!xa.is_finite() || !xb.is_finite() || !physical(pa) || !physical(pb) || !std::isfinite(o.restitution) ||
      o.restitution < 0.0 || o.restitution > 1.0 || !std::isfinite(o.friction) || o.friction < 0.0)
    return r;  // kInvalidInput
  const Vec3 d = xb.p - xa.p;
  const double dist = d.norm();
  if (!(dist > 1e-12 * std::max(1.0, pa.radius + pb.radius))) return r;  // coincident centres: no normal
  const Vec3 n = d / dist;
  r.normal = n;
  // Velocities of the contact points: a's at +r_a n, b's at -r_b n.
  const Vec3 ca = xa.v + xa.w.cross(pa.radius * n);
  const Vec3 cb = xb.v + xb.w.cross(-pb.radius * n);
  const Vec3 u = ca - cb;  // a relative to b
  const double un = u.dot(n);
  r.normal_speed = un;
  if (!(un > 0.0)) {
    r.status = ReboundStatus::kNotApproaching;
    return r;
  }
  const double ma = pa.mass, mb = pb.mass;
  const double Ia = pa.inertia(), Ib = pb.inertia();
  const double m_eff = ma * mb / (ma + mb);
  const double Jn = (1.0 + o.restitution) * m_eff * un;
  const Vec3 ut = u - un * n;
  const double slip = ut.norm();
  double Jt = 0.0;
  Vec3 t = Vec3::Zero();
  if (o.friction > 0.0 && slip > 0.0) {
    const double kt = 1.0 / ma + 1.0 / mb + pa.radius * pa.radius / Ia + pb.radius * pb.radius / Ib;
    const double stick = slip / kt;
    Jt = std::min(o.friction * Jn, stick);
    r.sliding = o.friction * Jn < stick;
    t = ut / slip;
  }
  // The impulse on b (on a: its opposite), at b's contact point -r_b n and a's +r_a n.
  const Vec3 P = Jn * n + Jt * t;
  r.a.v = xa.v - P / ma;
  r.b.v = xb.v + P / mb;
  r.a.w = xa.w + (pa.radius * n).cross(-P) / Ia;
  r.b.w = xb.w + (-pb.radius * n).cross(P) / Ib;
  r.normal_impulse = Jn;
  r.tangential_impulse = Jt;
  r.status = ReboundStatus::kOk;
  return r;
}

}  // namespace juggler::ball
