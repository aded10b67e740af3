// Online identification (docs/identification.md): estimation::ModelIdentifier on
// synthetic flights and impacts whose truth is known (drag 20 % above the nominal,
// restitution 0.72 instead of 0.8), and its safeguards.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <juggler/ball/dopri5.h>
#include <juggler/estimation/identification.h>

#include "malloc_counter.h"

namespace {
using namespace juggler;
using estimation::IdentificationOptions;
using estimation::ModelIdentifier;

/// A juggle of synthetic flights: each 0.5 s flight of the true model seen by 200 Hz
/// frames with sigma noise, ended by an impact on a paddle tilted to send the ball back
/// 1.4 m/s horizontally, the true racket (e_true, k_p_true) giving the next flight.
/// Spin-free (the default): the paddle does not slip against the ball, as in the soak,
/// whose plans aim at no spin; else it moves straight up and the racket spins the ball.
struct Juggle {
  ball::BallParams nominal;
  double kd_true, e_true, kp_true, sigma;
  std::mt19937 rng{7};
  double t = 0.0;
  ball::BallState x;
  ball::FlightModel<> truth;
  ball::ReboundModel rebound;

  bool spin_free = true;
  Juggle(double drag_scale, double e, double kp, double sd, bool no_spin = true)
      : kd_true(nominal.kd() * drag_scale), e_true(e), kp_true(kp), sigma(sd), spin_free(no_spin) {
    truth = ball::FlightModel<>(ball::ConstantCoefficients(kd_true, nominal.kl()));
    rebound = ball::elastic_racket(kp_true, e_true, nominal);
    x.p = Vec3(0, 0, 0);
    x.v = Vec3(1.4, 0.0, 2.6);
    x.w = Vec3::Zero();
  }
  /// One flight fed to the identifier as frames, then its impact.
  void flight(ModelIdentifier& id, int k) {
    std::normal_distribution<double> n(0.0, sigma);
    const Mat3 cov = Mat3::Identity() * sigma * sigma;
    const double T = 0.5, dt = 0.005;
    ball::BallState s = x;
    for (int i = 1; i * dt < T - 1e-9; ++i) {
      ASSERT_EQ(ball::integrate_dopri5_fixed(truth, s, dt, 4, s), ball::FlightStatus::kOk);
      id.add_frame(t + i * dt, s.p + Vec3(n(rng), n(rng), n(rng)), cov);
    }
    ASSERT_EQ(ball::integrate_dopri5_fixed(truth, s, T - std::floor(T / dt - 1e-9) * dt, 4, s), ball::FlightStatus::kOk);
    t += T;
    // The impact sends the ball back towards the other paddle, 0.7 m away (the soak's
    // alternating pattern): the paddle's normal along the velocity change.
    const Vec3 wanted((k % 2 ? 1.0 : -1.0) * 1.4, 0.0, 2.6);
    estimation::PaddleAtImpact paddle;
    const Vec3 n_hat = (wanted - s.v).normalized();
    paddle.world_R_paddle = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), n_hat).toRotationMatrix();
    if (spin_free) {
      // the contact point moves with the ball along the surface (no slip: no spin) and
      // along the normal at the speed that gives `wanted` exactly (docs/model.md section 2)
      const double c = s.v.dot(n_hat) + (wanted - s.v).norm() / (1.0 + e_true);
      paddle.world_v_contact = s.v - (s.v.dot(n_hat) - c) * n_hat;
    } else {
      paddle.world_v_contact = Vec3(0, 0, 0.5);  // slip: the racket spins the ball up
    }
    paddle.w_minus = s.w;
    const ball::PostImpact post = rebound.apply(paddle.world_R_paddle, paddle.world_v_contact, s.v, s.w);
    paddle.w_plus = post.w;
    id.end_flight(t, paddle);
    x = s;
    x.v = post.v;
    x.w = post.w;
    x.p.setZero();  // the identifier sees velocities and frames, not where the juggle is
  }
};

IdentificationOptions options() {
  IdentificationOptions o;
  o.enabled = true;
  return o;
}

