// CLIK on the shipped semi-humanoid (docs/model.md): rest configuration, tracking of
// case-study-like paddle segments (rest -> impact pose with impact velocity -> rest),
// bad input (NaN, wrong sizes, unreachable targets, invalid options), mimic joints, no
// heap allocation in a step.
#define EIGEN_RUNTIME_NO_MALLOC
#include "alloc_counter.h"
#include "paddle_schedule.h"
#include "juggler/robot/clik.h"
#include "juggler/robot/semi_humanoid.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <kdl/treefksolverpos_recursive.hpp>
#include <kdl/treejnttojacsolver.hpp>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <random>

#include "malloc_counter.h"

using namespace juggler;
using namespace juggler::robot;
using ::testing::HasSubstr;

namespace {

const std::string kShipped = std::string(JUGGLER_SOURCE_DIR) + "/" + semi_humanoid::kUrdfRelativePath;

std::shared_ptr<const RobotModel> shipped_model() {
  static const auto model = semi_humanoid::load_model(kShipped);
  return model;
}

// The shared two-paddle schedule (paddle_schedule.h), planned by planning::MinAccelSegment.
using Schedule = test::PaddleSchedule;
using Impact = test::ScheduledImpact;

GazeTarget gaze_at(double t) {   // a ball-like point moving between the paddles
  GazeTarget g;
  g.active = true;
  g.world_p = Vec3(0.35 + 0.3 * std::sin(3.0 * t), -0.05, 0.25 + 0.15 * std::cos(3.0 * t));
  g.world_v = Vec3(0.9 * std::cos(3.0 * t), 0.0, -0.45 * std::sin(3.0 * t));
  return g;
}

Iso3 frame_pose(const RobotModel& m, const VecX& q, int frame) {
  KinematicsData d(m);
  forward_kinematics(m, d, q);
  return d.world_T_frame[static_cast<std::size_t>(frame)];
}

}  // namespace

