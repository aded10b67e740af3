// juggler::mujoco (docs/mujoco.md): the generated model's kinematics against the library's,
// the contact and fluid mappings against MuJoCo's own dynamics, the calibration, the servo.
#include <gtest/gtest.h>

#include <mujoco/mujoco.h>

#include <kdl/treeidsolver_recursive_newton_euler.hpp>

#include <cmath>
#include <random>

#include <juggler/mujoco/calibrate.h>
#include <juggler/mujoco/model.h>
#include <juggler/mujoco/servo.h>
#include <juggler/mujoco/world.h>
#include <juggler/robot/robot_model.h>
#include <juggler/config/scenario.h>

using namespace juggler;

namespace {

std::shared_ptr<const robot::JugglingRobot> scenario_robot(const std::string& name) {
  const sim::Scenario s = sim::load_scenario(std::string(JUGGLER_SOURCE_DIR) + "/examples/scenarios/" + name);
  return sim::make_robot(s);
}

// The generated model's paddle sites and every body against robot::forward_kinematics at
// 100 random configurations inside the limits (continuous joints in [-pi, pi]).
void check_kinematics(const robot::JugglingRobot& robot) {
  const std::string xml = mujoco::generate_mjcf(robot, mujoco::WorldSetting{});
  mujoco::Model m = mujoco::Model::load(xml);
  const robot::RobotModel& model = *robot.model();
  const std::array<std::string, 2> paddles{robot.description().paddles[0].frame, robot.description().paddles[1].frame};
  const mujoco::JointMap map = mujoco::map_joints(m, model, paddles);
  robot::KinematicsData kd(model);
  std::mt19937 rng(7);
  double worst_p = 0.0, worst_R = 0.0;
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::VectorXd q(model.nq());
    for (int i = 0; i < model.nq(); ++i) {
      double lo = model.lower_limits()[i], hi = model.upper_limits()[i];
      if (!std::isfinite(lo) || !std::isfinite(hi)) lo = -kPi, hi = kPi;
      q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    model.apply_mimic(q);
    robot::forward_kinematics(model, kd, q);
    mujoco::set_configuration(m, map, q);
    for (int k = 0; k < 2; ++k) {
      const robot::Iso3 T = mujoco::site_pose(m, map.paddle_site[static_cast<std::size_t>(k)]);
      const robot::Iso3& ref = kd.world_T_frame[static_cast<std::size_t>(robot.paddle_frame(k))];
      worst_p = std::max(worst_p, (T.translation() - ref.translation()).norm());
      worst_R = std::max(worst_R, (T.linear() - ref.linear()).norm());
    }
    for (int f = 1; f < model.num_frames(); ++f) {
      const int b = m.body(model.frame(f).name);
      ASSERT_GE(b, 0) << model.frame(f).name;
      const Vec3 p(m.data()->xpos[3 * b], m.data()->xpos[3 * b + 1], m.data()->xpos[3 * b + 2]);
      worst_p = std::max(worst_p, (p - kd.world_T_frame[static_cast<std::size_t>(f)].translation()).norm());
    }
  }
  EXPECT_LT(worst_p, 1e-9);
  EXPECT_LT(worst_R, 1e-9);
}

}  // namespace