TEST(Identification, RecoversDragAndRestitutionWithinTheirBands) {
  const ball::BallParams nominal;
  Juggle j(1.2, 0.72, 1.9e-3, 1e-3);
  ModelIdentifier id(options(), nominal, 1.9e-3, 0.8);
  id.reset(0.0, Vec3::Zero());
  for (int k = 0; k < 40; ++k) j.flight(id, k);
  const estimation::ModelEstimate& e = id.estimate();
  EXPECT_EQ(e.flights_fitted, 40);
  EXPECT_EQ(e.impacts_fitted, 39);
  // drag: within 3 sd of the truth, and the sd within the 2 % evidence rule
  EXPECT_TRUE(e.drag.identified);
  EXPECT_LT(std::abs(e.drag.value - j.kd_true), 3.0 * e.drag.sd) << e.drag.value << " vs " << j.kd_true;
  EXPECT_LT(e.drag.sd, 0.02 * j.kd_true);
  EXPECT_EQ(e.drag.evidence, 20);  // the window
  // restitution: within 3 sd, sd below 0.02
  EXPECT_TRUE(e.restitution.identified);
  EXPECT_LT(std::abs(e.restitution.value - 0.72), 3.0 * e.restitution.sd + 1e-4) << e.restitution.value;
  // the planner's model has reached the estimates within the change-rate limit
  EXPECT_NEAR(e.model_kd, e.drag.value, 0.03 * e.drag.value);
  EXPECT_NEAR(e.model_e, e.restitution.value, 0.03 * e.restitution.value);
  EXPECT_LT(std::abs(e.model_kd / j.kd_true - 1.0), 0.03);
  EXPECT_LT(std::abs(e.model_e / 0.72 - 1.0), 0.03);
  // spin-free juggling: the lift has (almost) no evidence and is held at the nominal value
  EXPECT_FALSE(e.lift.identified);
  EXPECT_DOUBLE_EQ(e.model_kl, nominal.kl());
  EXPECT_GT(e.lift.sd, 0.02 * nominal.kl());
  // the update hands over the current model
  ball::FlightModel<> f;
  ball::ReboundModel r;
  ASSERT_TRUE(id.take_update(f, r));
  EXPECT_DOUBLE_EQ(f.coefficients.drag, e.model_kd);
  EXPECT_NEAR(r.Avv(2, 2), -e.model_e, 1e-15);
  EXPECT_FALSE(id.take_update(f, r));  // taken
}

TEST(Identification, SpinMakesTheLiftObservable) {
  // The racket slips and spins the ball up (tens of rad/s): the Magnus force shows, the
  // lift's evidence passes the rule, and the later flights fit k_l too.
  const ball::BallParams nominal;
  Juggle j(1.2, 0.72, 1.9e-3, 1e-3, false);
  IdentificationOptions o = options();
  o.max_relative_sd = 0.05;  // 20 flights see k_l to ~2.5 %
  ModelIdentifier id(o, nominal, 1.9e-3, 0.8);
  id.reset(0.0, Vec3::Zero());
  for (int k = 0; k < 40; ++k) j.flight(id, k);
  const estimation::ModelEstimate& e = id.estimate();
  EXPECT_TRUE(e.lift.identified) << e.lift.value << " sd " << e.lift.sd << " evidence " << e.lift.evidence << " k_p "
                                 << e.tangential.value << " sd " << e.tangential.sd;
  EXPECT_GT(e.lift.evidence, 0);
  EXPECT_LT(std::abs(e.lift.value - nominal.kl()), 3.0 * e.lift.sd) << e.lift.value << " sd " << e.lift.sd;
  EXPECT_LT(std::abs(e.drag.value - j.kd_true), 3.0 * e.drag.sd);
  EXPECT_LT(std::abs(e.restitution.value - 0.72), 3.0 * e.restitution.sd + 1e-4);
  // the slip makes the tangential gain observable too
  EXPECT_TRUE(e.tangential.identified);
  EXPECT_LT(std::abs(e.tangential.value - 1.9e-3), 3.0 * e.tangential.sd + 1e-6) << e.tangential.value;
}

TEST(Identification, SafeguardsHoldTheModelUntilTheEvidenceIsThere) {
  const ball::BallParams nominal;
  Juggle j(1.2, 0.72, 1.9e-3, 1e-3);
  IdentificationOptions o = options();
  o.min_flights = 6;
  o.min_impacts = 6;
  o.max_change = 0.01;
  ModelIdentifier id(o, nominal, 1.9e-3, 0.8);
  id.reset(0.0, Vec3::Zero());
  double kd_before = nominal.kd(), e_before = 0.8;
  for (int k = 0; k < 12; ++k) {
    j.flight(id, k);
    const estimation::ModelEstimate& e = id.estimate();
    if (k + 1 < o.min_flights) {  // minimum evidence: nothing changes before min_flights flights
      EXPECT_FALSE(e.drag.identified);
      EXPECT_DOUBLE_EQ(e.model_kd, nominal.kd());
    }
    if (e.impacts_fitted < o.min_impacts) {
      EXPECT_DOUBLE_EQ(e.model_e, 0.8);
    }
    // change-rate limit: at most 1 % per impact
    EXPECT_LE(std::abs(e.model_kd - kd_before), 0.01 * kd_before * (1 + 1e-12));
    EXPECT_LE(std::abs(e.model_e - e_before), 0.01 * e_before * (1 + 1e-12));
    kd_before = e.model_kd;
    e_before = e.model_e;
  }
  EXPECT_GT(id.estimate().model_kd, nominal.kd());  // moving towards the truth
  EXPECT_LT(id.estimate().model_e, 0.8);
}