TEST(ClikSemiHumanoid, RestConfigurationInsideLimitsWithCamerasOnTheBall) {
  const auto model = shipped_model();
  ASSERT_EQ(model->nq(), semi_humanoid::kNumJoints);
  Clik clik(model, semi_humanoid::clik_frames(), semi_humanoid::clik_options());
  const VecX q = semi_humanoid::rest_configuration(clik);
  const auto targets = semi_humanoid::rest_targets();
  for (int e = 0; e < 2; ++e) {
    const Iso3 T = frame_pose(*model, q, clik.end_effector_frame(e));
    EXPECT_LT((T.translation() - targets[static_cast<std::size_t>(e)].world_p).norm(), 1e-9);
    EXPECT_LT((T.linear() - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-9);
  }
  for (int i = 0; i < model->nq(); ++i) {
    const double range = model->upper_limits()[i] - model->lower_limits()[i];
    if (!std::isfinite(range)) continue;
    EXPECT_GT(q[i] - model->lower_limits()[i], 0.05 * range) << model->joints()[static_cast<std::size_t>(i)].name;
    EXPECT_GT(model->upper_limits()[i] - q[i], 0.05 * range) << model->joints()[static_cast<std::size_t>(i)].name;
  }
  for (const char* base : {"base_x", "base_y", "base_yaw"}) EXPECT_EQ(q[model->require_joint(base)], 0.0) << base;
  // Both cameras see the gaze point (midpoint of the paddles raised 0.3 m) near their axis.
  const Vec3 ball(0.35, 0.0, 0.2);
  for (const char* cam : {semi_humanoid::kLeftCamera, semi_humanoid::kRightCamera}) {
    const Iso3 T = frame_pose(*model, q, model->require_frame(cam));
    const Vec3 d = (ball - T.translation()).normalized();
    EXPECT_GT(d.dot(T.linear().col(2)), std::cos(0.1)) << cam;
  }
  // The paddles are well apart and in front of the torso (no self-collision by geometry).
  const Iso3 torso = frame_pose(*model, q, model->require_frame("torso_link"));
  for (int e = 0; e < 2; ++e) {
    const Vec3 p = torso.inverse() * frame_pose(*model, q, clik.end_effector_frame(e)).translation();
    EXPECT_GT(p.x() - semi_humanoid::kPaddleRadius, 0.12 + 0.1);   // torso half-depth 0.12 m, 0.1 m clearance
  }
}

TEST(ClikSemiHumanoid, KinematicsAgreeWithKdlTreeSolvers) {
  const auto model = shipped_model();
  const RobotDescription d = load_urdf_file(kShipped);
  KDL::TreeFkSolverPos_recursive fk(d.tree);
  KDL::TreeJntToJacSolver jac(d.tree);
  std::mt19937 rng(42);
  KinematicsData data(*model);
  for (int trial = 0; trial < 5; ++trial) {
    VecX q = model->neutral_configuration();
    for (int i = 0; i < q.size(); ++i) q[i] += std::normal_distribution<double>(0.0, 0.4)(rng);
    forward_kinematics(*model, data, q);
    KDL::JntArray qk(static_cast<unsigned>(q.size()));
    qk.data = q;
    for (const char* name : {semi_humanoid::kRightPaddle, semi_humanoid::kLeftPaddle}) {
      const int f = model->require_frame(name);
      KDL::Frame F;
      ASSERT_GE(fk.JntToCart(qk, F, name), 0);
      const Iso3& T = data.world_T_frame[static_cast<std::size_t>(f)];
      for (int r = 0; r < 3; ++r) {
        EXPECT_NEAR(T.translation()[r], F.p[r], 1e-12);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(T.linear()(r, c), F.M(r, c), 1e-12);
      }
      KDL::Jacobian Jk(static_cast<unsigned>(q.size()));
      ASSERT_GE(jac.JntToJac(qk, Jk, name), 0);
      MatX J = MatX::Zero(6, q.size());
      frame_jacobian(*model, data, model->chain_to(f), T.translation(), J);
      EXPECT_LT((J - Jk.data).cwiseAbs().maxCoeff(), 1e-12) << name;
    }
  }
}

TEST(ClikSemiHumanoid, TracksCaseStudySegmentsWithinToleranceAndLimits) {
  const auto model = shipped_model();
  Clik clik(model, semi_humanoid::clik_frames(), semi_humanoid::clik_options());
  const Schedule schedule;
  ASSERT_TRUE(schedule.planned());
  VecX q = semi_humanoid::rest_configuration(clik);
  const double dt = clik.options().dt;
  const int steps = static_cast<int>(std::lround(schedule.t_end / dt));
  std::vector<VecX> history;
  history.reserve(static_cast<std::size_t>(steps) + 1);
  history.push_back(q);
  VecX q_next = q;
  double max_pos = 0, max_ori = 0, peak_speed = 0, peak_accel = 0, max_gaze = 0, worst_margin = 1e9, min_sv = 1e9;
  double max_vel_ratio = 0;
  int degraded = 0;
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt;
    std::array<PoseTarget, 2> targets;
    for (int e = 0; e < 2; ++e) {
      Vec3 acc;
      targets[static_cast<std::size_t>(e)] = schedule.sample(e, t, &acc);
      peak_speed = std::max(peak_speed, targets[static_cast<std::size_t>(e)].world_v.norm());
      peak_accel = std::max(peak_accel, acc.norm());
    }
    const ClikResult r = clik.step(q, targets, gaze_at(t), q_next);
    ASSERT_GE(static_cast<int>(r.status), 0) << to_string(r.status);
    // kSecondaryLimited (the gaze catching up at the start) leaves the paddles intact
    if (r.status != ClikStatus::kOk && r.status != ClikStatus::kSecondaryLimited) ++degraded;
    max_pos = std::max(max_pos, r.max_position_error);
    max_ori = std::max(max_ori, r.max_orientation_error);
    min_sv = std::min(min_sv, r.min_singular_value);
    if (t > 0.3) max_gaze = std::max(max_gaze, r.gaze_error);
    for (int i = 0; i < model->nq(); ++i) {
      max_vel_ratio = std::max(max_vel_ratio, std::abs(clik.qdot()[i]) / model->velocity_limits()[i]);
      const double lo = model->lower_limits()[i], hi = model->upper_limits()[i];
      if (std::isfinite(hi - lo)) worst_margin = std::min(worst_margin, std::min(q_next[i] - lo, hi - q_next[i]) / (hi - lo));
    }
    q = q_next;
    history.push_back(q);
  }
  std::printf("tracking: peak speed %.2f m/s, peak accel %.1f m/s^2, max position error %.3g m, max orientation error "
              "%.3g rad, gaze error %.3g rad, min sv %.3f, joint range margin %.3f, |qdot|/vmax %.2f\n",
              peak_speed, peak_accel, max_pos, max_ori, max_gaze, min_sv, worst_margin, max_vel_ratio);
  EXPECT_GT(peak_speed, 2.0);    // as demanding as case 3 (about 2.2 m/s, 35 m/s^2)
  EXPECT_GT(peak_accel, 30.0);
  EXPECT_LE(max_pos, 1e-4);
  EXPECT_LE(max_ori, 1e-3);
  EXPECT_EQ(degraded, 0);
  EXPECT_GT(worst_margin, 0.0);
  EXPECT_LE(max_vel_ratio, 1.0 + 1e-12);   // the neck may run at its limit while the gaze catches up
  EXPECT_LT(max_gaze, 0.05);
  // At the impact instants: pose and the velocity of the joint motion (central
  // difference of the paddle positions over the two adjacent steps).
  for (const Impact& im : schedule.impacts) {
    const int k = static_cast<int>(std::lround(im.t / dt));
    const int f = clik.end_effector_frame(im.paddle);
    const Iso3 T = frame_pose(*model, history[static_cast<std::size_t>(k)], f);
    const Vec3 v = (frame_pose(*model, history[static_cast<std::size_t>(k) + 1], f).translation() -
                    frame_pose(*model, history[static_cast<std::size_t>(k) - 1], f).translation()) /
                   (2 * dt);
    const double pos_err = (T.translation() - im.state.p).norm();
    const double ori_err = Eigen::AngleAxisd(im.state.q * Quat(T.linear()).conjugate()).angle();
    const double vel_err = (v - im.state.v).norm();
    std::printf("impact t=%.2f paddle %d: position error %.3g m, orientation error %.3g rad, velocity error %.3g m/s\n",
                im.t, im.paddle, pos_err, ori_err, vel_err);
    EXPECT_LE(pos_err, 1e-4);
    EXPECT_LE(ori_err, 1e-3);
    EXPECT_LE(vel_err, 1e-3);
  }
}