// The inertias: MuJoCo's gravity torques (qfrc_bias at rest) and mass matrix (armature 0)
// against KDL's recursive Newton-Euler on the same tree, at 20 random configurations. The
// only difference allowed is MuJoCo's boundmass (1e-6 kg on massless frames, about a metre
// from the joints: 1e-5 N m).
void check_dynamics(const robot::JugglingRobot& robot) {
  mujoco::WorldSetting w;
  w.armature = 0.0;
  mujoco::Model m = mujoco::Model::load(mujoco::generate_mjcf(robot, w));
  const robot::RobotModel& model = *robot.model();
  const std::array<std::string, 2> paddles{robot.description().paddles[0].frame, robot.description().paddles[1].frame};
  const mujoco::JointMap map = mujoco::map_joints(m, model, paddles);
  const KDL::Tree& tree = robot.assembled_description().tree;
  KDL::TreeIdSolver_RNE gravity_rne(tree, KDL::Vector(0, 0, -w.gravity)), inertia_rne(tree, KDL::Vector::Zero());
  const unsigned n = tree.getNrOfJoints();
  ASSERT_EQ(static_cast<int>(n), model.nq());
  const int nv = m.model()->nv;
  std::vector<double> M(static_cast<std::size_t>(nv * nv));
  std::mt19937 rng(11);
  double worst_g = 0.0, worst_m = 0.0, largest_g = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q(model.nq());
    for (int i = 0; i < model.nq(); ++i) {
      double lo = model.lower_limits()[i], hi = model.upper_limits()[i];
      if (!std::isfinite(lo) || !std::isfinite(hi)) lo = -kPi, hi = kPi;
      q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    mujoco::set_configuration(m, map, q);
    mj_forward(m.model(), m.data());
    mj_fullM(m.model(), M.data(), m.data()->qM);
    KDL::JntArray kq(n), zero(n), tau(n);
    for (unsigned i = 0; i < n; ++i) kq(i) = q[static_cast<Eigen::Index>(i)];
    ASSERT_GE(gravity_rne.CartToJnt(kq, zero, zero, KDL::WrenchMap(), tau), 0);
    for (unsigned i = 0; i < n; ++i) {
      worst_g = std::max(worst_g, std::abs(m.data()->qfrc_bias[map.dof[i]] - tau(i)));
      largest_g = std::max(largest_g, std::abs(tau(i)));
    }
    for (unsigned j = 0; j < n; ++j) {
      KDL::JntArray e(n);
      e(j) = 1.0;
      ASSERT_GE(inertia_rne.CartToJnt(kq, zero, e, KDL::WrenchMap(), tau), 0);
      for (unsigned i = 0; i < n; ++i)
        worst_m = std::max(worst_m, std::abs(M[static_cast<std::size_t>(map.dof[i] * nv + map.dof[j])] - tau(i)));
    }
  }
  std::printf("dynamics: gravity torques up to %.3g N m, worst difference %.2e N m; mass matrix worst difference %.2e\n", largest_g, worst_g, worst_m);
  EXPECT_GT(largest_g, 1.0);  // the check has something to check
  EXPECT_LT(worst_g, 1e-4);   // N m
  EXPECT_LT(worst_m, 1e-5);   // kg m^2
}

TEST(MujocoModel, CaseStudyRobotDynamicsMatchKdl) { check_dynamics(*scenario_robot("case1.yaml")); }

TEST(MujocoModel, BaxterDynamicsMatchKdl) { check_dynamics(*scenario_robot("baxter_case1.yaml")); }

TEST(MujocoModel, CaseStudyRobotKinematicsMatchTheLibrary) { check_kinematics(*scenario_robot("case1.yaml")); }

TEST(MujocoModel, BaxterKinematicsMatchTheLibrary) { check_kinematics(*scenario_robot("baxter_case1.yaml")); }

TEST(MujocoModel, JointsCarryTheUrdfDynamicsAndInertias) {
  const auto robot = scenario_robot("baxter_case1.yaml");
  mujoco::WorldSetting w;
  w.armature = 0.02;
  mujoco::Model m = mujoco::Model::load(mujoco::generate_mjcf(*robot, w));
  const int j = m.joint("right_s0");
  ASSERT_GE(j, 0);
  const int dof = m.model()->jnt_dofadr[j];
  EXPECT_DOUBLE_EQ(m.model()->dof_damping[dof], 0.7);  // baxter.urdf <dynamics damping="0.7">
  EXPECT_DOUBLE_EQ(m.model()->dof_armature[dof], 0.02);
  // total mass: the URDF's links (boundmass adds 1e-6 kg to massless frames)
  double mass = 0.0;
  for (int b = 1; b < m.model()->nbody; ++b)
    if (b != m.body(mujoco::kBallBody)) mass += m.model()->body_mass[b];
  EXPECT_NEAR(mass, robot->assembled_description().total_mass(), 1e-4);
  // effort limits on the motors
  const int a = mj_name2id(m.model(), mjOBJ_ACTUATOR, "right_s0");
  ASSERT_GE(a, 0);
  EXPECT_DOUBLE_EQ(m.model()->actuator_ctrlrange[2 * a + 1], robot->model()->joints()[robot->model()->require_joint("right_s0")].effort);
}