TEST(Identification, BoundsClampTheModelAndTheSwitchKeepsItNominal) {
  const ball::BallParams nominal;
  {  // drag 3x the nominal: the estimate says so, the model stops at the bound (2x)
    Juggle j(3.0, 0.8, 1.9e-3, 1e-3);
    IdentificationOptions o = options();
    o.max_change = 1.0;
    ModelIdentifier id(o, nominal, 1.9e-3, 0.8);
    id.reset(0.0, Vec3::Zero());
    for (int k = 0; k < 12; ++k) j.flight(id, k);
    EXPECT_NEAR(id.estimate().drag.value, j.kd_true, 0.03 * j.kd_true);
    EXPECT_DOUBLE_EQ(id.estimate().model_kd, 2.0 * nominal.kd());
  }
  {  // update_model off: the estimates are reported, the model stays nominal
    Juggle j(1.2, 0.72, 1.9e-3, 1e-3);
    IdentificationOptions o = options();
    o.update_model = false;
    ModelIdentifier id(o, nominal, 1.9e-3, 0.8);
    id.reset(0.0, Vec3::Zero());
    for (int k = 0; k < 10; ++k) j.flight(id, k);
    EXPECT_TRUE(id.estimate().drag.identified);
    EXPECT_DOUBLE_EQ(id.estimate().model_kd, nominal.kd());
    EXPECT_DOUBLE_EQ(id.estimate().model_e, 0.8);
    ball::FlightModel<> f;
    ball::ReboundModel r;
    EXPECT_FALSE(id.take_update(f, r));
  }
}

TEST(Identification, BadInputIsIgnoredAndNamedAtSetup) {
  const ball::BallParams nominal;
  Juggle j(1.2, 0.72, 1.9e-3, 1e-3);
  ModelIdentifier id(options(), nominal, 1.9e-3, 0.8);
  id.reset(0.0, Vec3::Zero());
  // garbage frames between good flights change nothing
  for (int k = 0; k < 8; ++k) {
    id.add_frame(std::nan(""), Vec3::Zero(), Mat3::Identity());
    id.add_frame(j.t + 0.001, Vec3::Constant(INFINITY), Mat3::Identity());
    id.add_frame(j.t + 0.002, Vec3::Zero(), -Mat3::Identity());  // not positive definite
    j.flight(id, k);
  }
  EXPECT_EQ(id.estimate().flights_fitted, 8);
  EXPECT_LT(std::abs(id.estimate().drag.value / j.kd_true - 1.0), 0.03);
  // a flight with too few frames is skipped, not fitted
  id.end_flight(j.t + 0.01, estimation::PaddleAtImpact());
  EXPECT_EQ(id.estimate().flights_skipped, 1);
  id.end_flight(std::nan(""), estimation::PaddleAtImpact());  // ignored
  EXPECT_EQ(id.estimate().flights_skipped, 1);

  const auto message = [&](IdentificationOptions o) {
    try {
      ModelIdentifier bad(o, nominal, 1.9e-3, 0.8);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  IdentificationOptions o = options();
  o.min_flights = 30;  // above window_flights
  EXPECT_NE(message(o).find("IdentificationOptions.min_flights"), std::string::npos) << message(o);
  o = options();
  o.max_change = std::nan("");
  EXPECT_NE(message(o).find("max_change"), std::string::npos);
  o = options();
  o.restitution_bounds = {0.9, 0.5};
  EXPECT_NE(message(o).find("restitution_bounds"), std::string::npos);
  EXPECT_THROW(ModelIdentifier(options(), nominal, -1.0, 0.8), std::invalid_argument);
}

TEST(Identification, EndFlightDoesNotAllocate) {
  const ball::BallParams nominal;
  Juggle j(1.2, 0.72, 1.9e-3, 1e-3);
  ModelIdentifier id(options(), nominal, 1.9e-3, 0.8);
  id.reset(0.0, Vec3::Zero());
  for (int k = 0; k < 3; ++k) j.flight(id, k);  // warm-up
  g_mallocs = 0;
  g_count_malloc = true;
  for (int k = 3; k < 10; ++k) j.flight(id, k);  // frames, fits, updates (the juggle itself allocates nothing)
  ball::FlightModel<> f;
  ball::ReboundModel r;
  (void)id.take_update(f, r);
  g_count_malloc = false;
  EXPECT_EQ(g_mallocs.load(), 0u);
}

}  // namespace
