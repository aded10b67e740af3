#pragma once
// Impact reset map (docs/model.md section 2, paper eq. 1c-1d) and its inverse (corrected eq. 4a).
//
// Paddle frame: origin at the centre of the hitting surface, z = outward normal n = R e3.
// The paddle is much heavier than the ball (its state is unchanged by the impact):
//
//   v+ = v_c + R Avv R^T (v- - v_c) + R Avw R^T w-
//   w+ =       R Awv R^T (v- - v_c) + R Aww R^T w-
//
// with R = world_R_paddle and v_c the velocity of the paddle surface at the contact
// point. Inverse: the paddle velocity that turns (v-, w-) into v+,
//
//   v_c = v- + R Bvv ( R^T (v+ - v-) - Avw R^T w- ),   Bvv = (I - Avv)^-1
//
// When I - Avv is singular (a frictionless mirror: the tangential paddle velocity does
// not reach the ball), Bvv is the pseudo-inverse: the minimum-norm v_c that meets v+ in
// least squares (ReboundStatus::kLeastSquares).
//
// Factories:
//  - elastic_racket(k_p, e, ball): Nakashima et al. (2010) racket model, docs/model.md defaults
//    k_p = 1.9e-3 kg, e = 0.80.
//  - table_slip_roll(mu, e, ball, ...): the ball-on-table model of the same paper, a
//    rigid sphere with Coulomb friction; see the function's comment for the formula.
// Both share one structure: a tangential impulse P_t = -m alpha u_t on the contact
// point's slip velocity u_t = v_t + w x (-r n), which gives
//   Avv = diag(1-a, 1-a, -e),           Avw = a r [[0,1,0],[-1,0,0],[0,0,0]]
//   Awv = a/(kappa r) [[0,-1,0],[1,0,0],[0,0,0]],  Aww = diag(1-a/kappa, 1-a/kappa, 1)
// with kappa = I/(m r^2) (2/3 for the shell). The racket has a = k_p/m (constant).
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/SVD>

#include <juggler/ball/params.h>
#include <juggler/ball/status.h>
#include <juggler/core/types.h>
#include <juggler/core/jet.h>

namespace juggler::ball {

template <typename S>
struct PostImpactT {
  Vec3T<S> v;  ///< world_v_ball after the impact
  Vec3T<S> w;  ///< world_w_ball after the impact
};
using PostImpact = PostImpactT<double>;

template <typename S>
struct ReboundModelT {
  Mat3T<S> Avv = Mat3T<S>::Identity();
  Mat3T<S> Avw = Mat3T<S>::Zero();
  Mat3T<S> Awv = Mat3T<S>::Zero();
  Mat3T<S> Aww = Mat3T<S>::Identity();
  Mat3T<S> Bvv = Mat3T<S>::Zero();  ///< (I - Avv)^-1, or its pseudo-inverse
  bool invertible = false;          ///< I - Avv invertible: the inverse map is exact

  /// A model from any constant matrices; computes Bvv. Throws std::invalid_argument on a
  /// non-finite entry.
  static ReboundModelT from_matrices(const Mat3T<S>& Avv, const Mat3T<S>& Avw,
                                     const Mat3T<S>& Awv, const Mat3T<S>& Aww) {
    ReboundModelT m;
    m.Avv = Avv;
    m.Avw = Avw;
    m.Awv = Awv;
    m.Aww = Aww;
    m.validate_entries();
    m.update_inverse();
    return m;
  }

  /// Recompute Bvv after changing Avv (setup, not a hot path).
  void update_inverse() {
    const Mat3T<S> M = Mat3T<S>::Identity() - Avv;
    Mat3 Md;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) Md(i, j) = static_cast<double>(value_of(M(i, j)));
    const Eigen::JacobiSVD<Mat3> svd(Md, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Vec3 sv = svd.singularValues();
    const double threshold = 1e-12 * std::max(1.0, sv[0]);
    invertible = sv[2] > threshold;
    if (invertible) {
      Bvv = M.inverse();
    } else {
      Vec3 inv = Vec3::Zero();
      for (int i = 0; i < 3; ++i) inv[i] = sv[i] > threshold ? 1.0 / sv[i] : 0.0;
      const Mat3 pinv = svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose();
      Bvv = pinv.template cast<S>();
    }
  }

  /// Throws std::invalid_argument naming the first non-finite matrix.
  void validate_entries() const {
    auto check = [](const Mat3T<S>& A, const char* name) {
      using std::isfinite;
      for (int i = 0; i < 9; ++i)
        if (!isfinite(value_of(A.data()[i]))) {
          std::ostringstream os;
          os << "juggler::ball::ReboundModel." << name << " has a non-finite entry: expected finite matrices";
          throw std::invalid_argument(os.str());
        }
    };
    check(Avv, "Avv");
    check(Avw, "Avw");
    check(Awv, "Awv");
    check(Aww, "Aww");
  }