TEST(MujocoModel, WritesTheMjcfForMujocosViewer) {
  mujoco::Model m = mujoco::Model::load(mujoco::generate_mjcf(mujoco::WorldSetting{}));
  const std::string path = std::string(JUGGLER_BINARY_DIR) + "/test_mujoco_world.xml";
  m.write_mjcf(path);
  mujoco::Model again = mujoco::Model::load(m.mjcf());
  EXPECT_EQ(again.model()->nbody, m.model()->nbody);
  char error[512] = "";
  mjModel* from_file = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
  ASSERT_NE(from_file, nullptr) << error;
  EXPECT_EQ(from_file->ngeom, m.model()->ngeom);
  mj_deleteModel(from_file);
}

TEST(MujocoModel, BadInputIsNamed) {
  EXPECT_THROW(mujoco::Model::load("<mujoco><worldbody><body></mujoco>"), std::runtime_error);
  EXPECT_THROW(mujoco::Model::load(""), std::runtime_error);
  mujoco::WorldSetting w;
  w.ball.mass = -1.0;
  EXPECT_THROW(mujoco::generate_mjcf(w), std::invalid_argument);
  const auto robot = scenario_robot("case1.yaml");
  mujoco::RobotSpec spec;
  spec.description = &robot->assembled_description();
  spec.paddle_frames = {"right_paddle", "no_such_frame"};
  try {
    mujoco::generate_mjcf(spec, mujoco::WorldSetting{});
    ADD_FAILURE() << "a missing paddle frame was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_frame"), std::string::npos) << e.what();
  }
  spec.paddle_frames = {"right_paddle", "left_paddle"};
  spec.paddle_radius = 0.0;
  EXPECT_THROW(mujoco::generate_mjcf(spec, mujoco::WorldSetting{}), std::invalid_argument);
  // a model without the robot's joints: map_joints names the first one missing
  mujoco::Model bare = mujoco::Model::load(mujoco::generate_mjcf(mujoco::WorldSetting{}));
  try {
    mujoco::map_joints(bare, *robot->model(), {"right_paddle", "left_paddle"});
    ADD_FAILURE() << "a model without the robot was mapped";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("base_x"), std::string::npos) << e.what();
  }
}

// --- contact mapping ------------------------------------------------------------------

TEST(MujocoContact, ClosedFormMatchesTheDampedSpring) {
  mujoco::ContactSetting s;
  s.restitution = 0.8;
  s.contact_time = 3.2e-3;
  const mujoco::ContactMapping c = mujoco::map_contact(s);
  ASSERT_EQ(c.status, mujoco::WorldStatus::kOk) << c.reason;
  double e = 0, tc = 0;
  mujoco::contact_response(c.params.stiffness, c.params.damping, s.impedance, e, tc);
  EXPECT_NEAR(e, 0.8, 1e-12);
  EXPECT_NEAR(tc, 3.2e-3, 1e-15);
  // docs/mujoco.md: solref (-1e6, -140) at d = 1 is zeta = 0.07, w0 = 1000 rad/s
  mujoco::contact_response(1e6, 140, 1.0, e, tc);
  const double th = std::asin(0.07), wd = 1000 * std::sqrt(1 - 0.0049);
  EXPECT_NEAR(e, std::exp(-0.07 * (kPi - 2 * th) / std::sqrt(1 - 0.0049)), 1e-12);
  EXPECT_NEAR(tc, (kPi - 2 * th + std::sin(2 * th)) / wd, 1e-15);
}

TEST(MujocoContact, RefusesContactsTheTimestepCannotResolve) {
  mujoco::ContactSetting s;
  s.contact_time = 1e-3;
  s.timestep = 5e-4;  // 2 steps a contact: the setting that gave e = 1.14
  const mujoco::ContactMapping c = mujoco::map_contact(s);
  EXPECT_EQ(c.status, mujoco::WorldStatus::kUnstable);
  EXPECT_NE(c.reason.find("2 timesteps"), std::string::npos) << c.reason;
  mujoco::WorldSetting w;
  w.contact = s;
  EXPECT_THROW(w.validate(), std::invalid_argument);
  s.timestep = 1e-4;
  EXPECT_EQ(mujoco::map_contact(s).status, mujoco::WorldStatus::kOk);
  s.restitution = 1.5;
  EXPECT_EQ(mujoco::map_contact(s).status, mujoco::WorldStatus::kInvalid);
  s.restitution = std::nan("");
  EXPECT_EQ(mujoco::map_contact(s).status, mujoco::WorldStatus::kInvalid);
}