TEST(ClikBadInput, NaNTargetsAndConfigurationsAndWrongSizes) {
  const auto model = shipped_model();
  Clik clik(model, semi_humanoid::clik_frames(false), semi_humanoid::clik_options());
  const VecX q = semi_humanoid::rest_configuration(clik);
  VecX q_next = VecX::Constant(q.size(), 7.0);
  auto targets = semi_humanoid::rest_targets();
  targets[1].world_p.y() = std::nan("");
  ClikResult r = clik.step(q, targets, GazeTarget{}, q_next);
  EXPECT_EQ(r.status, ClikStatus::kInvalidInput);
  EXPECT_EQ(q_next, q);
  targets = semi_humanoid::rest_targets();
  targets[0].world_v.x() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(clik.step(q, targets, GazeTarget{}, q_next).status, ClikStatus::kInvalidInput);
  targets = semi_humanoid::rest_targets();
  targets[0].world_q = Quat(0, 0, 0, 0);
  EXPECT_EQ(clik.step(q, targets, GazeTarget{}, q_next).status, ClikStatus::kInvalidInput);
  targets = semi_humanoid::rest_targets();
  VecX q_bad = q;
  q_bad[7] = std::nan("");
  EXPECT_EQ(clik.step(q_bad, targets, GazeTarget{}, q_next).status, ClikStatus::kInvalidInput);
  VecX q_short = q.head(20), q_next_short = q.head(20);
  EXPECT_EQ(clik.step(q_short, targets, GazeTarget{}, q_next_short).status, ClikStatus::kInvalidInput);
  std::array<PoseTarget, 1> one{};
  EXPECT_EQ(clik.step(q, one, GazeTarget{}, q_next).status, ClikStatus::kInvalidInput);
  Clik with_gaze(model, semi_humanoid::clik_frames(true), semi_humanoid::clik_options());
  GazeTarget g;
  g.active = true;
  g.world_p = Vec3(0, std::nan(""), 0);
  EXPECT_EQ(with_gaze.step(q, targets, g, q_next).status, ClikStatus::kInvalidInput);
  EXPECT_STREQ(to_string(ClikStatus::kInvalidInput), "invalid input: NaN/inf or wrong size in q or a target");
}

