// Ball model: parameters, aerodynamics (double, float, Jet), closed-form flights and the
// impact reset map with its inverse.
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include <juggler/ball/ball.h>
#include <juggler/core/jet.h>

namespace {
using namespace juggler;
using namespace juggler::ball;

std::mt19937& rng() {
  static std::mt19937 g(20170709u);
  return g;
}
double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng()); }
Vec3 random_vec(double s) { return Vec3(uniform(-s, s), uniform(-s, s), uniform(-s, s)); }
Mat3 random_rotation() {
  Quat q(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
  return q.normalized().toRotationMatrix();
}
std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// ---- parameters ------------------------------------------------------------------------
TEST(BallParams, SpecDefaults) {
  const BallParams b;
  EXPECT_DOUBLE_EQ(b.mass, 2.7e-3);
  EXPECT_DOUBLE_EQ(b.radius, 0.02);
  EXPECT_NEAR(b.kd(), 0.12828, 5e-6);   // docs/model.md section 1: 0.12828 1/m
  EXPECT_NEAR(b.kl(), 5.70e-3, 5e-6);   // docs/model.md section 1: 5.70e-3
  EXPECT_NEAR(b.inertia(), 7.2e-7, 1e-15);
  EXPECT_NO_THROW(b.validate());
}

TEST(BallParams, ValidateNamesTheField) {
  struct Case { const char* field; std::function<void(BallParams&)> set; };
  const Case cases[] = {
      {"mass", [](BallParams& b) { b.mass = -1.0; }},
      {"mass", [](BallParams& b) { b.mass = 0.0; }},
      {"radius", [](BallParams& b) { b.radius = NAN; }},
      {"air_density", [](BallParams& b) { b.air_density = -0.1; }},
      {"drag_coefficient", [](BallParams& b) { b.drag_coefficient = INFINITY; }},
      {"magnus_coefficient", [](BallParams& b) { b.magnus_coefficient = -1.0; }},
      {"inertia_ratio", [](BallParams& b) { b.inertia_ratio = 0.9; }},
  };
  for (const Case& c : cases) {
    BallParams b;
    c.set(b);
    const std::string msg = message_of([&] { b.validate(); });
    EXPECT_NE(msg.find(c.field), std::string::npos) << "message: '" << msg << "'";
    EXPECT_NE(msg.find("expected"), std::string::npos) << msg;
  }
  BallParams bad;
  bad.mass = -1;
  EXPECT_THROW(make_flight_model(bad), std::invalid_argument);
}

// ---- aerodynamics ----------------------------------------------------------------------
TEST(Aerodynamics, AccelerationTerms) {
  const FlightModel<> m(ConstantCoefficients(0.2, 0.01));
  // at rest: gravity only
  EXPECT_LT((m.acceleration<double>(Vec3::Zero(), Vec3(1, 2, 3)) - Vec3(0, 0, -kGravity)).norm(), 1e-15);
  // drag opposes v with magnitude k_d |v|^2; Magnus = k_l w x v
  const Vec3 v(3, -4, 0), w(0, 0, 10);
  const Vec3 a = m.acceleration<double>(v, w);
  const Vec3 expected = Vec3(0, 0, -kGravity) - 0.2 * 5.0 * v + 0.01 * w.cross(v);
  EXPECT_LT((a - expected).norm(), 1e-14);
}

TEST(Aerodynamics, FloatAgreesWithDouble) {
  const FlightModel<> m = make_flight_model(BallParams());
  for (int k = 0; k < 20; ++k) {
    const Vec3 v = random_vec(5), w = random_vec(100);
    const Vec3 ad = m.acceleration<double>(v, w);
    const Vec3T<float> af = m.acceleration<float>(v.cast<float>(), w.cast<float>());
    EXPECT_LT((af.cast<double>() - ad).norm(), 1e-5 * (1 + ad.norm()));
  }
}

// Jacobian oracles: the analytic one (constant policy), the Jet one (function policy)
// and the central-difference one (double-only function policy) agree with central
// differences of the acceleration.
template <typename Model>
void check_jacobian(const Model& m, const Vec3& v, const Vec3& w, double tol) {
  Mat3 dadv, dadw;
  m.acceleration_jacobian(v, w, dadv, dadw);
  const double h = 1e-6;
  for (int j = 0; j < 3; ++j) {
    Vec3 dv = Vec3::Zero();
    dv[j] = h;
    const Vec3 cv = (m.template acceleration<double>(v + dv, w) - m.template acceleration<double>(v - dv, w)) / (2 * h);
    const Vec3 cw = (m.template acceleration<double>(v, w + dv) - m.template acceleration<double>(v, w - dv)) / (2 * h);
    EXPECT_LT((dadv.col(j) - cv).norm(), tol * (1 + cv.norm())) << "column " << j;
    EXPECT_LT((dadw.col(j) - cw).norm(), tol * (1 + cw.norm())) << "column " << j;
  }
}

TEST(Aerodynamics, JacobiansMatchFiniteDifferences) {
  const FlightModel<> constant = make_flight_model(BallParams());
  auto generic = make_flight_model(
      [](const auto& v, const auto&) { using std::sqrt; return 0.1 + 0.02 * sqrt(v.squaredNorm()); },
      [](const auto& v, const auto& w) { return 5e-3 + 1e-4 * (v.dot(w)); });
  auto double_only = make_flight_model_double_only(
      [](const Vec3& v, const Vec3&) { return 0.1 + 0.02 * v.norm(); },
      [](const Vec3& v, const Vec3& w) { return 5e-3 + 1e-4 * v.dot(w); });
  for (int k = 0; k < 10; ++k) {
    const Vec3 v = random_vec(4), w = random_vec(60);
    check_jacobian(constant, v, w, 1e-7);
    check_jacobian(generic, v, w, 1e-7);
    check_jacobian(double_only, v, w, 1e-6);
  }
  // v = 0: d(|v| v)/dv = 0 (no NaN from sqrt at 0)
  Mat3 dadv, dadw;
  constant.acceleration_jacobian(Vec3::Zero(), Vec3::Zero(), dadv, dadw);
  EXPECT_TRUE(dadv.allFinite());
  EXPECT_LT(dadv.norm(), 1e-15);
}

TEST(Aerodynamics, JetThroughAccelerationEqualsAnalyticJacobian) {
  using J = Jet<double, 3>;
  const FlightModel<> m = make_flight_model(BallParams());
  const Vec3 v(1.65, -0.2, 0.05), w(5, -3, 20);
  Vec3T<J> vj;
  for (int i = 0; i < 3; ++i) vj[i] = J(v[i], i);
  const Vec3T<J> a = m.acceleration<J>(vj, w.cast<J>());
  Mat3 dadv, dadw;
  m.acceleration_jacobian(v, w, dadv, dadw);
  for (int i = 0; i < 3; ++i) EXPECT_LT((a[i].v.transpose() - dadv.row(i)).norm(), 1e-14);
}

TEST(Aerodynamics, InvalidModelsAreReported) {
  EXPECT_FALSE(FlightModel<>(ConstantCoefficients(-0.1, 0.0)).valid());
  EXPECT_FALSE(FlightModel<>(ConstantCoefficients(NAN, 0.0)).valid());
  EXPECT_FALSE(FlightModel<>(ConstantCoefficients(0.1, 0.0), -9.81).valid());
  EXPECT_TRUE(make_flight_model(BallParams()).valid());
  EXPECT_NEAR(terminal_speed(0.12828), std::sqrt(9.81 / 0.12828), 1e-12);
}

// ---- state ---------------------------------------------------------------------------
TEST(BallState, VectorRoundTripAndViews) {
  const BallState x(Vec3(1, 2, 3), Vec3(4, 5, 6), Vec3(7, 8, 9));
  BallVector xv = x.vector();
  EXPECT_EQ(BallState::from_vector(xv).vector(), xv);
  EXPECT_EQ(Vec3(velocity(xv)), Vec3(4, 5, 6));
  spin(xv) = Vec3(0, 0, 1);
  EXPECT_EQ(BallState::from_vector(xv).w, Vec3(0, 0, 1));
  EXPECT_EQ(Vec3(position(xv)), x.p);
  BallState bad = x;
  bad.v.y() = NAN;
  EXPECT_FALSE(bad.is_finite());
  EXPECT_TRUE(x.is_finite());
}

// ---- closed-form flights ---------------------------------------------------------------
TEST(ClosedForm, LinearDragSatisfiesItsOdeAndTendsToTheParabola) {
  const BallState x0(Vec3(0.25, 0, 0.4), Vec3(1.65, -0.2, 0.05));
  const double c = 0.3, t = 0.37, h = 1e-5;
  const BallState xp = linear_drag_flight(x0, t + h, c), xm = linear_drag_flight(x0, t - h, c);
  const BallState x = linear_drag_flight(x0, t, c);
  const Vec3 dv = (xp.v - xm.v) / (2 * h), dp = (xp.p - xm.p) / (2 * h);
  EXPECT_LT((dv - (Vec3(0, 0, -kGravity) - c * x.v)).norm(), 1e-8);
  EXPECT_LT((dp - x.v).norm(), 1e-8);
  const BallState tiny = linear_drag_flight(x0, t, 1e-9), parabola = drag_free_flight(x0, t);
  EXPECT_LT((tiny.vector() - parabola.vector()).norm(), 1e-8);
  EXPECT_LT((linear_drag_flight(x0, 0.0, c).vector() - x0.vector()).norm(), 1e-15);
}

// ---- reset map -------------------------------------------------------------------------
TEST(Rebound, ElasticRacketMatchesSpecMatrices) {
  const ReboundModel m = elastic_racket();
  EXPECT_NEAR(m.Avv(0, 0), 0.2963, 5e-5);
  EXPECT_NEAR(m.Avv(1, 1), 0.2963, 5e-5);
  EXPECT_DOUBLE_EQ(m.Avv(2, 2), -0.80);
  EXPECT_NEAR(m.Avw(0, 1), 0.014074, 5e-7);
  EXPECT_NEAR(m.Avw(1, 0), -0.014074, 5e-7);
  EXPECT_NEAR(m.Awv(0, 1), -52.78, 5e-3);
  EXPECT_NEAR(m.Awv(1, 0), 52.78, 5e-3);
  EXPECT_NEAR(m.Aww(0, 0), -0.0556, 5e-5);
  EXPECT_DOUBLE_EQ(m.Aww(2, 2), 1.0);
  EXPECT_TRUE(m.invertible);
  EXPECT_LT((m.Bvv * (Mat3::Identity() - m.Avv) - Mat3::Identity()).norm(), 1e-12);
}

TEST(Rebound, MirrorMatrixIsTheMirrorReflection) {
  const ReboundModel m = ReboundModel::from_matrices(Vec3(1, 1, -1).asDiagonal(), Mat3::Zero(),
                                                     Mat3::Zero(), Mat3::Identity());
  for (int k = 0; k < 50; ++k) {
    const Mat3 R = random_rotation();
    const Vec3 n = R.col(2), vm = random_vec(5), wm = random_vec(50), vc = random_vec(2);
    const PostImpact out = m.apply(R, vc, vm, wm);
    // reflection of the relative velocity in the paddle plane
    const Vec3 rel = vm - vc;
    const Vec3 mirrored = vc + rel - 2.0 * n.dot(rel) * n;
    EXPECT_LT((out.v - mirrored).norm(), 1e-12);
    EXPECT_LT((out.w - wm).norm(), 1e-12);
    EXPECT_NEAR((out.v - vc).norm(), rel.norm(), 1e-12);  // speed kept relative to the paddle
  }
  // the inverse is degenerate: tangential paddle velocity does not reach the ball
  EXPECT_FALSE(m.invertible);
  const Mat3 R = random_rotation();
  const Vec3 vm(1, 0.5, -3), wm = Vec3::Zero(), vc(0.2, -0.1, 0.7);
  const Vec3 vp = m.apply(R, vc, vm, wm).v;
  Vec3 v_ip;
  double residual = -1;
  EXPECT_EQ(m.paddle_velocity_checked(R, vm, vp, wm, v_ip, residual), ReboundStatus::kLeastSquares);
  EXPECT_LT(residual, 1e-12);                                // v+ is still met
  EXPECT_NEAR(R.col(2).dot(v_ip), R.col(2).dot(vc), 1e-12);  // its normal part is the true one
}

TEST(Rebound, InverseReproducesThePaddleVelocity) {
  const ReboundModel racket = elastic_racket();
  double worst = 0;
  for (int k = 0; k < 200; ++k) {
    const Mat3 R = random_rotation();
    const Vec3 vm = random_vec(5), wm = random_vec(100), vc = random_vec(3);
    const PostImpact out = racket.apply(R, vc, vm, wm);
    const Vec3 v_ip = racket.paddle_velocity(R, vm, out.v, wm);
    worst = std::max(worst, (v_ip - vc).norm() / (1 + vc.norm()));
  }
  EXPECT_LT(worst, 1e-12);
  // and any user matrices with I - Avv invertible
  const ReboundModel own = ReboundModel::from_matrices(
      (Mat3() << 0.5, 0.1, 0, -0.05, 0.4, 0.02, 0, 0.03, -0.7).finished(), Mat3::Random() * 0.01,
      Mat3::Random() * 10, Mat3::Random());
  const Mat3 R = random_rotation();
  const Vec3 vm(0.3, -1, -2), wm(10, -5, 3), vc(0.1, 0.2, 0.9);
  Vec3 v_ip;
  double residual = -1;
  EXPECT_EQ(own.paddle_velocity_checked(R, vm, own.apply(R, vc, vm, wm).v, wm, v_ip, residual),
            ReboundStatus::kOk);
  EXPECT_LT((v_ip - vc).norm(), 1e-12);
  EXPECT_LT(residual, 1e-12);
}

TEST(Rebound, JetThroughTheInverseMatchesFiniteDifferences) {
  using J = Jet<double, 3>;
  const ReboundModel racket = elastic_racket();
  const ReboundModelT<J> rj = racket.cast<J>();
  const Mat3 R = random_rotation();
  const Vec3 vm(0.5, -0.2, -2.5), vp(-1.0, 0.3, 2.8), wm(3, -4, 1);
  Vec3T<J> vpj;
  for (int i = 0; i < 3; ++i) vpj[i] = J(vp[i], i);
  const Vec3T<J> v_ip = rj.paddle_velocity(R.cast<J>(), vm.cast<J>(), vpj, wm.cast<J>());
  const double h = 1e-6;
  for (int j = 0; j < 3; ++j) {
    Vec3 d = Vec3::Zero();
    d[j] = h;
    const Vec3 fd = (racket.paddle_velocity(R, vm, vp + d, wm) - racket.paddle_velocity(R, vm, vp - d, wm)) / (2 * h);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(v_ip[i].v[j], fd[i], 1e-7);
  }
}

TEST(Rebound, BadInputIsReported) {
  const ReboundModel racket = elastic_racket();
  Vec3 v_ip;
  double residual;
  EXPECT_EQ(racket.paddle_velocity_checked(Mat3::Identity(), Vec3(NAN, 0, 0), Vec3::Zero(),
                                           Vec3::Zero(), v_ip, residual),
            ReboundStatus::kInvalidInput);
  EXPECT_EQ(racket.paddle_velocity_checked(Mat3::Identity() * INFINITY, Vec3::Zero(), Vec3::Zero(),
                                           Vec3::Zero(), v_ip, residual),
            ReboundStatus::kInvalidInput);
  EXPECT_NE(message_of([] { elastic_racket(-1.0, 0.8); }).find("k_p"), std::string::npos);
  EXPECT_NE(message_of([] { elastic_racket(1.9e-3, 1.5); }).find(" e "), std::string::npos);
  Mat3 nan_matrix = Mat3::Identity();
  nan_matrix(1, 2) = NAN;
  EXPECT_NE(message_of([&] { ReboundModel::from_matrices(Mat3::Identity(), nan_matrix, Mat3::Zero(), Mat3::Zero()); }).find("Avw"),
            std::string::npos);
  TableContact tc;
  tc.friction = -0.1;
  EXPECT_NE(message_of([&] { tc.validate(); }).find("friction"), std::string::npos);
  EXPECT_STRNE(to_string(ReboundStatus::kOk), to_string(ReboundStatus::kLeastSquares));
}

// Ball on table: impulses act at the contact point, so the angular momentum about the
// contact point is conserved (tangential part); rolling ends with zero slip; slipping
// has |P_t| = mu P_n.
TEST(Rebound, TableSlipRollPhysics) {
  const BallParams ball;
  const double m = ball.mass, r = ball.radius, I = ball.inertia();
  TableContact tc;
  tc.friction = 0.25;
  tc.restitution = 0.9;
  int rolling = 0, slipping = 0;
  for (int k = 0; k < 200; ++k) {
    const Mat3 R = random_rotation();
    const Vec3 n = R.col(2);
    Vec3 vm = random_vec(4);
    if (n.dot(vm) > -0.2) vm -= (n.dot(vm) + 0.2 + uniform(0, 3)) * n;  // moving into it
    const Vec3 wm = random_vec(k % 2 ? 30.0 : 300.0), vt = random_vec(0.5) - n.dot(random_vec(0.5)) * n * 0.0;
    const Vec3 v_table = vt - n.dot(vt) * n;  // the table slides in its own plane
    const TableRebound tr = table_slip_roll(tc, ball, R, v_table, vm, wm);
    ASSERT_EQ(tr.status, ReboundStatus::kOk);
    const Vec3 um = vm - v_table, up = tr.out.v - v_table;
    EXPECT_NEAR(n.dot(up), -tc.restitution * n.dot(um), 1e-12);
    const Vec3 rc = r * n;  // contact point -> centre
    const Vec3 Lm = I * wm + m * rc.cross(um), Lp = I * tr.out.w + m * rc.cross(up);
    EXPECT_LT((Lp - Lm).norm(), 1e-12 * (1 + Lm.norm() / (m * r)) * m * r);
    const Vec3 slip = up + tr.out.w.cross(-rc);  // contact-point velocity after
    const Vec3 slip_t = slip - n.dot(slip) * n;
    const Vec3 Pt = m * ((up - n.dot(up) * n) - (um - n.dot(um) * n));
    const double Pn = m * (1 + tc.restitution) * std::abs(n.dot(um));
    if (tr.regime == TableRegime::kRolling) {
      ++rolling;
      EXPECT_LT(slip_t.norm(), 1e-12);
      EXPECT_LE(Pt.norm(), tc.friction * Pn * (1 + 1e-12));
      EXPECT_NEAR(tr.alpha, 0.4, 1e-15);  // kappa / (1 + kappa), shell
    } else {
      ++slipping;
      EXPECT_NEAR(Pt.norm(), tc.friction * Pn, 1e-12 * (1 + Pn));
      EXPECT_GT(slip_t.norm(), 0.0);
    }
  }
  EXPECT_GT(rolling, 10);
  EXPECT_GT(slipping, 10);
  // not approaching: no impact
  const TableRebound away = table_slip_roll(tc, ball, Mat3::Identity(), Vec3::Zero(), Vec3(1, 0, 0.5), Vec3::Zero());
  EXPECT_EQ(away.status, ReboundStatus::kNotApproaching);
  EXPECT_EQ(away.out.v, Vec3(1, 0, 0.5));
  const TableRebound bad = table_slip_roll(tc, ball, Mat3::Identity(), Vec3::Zero(), Vec3(NAN, 0, -1), Vec3::Zero());
  EXPECT_EQ(bad.status, ReboundStatus::kInvalidInput);
}

TEST(Rebound, RacketIsTheTableStructureWithAlphaKvAndSurfaceVelocity) {
  const BallParams ball;
  const ReboundModel racket = elastic_racket();
  const ReboundModel same = tangential_impulse_rebound(1.9e-3 / ball.mass, 0.8, ball);
  EXPECT_LT((racket.Avw - same.Avw).norm() + (racket.Awv - same.Awv).norm(), 1e-15);
  const Vec3 vs = surface_velocity<double>(Vec3(1, 0, 0), Vec3(0, 0, 2), Vec3(0.1, 0, 0));
  EXPECT_LT((vs - Vec3(1, 0.2, 0)).norm(), 1e-15);
}

}  // namespace