// Drops on the fixed paddle: MuJoCo's effective restitution against the requested one.
TEST(MujocoContact, DropRestitutionMatchesTheRequestedOne) {
  for (double e : {0.6, 0.8, 0.9}) {
    mujoco::WorldSetting w;
    w.contact.restitution = e;
    w.fluid.density = 0.0;  // no air: the bounce alone
    mujoco::Model m = mujoco::Model::load(mujoco::generate_mjcf(w));
    for (double h : {0.3, 1.0}) {
      const mujoco::ImpactSample s = mujoco::simulate_impact(m, Vec3(0.0, 0.0, h + w.ball.radius), Vec3::Zero(), Vec3::Zero());
      ASSERT_TRUE(s.found);
      EXPECT_NEAR(-s.v_plus.z() / s.v_minus.z(), e, 0.015 * e) << "e " << e << " drop " << h;
      EXPECT_NEAR(s.duration, w.contact.contact_time, 0.1 * w.contact.contact_time);
    }
  }
}

// Free flight: the drag and lift MuJoCo applies against the closed form of world.h.
TEST(MujocoFluid, FreeFlightDragAndLiftMatchTheClosedForm) {
  mujoco::WorldSetting w;
  w.fluid = mujoco::FluidSetting::mujoco_defaults();
  w.fluid.angular_drag = 0.0;
  w.floor_height = -50.0;
  mujoco::Model m = mujoco::Model::load(mujoco::generate_mjcf(w));
  const mujoco::SphereAero truth = mujoco::sphere_aero(w.fluid, w.ball);
  EXPECT_NEAR(truth.kd, 1.225 * 0.5 * kPi * 4e-4 / 2.7e-3, 1e-12);
  // the planner's k_d with C_D = 0.45 needs C_blunt = 0.225 (docs/mujoco.md)
  const mujoco::FluidSetting planner = mujoco::FluidSetting::from_planner(w.ball, w.ball.kd(), w.ball.kl());
  EXPECT_NEAR(planner.blunt_drag, 0.225, 1e-12);
  // fall from rest for 0.45 s: analytic terminal-velocity law v(t) = vt tanh(g t / vt)
  const std::vector<mujoco::FlightSample> f =
      mujoco::simulate_flight(m, Vec3(5.0, 0.0, 0.0), Vec3::Zero(), Vec3::Zero(), 0.45, 1e-3);
  ASSERT_FALSE(f.empty());
  const double vt = std::sqrt(w.gravity / truth.kd);
  const double t = f.back().t, v = -f.back().v.z();
  EXPECT_NEAR(v, vt * std::tanh(w.gravity * t / vt), 0.002 * v);
  const double kd_measured = (f.back().a.z() + w.gravity) / (v * v);  // a_z = -g + k_d v^2
  EXPECT_NEAR(kd_measured, truth.kd, 0.03 * truth.kd);
  // spinning throw: lift (C_magnus - 1/2) rho V / m
  const std::vector<mujoco::FlightSample> g =
      mujoco::simulate_flight(m, Vec3(5.0, 0.0, 0.0), Vec3(3.0, 0.0, 2.0), Vec3(0.0, 0.0, 60.0), 0.3, 1e-3);
  ASSERT_FALSE(g.empty());
  for (const auto& s : g) {
    const Vec3 model_a = Vec3(0, 0, -w.gravity) - truth.kd * s.v.norm() * s.v + truth.kl * s.w.cross(s.v);
    EXPECT_LT((s.a - model_a).norm(), 0.03 * (s.a - Vec3(0, 0, -w.gravity)).norm() + 1e-9);
  }
}

// --- calibration ----------------------------------------------------------------------