  /// The reset map: (R, v_c, v-, w-) -> (v+, w+).
  PostImpactT<S> apply(const Mat3T<S>& world_R_paddle, const Vec3T<S>& world_v_contact,
                       const Vec3T<S>& v_minus, const Vec3T<S>& w_minus) const {
    const Vec3T<S> u = world_R_paddle.transpose() * (v_minus - world_v_contact);
    const Vec3T<S> wl = world_R_paddle.transpose() * w_minus;
    PostImpactT<S> out;
    out.v = world_v_contact + world_R_paddle * (Avv * u + Avw * wl);
    out.w = world_R_paddle * (Awv * u + Aww * wl);
    return out;
  }

  /// The inverse (corrected eq. 4a): the contact velocity v_c that maps (v-, w-) to v+.
  Vec3T<S> paddle_velocity(const Mat3T<S>& world_R_paddle, const Vec3T<S>& v_minus,
                           const Vec3T<S>& v_plus, const Vec3T<S>& w_minus) const {
    const Mat3T<S> Rt = world_R_paddle.transpose();
    return v_minus + world_R_paddle * (Bvv * (Rt * (v_plus - v_minus) - Avw * (Rt * w_minus)));
  }

  /// The same, with a status: invalid_input on NaN/inf, least_squares when I - Avv is
  /// singular, and the residual |apply(v_c).v - v+| in `residual`.
  ReboundStatus paddle_velocity_checked(const Mat3T<S>& world_R_paddle, const Vec3T<S>& v_minus,
                                        const Vec3T<S>& v_plus, const Vec3T<S>& w_minus,
                                        Vec3T<S>& world_v_contact, S& residual) const {
    using std::isfinite;
    for (int i = 0; i < 9; ++i)
      if (!isfinite(world_R_paddle.data()[i])) return ReboundStatus::kInvalidInput;
    for (int i = 0; i < 3; ++i)
      if (!isfinite(v_minus[i]) || !isfinite(v_plus[i]) || !isfinite(w_minus[i]))
        return ReboundStatus::kInvalidInput;
    world_v_contact = paddle_velocity(world_R_paddle, v_minus, v_plus, w_minus);
    residual = (apply(world_R_paddle, world_v_contact, v_minus, w_minus).v - v_plus).norm();
    return invertible ? ReboundStatus::kOk : ReboundStatus::kLeastSquares;
  }