TEST(ClikBadInput, UnreachableTargetGivesDegradedStatusAndBoundedMotion) {
  const auto model = shipped_model();
  Clik clik(model, semi_humanoid::clik_frames(false), semi_humanoid::clik_options());
  VecX q = semi_humanoid::rest_configuration(clik);
  auto targets = semi_humanoid::rest_targets();
  targets[0].world_p = Vec3(-2.0, -3.0, 1.0);    // 3.7 m away: out of reach
  targets[0].world_q = test::paddle_orientation(2.5, 0.0);
  VecX q_next = q;
  int degraded = 0;
  double worst_vel_ratio = 0, worst_violation = 0, left_err = 0;
  ClikResult r;
  for (int k = 0; k < 3000; ++k) {
    r = clik.step(q, targets, GazeTarget{}, q_next);
    ASSERT_GE(static_cast<int>(r.status), 0);
    if (r.status != ClikStatus::kOk) ++degraded;
    for (int i = 0; i < model->nq(); ++i) {
      worst_vel_ratio = std::max(worst_vel_ratio, std::abs(q_next[i] - q[i]) / clik.options().dt / model->velocity_limits()[i]);
      worst_violation = std::max({worst_violation, model->lower_limits()[i] - q_next[i], q_next[i] - model->upper_limits()[i]});
    }
    if (k > 500) left_err = std::max(left_err, r.position_error[1]);
    q = q_next;
  }
  ASSERT_TRUE(q.allFinite());
  EXPECT_GT(degraded, 2500);
  EXPECT_NE(r.status, ClikStatus::kOk);
  EXPECT_GT(r.max_position_error, 2.0);
  EXPECT_LE(worst_vel_ratio, 1.0 + 1e-9);
  EXPECT_LE(worst_violation, 1e-3);   // joint limits held by weighting, without clamping
  EXPECT_LT(left_err, 1e-2);          // the other paddle keeps its pose approximately
  std::printf("unreachable: final status '%s', sigma_min %.3g, damping %.3g, worst limit violation %.2g rad, left paddle error %.3g m\n",
              to_string(r.status), r.min_singular_value, r.damping, worst_violation, left_err);
}

TEST(ClikBadInput, InvalidOptionsAndNamesAreRejectedWithTheFieldName) {
  auto expect_message = [](const ClikOptions& o, const char* field) {
    try {
      o.validate();
      ADD_FAILURE() << "no exception for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(field));
    }
  };
  ClikOptions o;
  o.dt = 0.0;
  expect_message(o, "ClikOptions::dt = 0.000000: expected a step in (0, 0.1] s");
  o = ClikOptions{};
  o.gain_position = 5000.0;
  expect_message(o, "gain_position");
  o = ClikOptions{};
  o.damping = -1.0;
  expect_message(o, "damping");
  o = ClikOptions{};
  o.limit_buffer = 0.6;
  expect_message(o, "limit_buffer");
  o = ClikOptions{};
  o.velocity_limit_fraction = std::nan("");
  expect_message(o, "velocity_limit_fraction");
  o = ClikOptions{};
  o.joint_weights = {{"torso_yaw", -1.0}};
  expect_message(o, "joint_weights['torso_yaw']");
  const auto model = shipped_model();
  ClikOptions locked = semi_humanoid::clik_options();
  locked.locked_joints.push_back("no_such_joint");
  EXPECT_THROW(Clik(model, semi_humanoid::clik_frames(), locked), std::invalid_argument);
  ClikFrames frames = semi_humanoid::clik_frames();
  frames.end_effectors[1] = "left_paddel";
  try {
    Clik c(model, frames, semi_humanoid::clik_options());
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("no frame (link) named 'left_paddel'"));
  }
  frames.end_effectors.clear();
  EXPECT_THROW(Clik(model, frames, semi_humanoid::clik_options()), std::invalid_argument);
}