// A known setting: the fit recovers the requested restitution to 1 % and the drag the
// fluid coefficients give analytically (world.h) to 3 %.
TEST(MujocoCalibrate, RecoversRestitutionAndDragOfAKnownSetting) {
  mujoco::CalibrationOptions o;
  o.world.contact.restitution = 0.8;
  o.world.contact.contact_time = 3.2e-3;
  o.world.fluid = mujoco::FluidSetting::from_planner(o.world.ball, o.world.ball.kd(), o.world.ball.kl());
  const mujoco::Calibration c = mujoco::calibrate(o);
  ASSERT_TRUE(mujoco::usable(c.status)) << mujoco::to_string(c.status);
  EXPECT_NEAR(c.restitution_measured, 0.8, 0.008);
  EXPECT_NEAR(c.e, 0.8, 0.008);
  EXPECT_NEAR(c.kd, c.truth.kd, 0.03 * c.truth.kd);
  EXPECT_NEAR(c.truth.kd, o.world.ball.kd(), 1e-12);  // from_planner round trip
  EXPECT_NEAR(c.kl, c.truth.kl, 0.05 * c.truth.kl);
  // whole flights (positions against the planner's DOPRI5 flight): the same drag
  EXPECT_NEAR(c.kd_flight, c.truth.kd, 0.03 * c.truth.kd);
  EXPECT_NEAR(c.kl_flight, c.truth.kl, 0.05 * c.truth.kl);
  EXPECT_LT(c.trajectory_prediction_error, 2e-3);  // m after 0.5 s (MuJoCo's Euler step's own error)
  // MuJoCo on one thread is deterministic: a second calibration is bit-identical
  const mujoco::Calibration again = mujoco::calibrate(o);
  EXPECT_EQ(again.e, c.e);
  EXPECT_EQ(again.kp, c.kp);
  EXPECT_EQ(again.kd_flight, c.kd_flight);
  EXPECT_EQ(again.kl_flight, c.kl_flight);
  EXPECT_GT(c.kp, 0.0);
  EXPECT_TRUE(std::isfinite(c.impact_cov(0, 0)) && c.impact_cov(0, 0) > 0.0);
  EXPECT_TRUE(std::isfinite(c.flight_cov(0, 0)) && c.flight_cov(0, 0) > 0.0);
}

// --- servo ------------------------------------------------------------------------------

// Computed torque at 1 kHz (zero-order hold) over 1e-4 s physics tracks a joint
// trajectory on the case-study robot: with the model exact, the error obeys
// e'' + kd e' + kp e = (the hold's residue, O(T qddd / kp)), far below a milliradian for a
// 0.1 rad sin^2 at 0.5 Hz on all 14 arm joints, and no torque reaches its effort limit.
TEST(MujocoServo, TracksAJointTrajectory) {
  const auto robot = scenario_robot("case1.yaml");
  mujoco::Model m = mujoco::Model::load(mujoco::generate_mjcf(*robot, mujoco::WorldSetting{}));
  const robot::RobotModel& model = *robot->model();
  const std::array<std::string, 2> paddles{robot->description().paddles[0].frame, robot->description().paddles[1].frame};
  const mujoco::JointMap map = mujoco::map_joints(m, model, paddles);
  mujoco::JointServo servo(m, map, model);
  const Eigen::VectorXd q0 = robot->rest_configuration();
  mujoco::set_configuration(m, map, q0);
  mj_forward(m.model(), m.data());
  const int n = model.nq();
  Eigen::VectorXd q(n), qd(n), qdd(n);
  std::vector<bool> moving(static_cast<std::size_t>(n), false);
  for (int i = 0; i < n; ++i) {
    const std::string& name = model.joints()[static_cast<std::size_t>(i)].name;
    moving[static_cast<std::size_t>(i)] = name.rfind("r_", 0) == 0 || name.rfind("l_", 0) == 0;
  }
  const double A = 0.1, om = kPi;
  double worst = 0.0;
  int saturated = 0;
  const int substeps = 10;  // 1 kHz servo, 1e-4 s physics
  for (int tick = 0; tick < 2000; ++tick) {
    const double t = m.data()->time, s = std::sin(om * t);
    for (int i = 0; i < n; ++i) {
      const double a = moving[static_cast<std::size_t>(i)] ? A : 0.0;
      q[i] = q0[i] + a * s * s;
      qd[i] = a * om * std::sin(2 * om * t);
      qdd[i] = 2 * a * om * om * std::cos(2 * om * t);
    }
    mj_step1(m.model(), m.data());
    const mujoco::ServoStep st = servo.update(q, qd, qdd);
    saturated += st.saturated;
    worst = std::max(worst, st.max_error);
    mj_step2(m.model(), m.data());
    for (int k = 1; k < substeps; ++k) mj_step(m.model(), m.data());
  }
  EXPECT_LT(worst, 1e-3);
  EXPECT_EQ(saturated, 0);
}

