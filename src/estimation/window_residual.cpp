// The window fit's residuals and Jacobian, and the flight with its state-transition
// matrix (include/juggler/estimation/window_residual.h, docs/estimation.md).
#include <juggler/estimation/window_residual.h>

#include <cmath>

#include <juggler/ball/dopri5.h>

namespace juggler::estimation {

namespace {
using Tab = ball::detail::Dopri5Tableau;
using M36 = Eigen::Matrix<double, 3, 6>;

// The flight state with its sensitivities to (v, w) at the reference time:
// P = d p / d (v_ref, w), V = d v / d (v_ref, w); d p / d p_ref = I, d v / d p_ref = 0
// (the flight does not depend on the position).
struct Point {
  Vec3 p, v;
  M36 P, V;
};

// The variational right-hand side K = (d a / d v) V + [0, d a / d w] for constant
// coefficients, written out: (d a / d v) c = k_l w x c - k_d (|v| c + v (v . c) / |v|),
// d a / d w = -k_l [v]x (about 2x faster than the generic 3x3 products).
inline void sensitivity_rhs(double kd, double kl, const Vec3& w, const Vec3& v, const M36& V, M36& K) {
  const double speed = v.norm();
  const double inv = speed > 0.0 ? 1.0 / speed : 0.0;
  for (int c = 0; c < 6; ++c) {
    const Vec3 col = V.col(c);
    K.col(c) = kl * w.cross(col) - kd * (speed * col + (v.dot(col) * inv) * v);
  }
  K(1, 3) -= kl * v.z();  // + k_l e_j x v
  K(2, 3) += kl * v.y();
  K(0, 4) += kl * v.z();
  K(2, 4) -= kl * v.x();
  K(0, 5) -= kl * v.y();
  K(1, 5) += kl * v.x();
}

// One fixed Dormand-Prince step of signed size h (six stages, the fifth-order solution;
// b2 = b7 = 0) of the state and its variational equations P' = V, V' = A_v V + [0 A_w].
inline void step_with_sensitivity(const ball::FlightModel<>& model, const Vec3& w, double h, Point& s) {
  Vec3 a1, a2, a3, a4, a5, a6, v2, v3, v4, v5, v6;
  M36 K1, K2, K3, K4, K5, K6, V2, V3, V4, V5, V6;
  const double kd = model.coefficients.drag, kl = model.coefficients.lift, g = model.gravity;
  auto eval = [&](const Vec3& vs, const M36& Vs, Vec3& a, M36& K) {
    a = (-kd * vs.norm()) * vs + kl * w.cross(vs);
    a.z() -= g;
    sensitivity_rhs(kd, kl, w, vs, Vs, K);
  };
  eval(s.v, s.V, a1, K1);
  v2 = s.v + (h * Tab::a21) * a1;
  V2 = s.V + (h * Tab::a21) * K1;
  eval(v2, V2, a2, K2);
  v3 = s.v + h * (Tab::a31 * a1 + Tab::a32 * a2);
  V3 = s.V + h * (Tab::a31 * K1 + Tab::a32 * K2);
  eval(v3, V3, a3, K3);
  v4 = s.v + h * (Tab::a41 * a1 + Tab::a42 * a2 + Tab::a43 * a3);
  V4 = s.V + h * (Tab::a41 * K1 + Tab::a42 * K2 + Tab::a43 * K3);
  eval(v4, V4, a4, K4);
  v5 = s.v + h * (Tab::a51 * a1 + Tab::a52 * a2 + Tab::a53 * a3 + Tab::a54 * a4);
  V5 = s.V + h * (Tab::a51 * K1 + Tab::a52 * K2 + Tab::a53 * K3 + Tab::a54 * K4);
  eval(v5, V5, a5, K5);
  v6 = s.v + h * (Tab::a61 * a1 + Tab::a62 * a2 + Tab::a63 * a3 + Tab::a64 * a4 + Tab::a65 * a5);
  V6 = s.V + h * (Tab::a61 * K1 + Tab::a62 * K2 + Tab::a63 * K3 + Tab::a64 * K4 + Tab::a65 * K5);
  eval(v6, V6, a6, K6);
  // p' = v: the position stages are the velocity stages.
  s.p += h * (Tab::b1 * s.v + Tab::b3 * v3 + Tab::b4 * v4 + Tab::b5 * v5 + Tab::b6 * v6);
  s.P += h * (Tab::b1 * s.V + Tab::b3 * V3 + Tab::b4 * V4 + Tab::b5 * V5 + Tab::b6 * V6);
  s.v += h * (Tab::b1 * a1 + Tab::b3 * a3 + Tab::b4 * a4 + Tab::b5 * a5 + Tab::b6 * a6);
  s.V += h * (Tab::b1 * K1 + Tab::b3 * K3 + Tab::b4 * K4 + Tab::b5 * K5 + Tab::b6 * K6);
}

// The same step without sensitivities (the acceleration written out for constant
// coefficients, as FlightModel::acceleration computes it).
inline void step_plain(const ball::FlightModel<>& model, const Vec3& w, double h, Vec3& p, Vec3& v) {
  const double kd = model.coefficients.drag, kl = model.coefficients.lift, g = model.gravity;
  auto acc = [&](const Vec3& u) {
    Vec3 a = (-kd * u.norm()) * u + kl * w.cross(u);
    a.z() -= g;
    return a;
  };
  const Vec3 a1 = acc(v);
  const Vec3 v2 = v + (h * Tab::a21) * a1;
  const Vec3 a2 = acc(v2);
  const Vec3 v3 = v + h * (Tab::a31 * a1 + Tab::a32 * a2);
  const Vec3 a3 = acc(v3);
  const Vec3 v4 = v + h * (Tab::a41 * a1 + Tab::a42 * a2 + Tab::a43 * a3);
  const Vec3 a4 = acc(v4);
  const Vec3 v5 = v + h * (Tab::a51 * a1 + Tab::a52 * a2 + Tab::a53 * a3 + Tab::a54 * a4);
  const Vec3 a5 = acc(v5);
  const Vec3 v6 = v + h * (Tab::a61 * a1 + Tab::a62 * a2 + Tab::a63 * a3 + Tab::a64 * a4 + Tab::a65 * a5);
  const Vec3 a6 = acc(v6);
  p += h * (Tab::b1 * v + Tab::b3 * v3 + Tab::b4 * v4 + Tab::b5 * v5 + Tab::b6 * v6);
  v += h * (Tab::b1 * a1 + Tab::b3 * a3 + Tab::b4 * a4 + Tab::b5 * a5 + Tab::b6 * a6);
}

// Equal steps covering dt, none longer than max_step (1e-9 slack so that a frame
// interval equal to max_step is one step).
inline int step_count(double dt, double max_step) {
  const double k = std::ceil(std::abs(dt) / max_step - 1e-9);
  return k < 1.0 ? 1 : static_cast<int>(k);
}
}  // namespace

bool WindowResidual::operator()(const double* theta, double* r, double* J) const {
  if (problem_ == nullptr || problem_->model == nullptr || problem_->frames == nullptr || problem_->count < 1 ||
      problem_->count > kMaxWindowFrames || !(problem_->max_step > 0.0))
    return false;
  const WindowProblem& pb = *problem_;
  const ball::FlightModel<>& model = *pb.model;
  const int n = pb.count, m = 3 * n + 3;
  const Eigen::Map<const ball::BallVector> th(theta);
  const ball::BallVector x = pb.anchor + pb.scale.cwiseProduct(th);
  const Vec3 w = x.segment<3>(6);
  const Vec3 sp = pb.scale.segment<3>(0), sv = pb.scale.segment<3>(3), sw = pb.scale.segment<3>(6);
  double t = pb.frames[n - 1].t;
  if (J == nullptr) {
    Vec3 p = x.segment<3>(0), v = x.segment<3>(3);
    for (int k = n - 1; k >= 0; --k) {
      const WindowFrame& f = pb.frames[k];
      const double dt = f.t - t;
      if (dt != 0.0) {
        const int steps = step_count(dt, pb.max_step);
        const double h = dt / steps;
        for (int i = 0; i < steps; ++i) step_plain(model, w, h, p, v);
        t = f.t;
      }
      Eigen::Map<Vec3>(r + 3 * k) = f.whitening * (p - f.world_p);
    }
  } else {
    Eigen::Map<Eigen::MatrixXd> Jm(J, m, 9);
    Point s{x.segment<3>(0), x.segment<3>(3), M36::Zero(), M36::Zero()};
    s.V.leftCols<3>().setIdentity();
    for (int k = n - 1; k >= 0; --k) {
      const WindowFrame& f = pb.frames[k];
      const double dt = f.t - t;
      if (dt != 0.0) {
        const int steps = step_count(dt, pb.max_step);
        const double h = dt / steps;
        for (int i = 0; i < steps; ++i) step_with_sensitivity(model, w, h, s);
        t = f.t;
      }
      Eigen::Map<Vec3>(r + 3 * k) = f.whitening * (s.p - f.world_p);
      Jm.block<3, 3>(3 * k, 0) = f.whitening * sp.asDiagonal();
      Jm.block<3, 3>(3 * k, 3).noalias() = f.whitening * s.P.leftCols<3>() * sv.asDiagonal();
      Jm.block<3, 3>(3 * k, 6).noalias() = f.whitening * s.P.rightCols<3>() * sw.asDiagonal();
    }
    Jm.block<3, 6>(3 * n, 0).setZero();
    Jm.block<3, 3>(3 * n, 6) = pb.prior_whitening * sw.asDiagonal();
  }
  Eigen::Map<Vec3>(r + 3 * n) = pb.prior_whitening * (w - pb.prior_mean);
  for (int i = 0; i < m; ++i)
    if (!std::isfinite(r[i])) return false;
  if (J != nullptr)
    for (int i = 0; i < 9 * m; ++i)
      if (!std::isfinite(J[i])) return false;
  return true;
}

bool propagate(const ball::FlightModel<>& model, const ball::BallState& x0, double duration, double max_step,
               ball::BallState& x1, Eigen::Matrix<double, 9, 9>* phi) {
  x1 = x0;
  if (phi != nullptr) phi->setIdentity();
  if (!model.valid() || !x0.is_finite() || !std::isfinite(duration) || !(max_step > 0.0) ||
      !(std::abs(duration) / max_step < 1e7))
    return false;
  if (duration == 0.0) return true;
  const int steps = step_count(duration, max_step);
  const double h = duration / steps;
  if (phi == nullptr) {
    Vec3 p = x0.p, v = x0.v;
    for (int i = 0; i < steps; ++i) step_plain(model, x0.w, h, p, v);
    if (!p.allFinite() || !v.allFinite()) return false;
    x1.p = p;
    x1.v = v;
    return true;
  }
  Point s{x0.p, x0.v, M36::Zero(), M36::Zero()};
  s.V.leftCols<3>().setIdentity();
  for (int i = 0; i < steps; ++i) step_with_sensitivity(model, x0.w, h, s);
  if (!s.p.allFinite() || !s.v.allFinite() || !s.P.allFinite() || !s.V.allFinite()) {
    phi->setIdentity();
    return false;
  }
  x1.p = s.p;
  x1.v = s.v;
  phi->block<3, 6>(0, 3) = s.P;
  phi->block<3, 6>(3, 3) = s.V;
  return true;
}

}  // namespace juggler::estimation