  template <typename T>
  ReboundModelT<T> cast() const {
    ReboundModelT<T> m;
    m.Avv = Avv.template cast<T>();
    m.Avw = Avw.template cast<T>();
    m.Awv = Awv.template cast<T>();
    m.Aww = Aww.template cast<T>();
    m.Bvv = Bvv.template cast<T>();
    m.invertible = invertible;
    return m;
  }
};
using ReboundModel = ReboundModelT<double>;

/// Velocity of a rigid paddle's surface point at offset r (world) from the paddle origin.
template <typename S>
Vec3T<S> surface_velocity(const Vec3T<S>& world_v_paddle, const Vec3T<S>& world_w_paddle,
                          const Vec3T<S>& world_r_contact) {
  return world_v_paddle + world_w_paddle.cross(world_r_contact);
}

/// The mirror reflection: Avv = diag(1, 1, -e), no spin coupling, spin kept.
inline ReboundModel mirror_rebound(double e = 1.0) {
  Mat3 Avv = Mat3::Identity();
  Avv(2, 2) = -e;
  return ReboundModel::from_matrices(Avv, Mat3::Zero(), Mat3::Zero(), Mat3::Identity());
}

/// The tangential-impulse structure shared by the racket and table models (file comment):
/// alpha = tangential impulse / (m |u_t|), e = normal restitution.
inline ReboundModel tangential_impulse_rebound(double alpha, double e, const BallParams& ball) {
  const double r = ball.radius, kappa = ball.inertia_ratio;
  Mat3 Avv = Mat3::Identity(), Avw = Mat3::Zero(), Awv = Mat3::Zero(), Aww = Mat3::Identity();
  Avv(0, 0) = Avv(1, 1) = 1.0 - alpha;
  Avv(2, 2) = -e;
  Avw(0, 1) = alpha * r;
  Avw(1, 0) = -alpha * r;
  Awv(0, 1) = -alpha / (kappa * r);
  Awv(1, 0) = alpha / (kappa * r);
  Aww(0, 0) = Aww(1, 1) = 1.0 - alpha / kappa;
  return ReboundModel::from_matrices(Avv, Avw, Awv, Aww);
}

namespace detail {
inline void require(bool ok, const char* field, double value, const char* expected) {
  if (ok && std::isfinite(value)) return;
  std::ostringstream os;
  os << "juggler::ball::" << field << " = " << value << " is invalid: expected " << expected;
  throw std::invalid_argument(os.str());
}
}  // namespace detail

/// Nakashima et al. (2010) elastic racket: k_v = k_p/m, k_w = k_p/I (docs/model.md section 2).
/// Defaults give Avv = diag(0.2963, 0.2963, -0.8), k_v r = 0.014074, k_w r = 52.78,
/// Aww = diag(-0.0556, -0.0556, 1). Throws std::invalid_argument on a bad argument.
inline ReboundModel elastic_racket(double k_p = 1.9e-3, double e = 0.80,
                                   const BallParams& ball = BallParams()) {
  ball.validate();
  detail::require(k_p > 0.0, "elastic_racket k_p", k_p, "a finite value > 0 (kg)");
  detail::require(e >= 0.0 && e <= 1.0, "elastic_racket e", e, "a value in [0, 1]");
  return tangential_impulse_rebound(k_p / ball.mass, e, ball);
}

/// Friction and restitution of a ball-on-table contact. The defaults are illustrative
/// (typical table-tennis magnitudes), not identified values: identify your own surface.
struct TableContact {
  double friction = 0.25;     ///< Coulomb coefficient mu, >= 0
  double restitution = 0.90;  ///< normal restitution e, in [0, 1]
  void validate() const {
    detail::require(friction >= 0.0, "TableContact.friction", friction, "a finite value >= 0");
    detail::require(restitution >= 0.0 && restitution <= 1.0, "TableContact.restitution",
                    restitution, "a value in [0, 1]");
  }
};

enum class TableRegime : int { kRolling = 0, kSlipping = 1 };

struct TableRebound {
  ReboundStatus status = ReboundStatus::kOk;
  TableRegime regime = TableRegime::kRolling;
  double alpha = 0.0;    ///< tangential impulse / (m |u_t|)
  ReboundModel model;    ///< constant matrices valid for this impact
  PostImpact out;        ///< the rebound (v+, w+), world frame
};

/// Ball-on-table rebound, Nakashima, Ogawa, Kobayashi, Hayakawa, "Modeling of rebound
/// phenomenon of a rigid ball with friction and elastic effects", ACC 2010 (table model).
/// Rigid sphere (I = kappa m r^2) on a fixed plane with normal n = R e3, incoming relative
/// velocity u = R^T (v- - v_table) with u_z < 0 and local spin s = R^T w-. Normal impulse
/// P_n = m (1 + e) |u_z|. Contact-point slip velocity u_t = (u_x - r s_y, u_y + r s_x).
/// The tangential impulse P_t = -m alpha u_t stops the slip when
///   kappa/(1+kappa) |u_t| <= mu (1+e) |u_z|   -> rolling,  alpha = kappa/(1+kappa) (2/5 shell)
/// otherwise the ball slips through the impact and Coulomb's law caps it:
///   slipping, alpha = mu (1 + e) |u_z| / |u_t|.
/// The matrices are the tangential-impulse structure above with that alpha; they are
/// constant for this impact (alpha depends on the incoming state). A ball not moving into
/// the table (u_z >= 0) gives status not_approaching and out = (v-, w-).
inline TableRebound table_slip_roll(const TableContact& contact, const BallParams& ball,
                                    const Mat3& world_R_table, const Vec3& world_v_table,
                                    const Vec3& v_minus, const Vec3& w_minus) {
  contact.validate();
  ball.validate();
  TableRebound t;
  t.out = PostImpact{v_minus, w_minus};
  if (!world_R_table.allFinite() || !world_v_table.allFinite() || !v_minus.allFinite() ||
      !w_minus.allFinite()) {
    t.status = ReboundStatus::kInvalidInput;
    return t;
  }
  const Vec3 u = world_R_table.transpose() * (v_minus - world_v_table);
  const Vec3 s = world_R_table.transpose() * w_minus;
  const double r = ball.radius, kappa = ball.inertia_ratio, e = contact.restitution;
  const double ut = std::hypot(u.x() - r * s.y(), u.y() + r * s.x());
  const double roll_alpha = kappa / (1.0 + kappa);
  const double cap = contact.friction * (1.0 + e) * std::abs(u.z());
  if (roll_alpha * ut <= cap) {
    t.regime = TableRegime::kRolling;
    t.alpha = roll_alpha;
  } else {
    t.regime = TableRegime::kSlipping;
    t.alpha = cap / ut;
  }
  t.model = tangential_impulse_rebound(t.alpha, e, ball);
  if (!(u.z() < 0.0)) {
    t.status = ReboundStatus::kNotApproaching;
    return t;
  }
  t.out = t.model.apply(world_R_table, world_v_table, v_minus, w_minus);
  return t;
}

}  // namespace juggler::ball