// Baxter's shoulder needs 47 of its 50 N m to hold the rest pose against gravity (the real
// arm has a spring): a step of 1 rad there saturates its motor.
TEST(MujocoServo, SaturatesAtTheUrdfEffortLimits) {
  const auto robot = scenario_robot("baxter_case1.yaml");
  mujoco::Model m = mujoco::Model::load(mujoco::generate_mjcf(*robot, mujoco::WorldSetting{}));
  const robot::RobotModel& model = *robot->model();
  const std::array<std::string, 2> paddles{robot->description().paddles[0].frame, robot->description().paddles[1].frame};
  const mujoco::JointMap map = mujoco::map_joints(m, model, paddles);
  mujoco::JointServo servo(m, map, model);
  Eigen::VectorXd q = robot->rest_configuration();
  mujoco::set_configuration(m, map, q);
  mj_step1(m.model(), m.data());
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.nq());
  EXPECT_EQ(servo.update(q, zero, zero).saturated, 0);
  const int s1 = model.require_joint("right_s1");
  q[s1] += 1.0;
  EXPECT_GE(servo.update(q, zero, zero).saturated, 1);  // (M couples the arm: its neighbours too)
  const int a = map.actuator[static_cast<std::size_t>(s1)];
  EXPECT_DOUBLE_EQ(std::abs(m.data()->ctrl[a]), model.joints()[static_cast<std::size_t>(s1)].effort);
}

// The paddle cylinder's top face is the paddle surface: a ball dropped onto the servoed
// case-study robot's right paddle touches it when its centre is one radius above the
// paddle frame along the normal, and bounces back along the normal with about the
// requested restitution (the servoed arm is heavy for a 2.7 g ball).
TEST(MujocoModel, BallBouncesOnTheRobotsPaddleSurface) {
  const auto robot = scenario_robot("case1.yaml");
  mujoco::WorldSetting w;
  w.fluid.density = 0.0;
  mujoco::Model m = mujoco::Model::load(mujoco::generate_mjcf(*robot, w));
  const robot::RobotModel& model = *robot->model();
  const std::array<std::string, 2> paddles{robot->description().paddles[0].frame, robot->description().paddles[1].frame};
  const mujoco::JointMap map = mujoco::map_joints(m, model, paddles);
  mujoco::JointServo servo(m, map, model);
  const Eigen::VectorXd q0 = robot->rest_configuration(), zero = Eigen::VectorXd::Zero(model.nq());
  mujoco::set_configuration(m, map, q0);
  const robot::Iso3 P = mujoco::site_pose(m, map.paddle_site[0]);
  const Vec3 n = P.linear().col(2);
  mjData* d = m.data();
  mujoco::set_ball_state(m, map.ball_joint, ball::BallState(P.translation() + n * (w.ball.radius + 0.05), Vec3::Zero()));
  const int ball_geom = map.ball_geom;
  double deepest = 0.0, vin = 0.0, vout = 0.0;
  Vec3 at_deepest = Vec3::Zero();
  bool touched = false, left = false;
  for (int step = 0; step < 5000 && !left; ++step) {
    mj_step1(m.model(), d);
    if (step % 10 == 0) servo.update(q0, zero, zero);
    bool c = false;
    for (int k = 0; k < d->ncon; ++k)
      if (d->contact[k].geom1 == ball_geom || d->contact[k].geom2 == ball_geom) {
        c = true;
        if (d->contact[k].dist < deepest) {
          deepest = d->contact[k].dist;
          at_deepest = Vec3(d->qpos[map.ball_qpos], d->qpos[map.ball_qpos + 1], d->qpos[map.ball_qpos + 2]);
        }
      }
    const Vec3 v = mujoco::ball_state(m, map.ball_joint).v;
    if (c && !touched) touched = true;
    if (!touched) vin = v.dot(n);
    if (touched && !c) {
      vout = v.dot(n);
      left = true;
    }
    mj_step2(m.model(), d);
  }
  ASSERT_TRUE(left);
  const Vec3 rel = P.inverse() * at_deepest;  // ball centre in the paddle frame
  EXPECT_NEAR(rel.z(), w.ball.radius + deepest, 1e-4);  // centre = radius minus the penetration above the surface
  EXPECT_LT(std::hypot(rel.x(), rel.y()), 1e-3);
  EXPECT_NEAR(-vout / vin, w.contact.restitution, 0.03);
}