TEST(ClikMimic, MimicJointFollowsItsMasterAndTheTargetIsReached) {
  const char* xml = R"(<robot name="mimic_arm">
    <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="tip"/>
    <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
      <limit lower="-3" upper="3" effort="1" velocity="5"/></joint>
    <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
      <limit lower="-3" upper="3" effort="1" velocity="5"/></joint>
    <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.4 0 0"/><axis xyz="0 1 0"/>
      <limit lower="-3" upper="3" effort="1" velocity="5"/><mimic joint="j2" multiplier="-0.5" offset="0.2"/></joint>
    <joint name="j4" type="revolute"><parent link="l3"/><child link="tip"/><origin xyz="0.3 0 0"/><axis xyz="1 0 0"/>
      <limit lower="-3" upper="3" effort="1" velocity="5"/></joint>
  </robot>)";
  const auto model = std::make_shared<const RobotModel>(load_urdf_string(xml));
  ClikFrames frames;
  frames.end_effectors = {"tip"};
  ClikOptions options;
  options.null_space_gain = 0.0;
  Clik clik(model, frames, options);
  // Target: the pose at a configuration that honours the mimic relation (so reachable).
  VecX q_goal(4);
  q_goal << 0.4, -0.6, 0.0, 0.3;
  model->apply_mimic(q_goal);
  const Iso3 T = frame_pose(*model, q_goal, model->require_frame("tip"));
  PoseTarget target;
  target.world_p = T.translation();
  target.world_q = Quat(T.linear());
  VecX q = VecX::Zero(4);
  q << 0.1, -0.2, 0.0, 0.0;
  model->apply_mimic(q);
  const ClikResult r = clik.solve(q, &target, GazeTarget{}, 20000, 1e-9, 1e-9);
  EXPECT_LT(r.max_position_error, 1e-8);
  EXPECT_LT(r.max_orientation_error, 1e-8);
  EXPECT_NEAR(q[2], -0.5 * q[1] + 0.2, 1e-15);
  EXPECT_NEAR(q[1], -0.6, 1e-6);   // 4 joints, 3 independent: the solution is unique nearby
}

TEST(ClikRealTime, NoHeapAllocationInAStep) {
  const auto model = shipped_model();
  Clik clik(model, semi_humanoid::clik_frames(true), semi_humanoid::clik_options());
  VecX q = semi_humanoid::rest_configuration(clik);
  VecX q_next = q;
  auto targets = semi_humanoid::rest_targets();
  targets[0].world_p += Vec3(0.05, -0.05, 0.1);
  GazeTarget gaze = gaze_at(0.2);
  // Also a step that takes the joint-limit second pass and the velocity scaling.
  VecX q_limit = q;
  const int elbow = model->require_joint("r_elbow");
  q_limit[elbow] = model->upper_limits()[elbow] - 0.01;
  auto far = targets;
  far[0].world_p = Vec3(0.0, -0.5, 0.2);
  clik.step(q, targets, gaze, q_next);   // warm-up
  {  // positive control: the malloc count sees one malloc, in either build
    g_mallocs = 0;
    g_count_malloc = true;
    void* volatile p = std::malloc(24);
    g_count_malloc = false;
    std::free(p);
    EXPECT_EQ(g_mallocs.load(), 1u);
  }
  unsigned long new_count = 0;
  ClikResult r1, r2;
  {
    juggler::test::AllocationCounter counter;
    g_mallocs = 0;
    g_count_malloc = true;
    Eigen::internal::set_is_malloc_allowed(false);
    for (int k = 0; k < 100; ++k) r1 = clik.step(q, targets, gaze, q_next);
    r2 = clik.step(q_limit, far, gaze, q_next);
    Eigen::internal::set_is_malloc_allowed(true);
    g_count_malloc = false;
    new_count = counter.count();
  }
  EXPECT_EQ(new_count, 0u);
  EXPECT_EQ(g_mallocs.load(), 0u);
#ifdef JUGGLER_TEST_ASAN
  EXPECT_EQ(g_hooks_installed, 1);   // the count above came from a live hook
#endif
  EXPECT_GE(static_cast<int>(r1.status), 0);
  EXPECT_GT(r2.slowed_joints + (r2.velocity_scale < 1.0 ? 1 : 0), 0);
}
