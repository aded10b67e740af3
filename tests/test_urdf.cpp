// URDF -> KDL loader and tree kinematics (docs/model.md): hand-computed forward kinematics of
// a toy URDF, the public robot descriptions in examples/robot (counts, chains,
// mimic, root inertia, forward kinematics against an independent composition of the
// URDF's joint origins and axes), geometric Jacobians against central differences, and
// every malformed-file case.
#include "juggler/robot/robot_model.h"
#include "juggler/robot/urdf_loader.h"
#include "juggler/core/file_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <kdl/chain.hpp>
#include <kdl/treefksolverpos_recursive.hpp>
#include <tinyxml.h>

#include <sys/stat.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <sstream>

using namespace juggler;
using namespace juggler::robot;
using ::testing::HasSubstr;
using ::testing::Not;

namespace {

const std::string kUrdfDir = std::string(JUGGLER_ROBOT_DIR) + "/";
const std::string kShipped = std::string(JUGGLER_SOURCE_DIR) + "/examples/robot/semi_humanoid.urdf";

// A toy robot: a root link with an inertia, revolute, prismatic, continuous, fixed and a
// mimic joint; round numbers so that the transforms can be written by hand.
const char* kToy = R"(<?xml version="1.0"?>
<robot name="toy">
  <link name="base">
    <inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/></inertial>
  </link>
  <link name="l1"><inertial><origin xyz="0.5 0 0" rpy="0 0 1.5707963267948966"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial></link>
  <link name="l2"/>
  <link name="l3"/>
  <link name="tip"/>
  <link name="finger"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="3"/>
  </joint>
  <joint name="j2" type="prismatic">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.5" effort="100" velocity="1"/>
  </joint>
  <joint name="j3" type="continuous">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="j4" type="fixed">
    <parent link="l3"/><child link="tip"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="j5" type="revolute">
    <parent link="l1"/><child link="finger"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="2"/>
    <mimic joint="j1" multiplier="-0.5" offset="0.1"/>
  </joint>
</robot>)";

Iso3 pose_of(const RobotModel& m, const KinematicsData& d, const std::string& frame) {
  return d.world_T_frame[static_cast<std::size_t>(m.require_frame(frame))];
}

// ---- an independent forward kinematics straight from the URDF XML ------------------
// TinyXML reads origins and axes; transforms are composed with Eigen: parent_T_child(q)
// = Trans(xyz) Rz(yaw) Ry(pitch) Rx(roll) Motion(axis, q).
struct XmlJoint { std::string name, type, parent, child; Iso3 origin; Vec3 axis; };
Vec3 vec3_attr(const TiXmlElement* e, const char* attr, const Vec3& fallback) {
  if (!e || !e->Attribute(attr)) return fallback;
  std::istringstream in(e->Attribute(attr));
  Vec3 v;
  in >> v.x() >> v.y() >> v.z();
  return v;
}
std::vector<XmlJoint> read_xml_joints(const std::string& path) {
  TiXmlDocument doc(path.c_str());
  EXPECT_TRUE(doc.LoadFile()) << path;
  std::vector<XmlJoint> out;
  for (const TiXmlElement* e = doc.FirstChildElement("robot")->FirstChildElement("joint"); e;
       e = e->NextSiblingElement("joint")) {
    XmlJoint j;
    j.name = e->Attribute("name");
    j.type = e->Attribute("type");
    j.parent = e->FirstChildElement("parent")->Attribute("link");
    j.child = e->FirstChildElement("child")->Attribute("link");
    const TiXmlElement* o = e->FirstChildElement("origin");
    const Vec3 xyz = vec3_attr(o, "xyz", Vec3::Zero()), rpy = vec3_attr(o, "rpy", Vec3::Zero());
    j.origin = Eigen::Translation3d(xyz) * Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) *
               Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) * Eigen::AngleAxisd(rpy.x(), Vec3::UnitX());
    j.axis = vec3_attr(e->FirstChildElement("axis"), "xyz", Vec3::UnitX()).normalized();
    out.push_back(j);
  }
  return out;
}
std::map<std::string, Iso3> compose_fk(const std::vector<XmlJoint>& joints, const std::string& root,
                                       const std::map<std::string, double>& q) {
  std::map<std::string, Iso3> world_T;
  world_T[root] = Iso3::Identity();
  bool grew = true;
  while (grew) {
    grew = false;
    for (const auto& j : joints) {
      if (world_T.count(j.child) || !world_T.count(j.parent)) continue;
      Iso3 motion = Iso3::Identity();
      const double qi = q.count(j.name) ? q.at(j.name) : 0.0;
      if (j.type == "revolute" || j.type == "continuous") motion = Eigen::AngleAxisd(qi, j.axis);
      if (j.type == "prismatic") motion = Eigen::Translation3d(qi * j.axis);
      world_T[j.child] = world_T[j.parent] * j.origin * motion;
      grew = true;
    }
  }
  return world_T;
}

double pose_distance(const Iso3& a, const Iso3& b) {
  return std::max((a.translation() - b.translation()).cwiseAbs().maxCoeff(),
                  (a.linear() - b.linear()).cwiseAbs().maxCoeff());
}

VecX random_configuration(const RobotModel& m, std::mt19937& rng) {
  VecX q(m.nq());
  for (int i = 0; i < m.nq(); ++i) {
    double lo = m.lower_limits()[i], hi = m.upper_limits()[i];
    if (!std::isfinite(lo) || !std::isfinite(hi)) { lo = -kPi; hi = kPi; }
    q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  m.apply_mimic(q);
  return q;
}

// Central differences of forward kinematics vs the geometric Jacobian.
double jacobian_fd_error(const RobotModel& m, int frame, const VecX& q) {
  KinematicsData d(m);
  forward_kinematics(m, d, q);
  const Iso3 T = d.world_T_frame[static_cast<std::size_t>(frame)];
  MatX J = MatX::Zero(6, m.nq());
  frame_jacobian(m, d, m.chain_to(frame), T.translation(), J);
  const double h = 1e-6;
  double worst = 0.0;
  for (int i = 0; i < m.nq(); ++i) {
    VecX qp = q, qm = q;
    qp[i] += h;
    qm[i] -= h;
    forward_kinematics(m, d, qp);
    const Iso3 Tp = d.world_T_frame[static_cast<std::size_t>(frame)];
    forward_kinematics(m, d, qm);
    const Iso3 Tm = d.world_T_frame[static_cast<std::size_t>(frame)];
    const Vec3 v = (Tp.translation() - Tm.translation()) / (2 * h);
    const Eigen::AngleAxisd dR(Tp.linear() * Tm.linear().transpose());
    const Vec3 w = dR.angle() * dR.axis() / (2 * h);
    worst = std::max(worst, (J.col(i).head<3>() - v).cwiseAbs().maxCoeff());
    worst = std::max(worst, (J.col(i).tail<3>() - w).cwiseAbs().maxCoeff());
  }
  return worst;
}

std::string xml_with(const std::string& joints_and_links) {
  return "<robot name=\"bad\">" + joints_and_links + "</robot>";
}
std::string load_error(const std::string& xml, const UrdfLoadOptions& options = {}) {
  try {
    load_urdf_string(xml, options);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no exception)";
}

}  // namespace

TEST(UrdfToy, CountsLimitsMimicAndRootInertia) {
  const RobotDescription d = load_urdf_string(kToy);
  EXPECT_EQ(d.name, "toy");
  EXPECT_EQ(d.root_link, "base");
  EXPECT_EQ(d.tree.getNrOfSegments(), 5u);
  EXPECT_EQ(d.tree.getNrOfJoints(), 4u);
  ASSERT_EQ(d.num_joints(), 4);
  const JointInfo& j1 = d.joints[static_cast<std::size_t>(d.joint_index("j1"))];
  EXPECT_EQ(j1.kind, JointKind::kRevolute);
  EXPECT_DOUBLE_EQ(j1.lower, -2.0);
  EXPECT_DOUBLE_EQ(j1.upper, 2.0);
  EXPECT_DOUBLE_EQ(j1.velocity, 3.0);
  EXPECT_DOUBLE_EQ(j1.effort, 10.0);
  const JointInfo& j3 = d.joints[static_cast<std::size_t>(d.joint_index("j3"))];
  EXPECT_EQ(j3.kind, JointKind::kContinuous);
  EXPECT_FALSE(j3.has_position_limits());
  const JointInfo& j5 = d.joints[static_cast<std::size_t>(d.joint_index("j5"))];
  EXPECT_EQ(j5.mimic_of, d.joint_index("j1"));
  EXPECT_DOUBLE_EQ(j5.mimic_multiplier, -0.5);
  EXPECT_DOUBLE_EQ(j5.mimic_offset, 0.1);
  EXPECT_EQ(d.fixed_joints, std::vector<std::string>{"j4"});
  // Root inertia kept beside the tree; l1's inertia moved to its link origin (parallel
  // axes: COM at 0.5 on x adds m d^2 = 0.25 to iyy and izz) and rotated by 90 deg on z.
  ASSERT_TRUE(d.root_has_inertia);
  EXPECT_DOUBLE_EQ(d.root_inertia.getMass(), 2.0);
  EXPECT_NEAR(d.root_inertia.getCOG().z(), 0.1, 1e-15);
  EXPECT_DOUBLE_EQ(d.total_mass(), 3.0);
  const KDL::RigidBodyInertia& I1 = GetTreeElementSegment(d.tree.getSegment("l1")->second).getInertia();
  const KDL::RotationalInertia Io = I1.getRotationalInertia();   // about the link origin
  EXPECT_NEAR(Io.data[0], 0.02, 1e-12);          // ixx <- iyy (rotated 90 deg on z)
  EXPECT_NEAR(Io.data[4], 0.01 + 0.25, 1e-12);   // iyy <- ixx + m d^2
  EXPECT_NEAR(Io.data[8], 0.03 + 0.25, 1e-12);
}

TEST(UrdfToy, ForwardKinematicsEqualsHandComputedTransforms) {
  const RobotDescription d = load_urdf_string(kToy);
  const RobotModel m(d);
  KinematicsData data(m);
  VecX q(4);
  q[d.joint_index("j1")] = kPi / 2;   // l1 x axis -> world y
  q[d.joint_index("j2")] = 0.25;       // slide along l1 x
  q[d.joint_index("j3")] = kPi / 2;   // about l3 z = l2 -y (rpy roll 90 deg)
  m.apply_mimic(q);
  EXPECT_DOUBLE_EQ(q[d.joint_index("j5")], -0.5 * kPi / 2 + 0.1);
  forward_kinematics(m, data, q);
  // l1: at (0, 0, 1), rotated 90 deg about z.
  Iso3 l1 = pose_of(m, data, "l1");
  EXPECT_LT((l1.translation() - Vec3(0, 0, 1)).norm(), 1e-12);
  Mat3 Rz90;
  Rz90 << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  EXPECT_LT((l1.linear() - Rz90).cwiseAbs().maxCoeff(), 1e-12);
  // l2: (1 + 0.25) along l1 x = world y.
  EXPECT_LT((pose_of(m, data, "l2").translation() - Vec3(0, 1.25, 1)).norm(), 1e-12);
  // l3: R = Rz90 * Rx90 * Rz90; tip 0.2 along l3 x.
  Mat3 Rx90;
  Rx90 << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  const Mat3 R3 = Rz90 * Rx90 * Rz90;
  Mat3 R3_hand;   // columns: l3 axes in the world, worked out by hand
  R3_hand << 0, 0, 1, 0, -1, 0, 1, 0, 0;
  EXPECT_LT((R3 - R3_hand).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((pose_of(m, data, "l3").linear() - R3_hand).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((pose_of(m, data, "tip").translation() - Vec3(0, 1.25, 1.2)).norm(), 1e-12);
  // finger: 0.1 along l1 y = world -x, rotated by the mimic angle about z.
  const double a = 0.5 * kPi + (-0.5 * kPi / 2 + 0.1);
  EXPECT_LT((pose_of(m, data, "finger").translation() - Vec3(-0.1, 0, 1)).norm(), 1e-12);
  EXPECT_NEAR(pose_of(m, data, "finger").linear()(0, 0), std::cos(a), 1e-12);
  EXPECT_NEAR(pose_of(m, data, "finger").linear()(1, 0), std::sin(a), 1e-12);
}

TEST(UrdfFiles, LoadFromFileEqualsLoadFromString) {
  std::ifstream in(kUrdfDir + "panda.urdf");
  std::stringstream text;
  text << in.rdbuf();
  const RobotDescription a = load_urdf_file(kUrdfDir + "panda.urdf");
  const RobotDescription b = load_urdf_string(text.str());
  EXPECT_EQ(a.tree.getNrOfSegments(), b.tree.getNrOfSegments());
  ASSERT_EQ(a.num_joints(), b.num_joints());
  for (int i = 0; i < a.num_joints(); ++i) EXPECT_EQ(a.joints[static_cast<std::size_t>(i)].name, b.joints[static_cast<std::size_t>(i)].name);
  EXPECT_THAT(load_error("<robot"), HasSubstr("XML error at line"));
  try {
    load_urdf_file(kUrdfDir + "no_such_robot.urdf");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("no_such_robot.urdf': cannot open (No such file or directory)"));
  }
}

struct ChainCase { const char* tip; unsigned segments, joints; };
struct FileCase {
  const char* file;
  const char* root;
  unsigned segments, joints;
  std::vector<ChainCase> chains;
};

class PublicUrdf : public ::testing::TestWithParam<FileCase> {};

TEST_P(PublicUrdf, CountsChainsAndForwardKinematicsAgainstAnIndependentComposition) {
  const FileCase& c = GetParam();
  const RobotDescription d = load_urdf_file(kUrdfDir + c.file);
  EXPECT_EQ(d.root_link, c.root);
  EXPECT_EQ(d.tree.getNrOfSegments(), c.segments);
  EXPECT_EQ(d.tree.getNrOfJoints(), c.joints);
  for (const ChainCase& ch : c.chains) {
    KDL::Chain chain;
    ASSERT_TRUE(d.tree.getChain(c.root, ch.tip, chain)) << ch.tip;
    EXPECT_EQ(chain.getNrOfSegments(), ch.segments) << ch.tip;
    EXPECT_EQ(chain.getNrOfJoints(), ch.joints) << ch.tip;
  }
  const RobotModel m(d);
  KinematicsData data(m);
  KDL::TreeFkSolverPos_recursive kdl_fk(d.tree);
  const auto xml_joints = read_xml_joints(kUrdfDir + c.file);
  std::mt19937 rng(20170709);
  for (int trial = 0; trial < 5; ++trial) {
    const VecX q = random_configuration(m, rng);
    forward_kinematics(m, data, q);
    std::map<std::string, double> qmap;
    for (int i = 0; i < m.nq(); ++i) qmap[m.joints()[static_cast<std::size_t>(i)].name] = q[i];
    const auto world_T = compose_fk(xml_joints, c.root, qmap);
    KDL::JntArray qk(static_cast<unsigned>(m.nq()));
    qk.data = q;
    double worst = 0.0, worst_kdl = 0.0;
    for (int f = 0; f < m.num_frames(); ++f) {
      const std::string& name = m.frame(f).name;
      ASSERT_TRUE(world_T.count(name)) << name;
      worst = std::max(worst, pose_distance(data.world_T_frame[static_cast<std::size_t>(f)], world_T.at(name)));
      KDL::Frame F;
      ASSERT_GE(kdl_fk.JntToCart(qk, F, name), 0);
      Iso3 T = Iso3::Identity();
      for (int r = 0; r < 3; ++r) {
        T.translation()[r] = F.p[r];
        for (int s = 0; s < 3; ++s) T.linear()(r, s) = F.M(r, s);
      }
      worst_kdl = std::max(worst_kdl, pose_distance(data.world_T_frame[static_cast<std::size_t>(f)], T));
    }
    EXPECT_LT(worst, 1e-12) << c.file << " trial " << trial;
    EXPECT_LT(worst_kdl, 1e-12) << c.file << " trial " << trial;
    for (const ChainCase& ch : c.chains) EXPECT_LT(jacobian_fd_error(m, m.require_frame(ch.tip), q), 1e-6) << ch.tip;
  }
}

INSTANTIATE_TEST_SUITE_P(
    SharedData, PublicUrdf,
    ::testing::Values(
        FileCase{"panda.urdf", "panda_link0", 12, 9,
                 {{"panda_link8", 8, 7}, {"panda_hand", 9, 7}, {"panda_hand_tcp", 10, 7}, {"panda_leftfinger", 10, 8},
                  {"panda_rightfinger", 10, 8}}},
        FileCase{"ur5_robot.urdf", "world", 10, 6, {{"tool0", 8, 6}, {"ee_link", 8, 6}, {"wrist_3_link", 7, 6}, {"base", 2, 0}}},
        FileCase{"baxter.urdf", "base", 56, 19,
                 {{"left_gripper", 12, 7}, {"right_gripper", 12, 7}, {"left_hand_link", 10, 7}, {"right_hand_link", 10, 7},
                  {"l_gripper_l_finger_tip", 13, 8}, {"r_gripper_r_finger_tip", 13, 8}, {"head", 2, 1}}}),
    [](const ::testing::TestParamInfo<FileCase>& info) {
      std::string n = info.param.file;
      return n.substr(0, n.find('.'));
    });

TEST(UrdfFiles, MimicJointsAndRootInertiaOfTheRealRobots) {
  const RobotDescription panda = load_urdf_file(kUrdfDir + "panda.urdf");
  const int f2 = panda.joint_index("panda_finger_joint2");
  ASSERT_GE(f2, 0);
  EXPECT_EQ(panda.joints[static_cast<std::size_t>(f2)].mimic_of, panda.joint_index("panda_finger_joint1"));
  EXPECT_DOUBLE_EQ(panda.joints[static_cast<std::size_t>(f2)].mimic_multiplier, 1.0);
  EXPECT_DOUBLE_EQ(panda.joints[static_cast<std::size_t>(f2)].mimic_offset, 0.0);
  ASSERT_TRUE(panda.root_has_inertia);
  EXPECT_DOUBLE_EQ(panda.root_inertia.getMass(), 0.629769);
  const RobotDescription baxter = load_urdf_file(kUrdfDir + "baxter.urdf");
  EXPECT_FALSE(baxter.root_has_inertia);
  int mimics = 0;
  for (const auto& j : baxter.joints)
    if (j.is_mimic()) {
      ++mimics;
      EXPECT_DOUBLE_EQ(j.mimic_multiplier, -1.0) << j.name;
    }
  EXPECT_EQ(mimics, 2);
  const RobotDescription ur5 = load_urdf_file(kUrdfDir + "ur5_robot.urdf");
  for (const auto& j : ur5.joints) EXPECT_FALSE(j.is_mimic());
}

TEST(UrdfShipped, SemiHumanoidHas21JointsAndPaddleFrames) {
  const RobotDescription d = load_urdf_file(kShipped);
  EXPECT_EQ(d.num_joints(), 21);
  for (const char* frame : {"right_paddle", "left_paddle", "camera_left_optical", "camera_right_optical", "gaze_frame"})
    EXPECT_TRUE(d.tree.getSegment(frame) != d.tree.getSegments().end()) << frame;
  for (const auto& j : d.joints) {
    EXPECT_TRUE(std::isfinite(j.velocity) && j.velocity > 0.0) << j.name;
    if (j.kind != JointKind::kContinuous) {
      EXPECT_LT(j.lower, j.upper) << j.name;
    }
  }
  const RobotModel m(d);
  KDL::Chain arm;
  ASSERT_TRUE(d.tree.getChain("world", "right_paddle", arm));
  EXPECT_EQ(arm.getNrOfJoints(), 12u);   // base 3 + torso 2 + arm 7
  std::mt19937 rng(6);
  for (int trial = 0; trial < 3; ++trial) {
    const VecX q = random_configuration(m, rng);
    for (const char* f : {"right_paddle", "left_paddle", "camera_left_optical"})
      EXPECT_LT(jacobian_fd_error(m, m.require_frame(f), q), 1e-6) << f;
  }
}

TEST(UrdfToy, JacobianWithMimicFoldedEqualsFiniteDifferencesThroughTheMimicRelation) {
  const RobotDescription d = load_urdf_string(kToy);
  const RobotModel m(d);
  KinematicsData data(m);
  VecX q(4);
  q << 0.3, 0.2, -0.7, 0.0;
  m.apply_mimic(q);
  const int finger = m.require_frame("finger");
  forward_kinematics(m, data, q);
  MatX J = MatX::Zero(6, 4);
  frame_jacobian(m, data, m.chain_to(finger), data.world_T_frame[static_cast<std::size_t>(finger)].translation(), J);
  fold_mimic_columns(m, J);
  const int j1 = d.joint_index("j1");
  const double h = 1e-6;
  VecX qp = q, qm = q;
  qp[j1] += h;
  qm[j1] -= h;
  m.apply_mimic(qp);
  m.apply_mimic(qm);
  forward_kinematics(m, data, qp);
  const Iso3 Tp = data.world_T_frame[static_cast<std::size_t>(finger)];
  forward_kinematics(m, data, qm);
  const Iso3 Tm = data.world_T_frame[static_cast<std::size_t>(finger)];
  const Eigen::AngleAxisd dR(Tp.linear() * Tm.linear().transpose());
  EXPECT_LT((J.col(j1).head<3>() - (Tp.translation() - Tm.translation()) / (2 * h)).norm(), 1e-6);
  EXPECT_LT((J.col(j1).tail<3>() - dR.angle() * dR.axis() / (2 * h)).norm(), 1e-6);
  EXPECT_NEAR(J(5, j1), 1.0 - 0.5, 1e-12);   // d(angle)/dq1 = 1 + multiplier
  EXPECT_EQ(J.col(d.joint_index("j5")).norm(), 0.0);
}

// <dynamics damping friction> is kept for physics engines (docs/mujoco.md); a negative
// value is refused with the joint named.
TEST(Urdf, JointDynamicsAreKept) {
  const std::string links = R"(<link name="a"/><link name="b"/>)";
  const RobotDescription d = load_urdf_string(xml_with(links + R"(<joint name="j" type="revolute"><parent link="a"/>
    <child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="5" velocity="2"/>
    <dynamics damping="0.7" friction="0.25"/></joint>)"));
  ASSERT_EQ(d.num_joints(), 1);
  EXPECT_DOUBLE_EQ(d.joints[0].damping, 0.7);
  EXPECT_DOUBLE_EQ(d.joints[0].friction, 0.25);
  const std::string e = load_error(xml_with(links + R"(<joint name="j" type="revolute"><parent link="a"/>
    <child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="5" velocity="2"/>
    <dynamics damping="-0.7"/></joint>)"));
  EXPECT_THAT(e, HasSubstr("joint 'j'"));
  EXPECT_THAT(e, HasSubstr("damping"));
}

// ---- malformed descriptions: each message names the element and the problem --------
TEST(UrdfMalformed, UnknownParentLink) {
  const std::string e = load_error(xml_with(R"(<link name="a"/><link name="b"/>
    <joint name="j" type="fixed"><parent link="ghost"/><child link="b"/></joint>)"));
  EXPECT_THAT(e, HasSubstr("joint 'j'"));
  EXPECT_THAT(e, HasSubstr("parent link 'ghost' is not defined"));
}

TEST(UrdfMalformed, Cycle) {
  const std::string e = load_error(xml_with(R"(<link name="root"/><link name="a"/><link name="b"/>
    <joint name="j0" type="fixed"><parent link="root"/><child link="c"/></joint>
    <joint name="ja" type="fixed"><parent link="b"/><child link="a"/></joint>
    <joint name="jb" type="fixed"><parent link="a"/><child link="b"/></joint>)"));
  // 'c' is undefined: the first problem reported
  EXPECT_THAT(e, HasSubstr("child link 'c' is not defined"));
  const std::string cycle = load_error(xml_with(R"(<link name="root"/><link name="a"/><link name="b"/>
    <joint name="ja" type="fixed"><parent link="b"/><child link="a"/></joint>
    <joint name="jb" type="fixed"><parent link="a"/><child link="b"/></joint>)"));
  EXPECT_THAT(cycle, HasSubstr("links form a cycle"));
  EXPECT_THAT(cycle, HasSubstr("'a'"));
  EXPECT_THAT(cycle, HasSubstr("'b'"));
  const std::string all = load_error(xml_with(R"(<link name="a"/><link name="b"/>
    <joint name="ja" type="fixed"><parent link="b"/><child link="a"/></joint>
    <joint name="jb" type="fixed"><parent link="a"/><child link="b"/></joint>)"));
  EXPECT_THAT(all, HasSubstr("links form a cycle"));
  EXPECT_THAT(all, HasSubstr("no root link"));
  const std::string two_parents = load_error(xml_with(R"(<link name="r"/><link name="a"/><link name="b"/>
    <joint name="j1" type="fixed"><parent link="r"/><child link="a"/></joint>
    <joint name="j2" type="fixed"><parent link="r"/><child link="b"/></joint>
    <joint name="j3" type="fixed"><parent link="a"/><child link="b"/></joint>)"));
  EXPECT_THAT(two_parents, HasSubstr("link 'b' has two parent joints, 'j2' and 'j3'"));
}

TEST(UrdfMalformed, MissingAxis) {
  const std::string xml = xml_with(R"(<link name="a"/><link name="b"/>
    <joint name="elbow" type="revolute"><parent link="a"/><child link="b"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>)");
  const std::string e = load_error(xml);
  EXPECT_THAT(e, HasSubstr("joint 'elbow' of type revolute has no <axis>"));
  UrdfLoadOptions lenient;
  lenient.require_axis = false;   // URDF's own default (1, 0, 0)
  const RobotDescription d = load_urdf_string(xml, lenient);
  EXPECT_EQ(d.num_joints(), 1);
  EXPECT_THAT(load_error(xml_with(R"(<link name="a"/><link name="b"/>
    <joint name="slide" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>)")),
              HasSubstr("joint 'slide': <axis> has norm 0, below KDL's 1e-6"));
}

TEST(UrdfMalformed, UnsupportedJointTypes) {
  for (const char* type : {"floating", "planar"}) {
    const std::string e = load_error(xml_with(std::string(R"(<link name="a"/><link name="b"/>
      <joint name="free" type=")") + type + R"("><parent link="a"/><child link="b"/></joint>)"));
    EXPECT_THAT(e, HasSubstr(std::string("joint 'free' has type ") + type + ": unsupported"));
  }
  EXPECT_THAT(load_error(xml_with(R"(<link name="a"/><link name="b"/>
      <joint name="odd" type="spherical"><parent link="a"/><child link="b"/></joint>)")),
              HasSubstr("joint 'odd' has unknown type 'spherical'"));
}

TEST(UrdfMalformed, LimitsMimicNamesAndNumbers) {
  EXPECT_THAT(load_error(xml_with(R"(<link name="a"/><link name="b"/>
    <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <limit lower="1" upper="-1" effort="1" velocity="1"/></joint>)")),
              HasSubstr("joint 'j': <limit> lower (1) is greater than upper (-1)"));
  EXPECT_THAT(load_error(xml_with(R"(<link name="a"/><link name="b"/>
    <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint>)")),
              HasSubstr("joint 'j' of type revolute has no <limit>"));
  EXPECT_THAT(load_error(xml_with(R"(<link name="a"/><link name="b"/>
    <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="-3"/></joint>)")),
              HasSubstr("joint 'j': <limit velocity=\"-3\"> must be a finite number > 0"));
  EXPECT_THAT(load_error(xml_with(R"(<link name="a"/><link name="b"/>
    <joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <mimic joint="nobody"/></joint>)")),
              HasSubstr("joint 'j' mimics joint 'nobody', which is not defined"));
  EXPECT_THAT(load_error(xml_with(R"(<link name="a"/><link name="b"/>
    <joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0 nan 0"/></joint>)")),
              HasSubstr("joint 'j': <origin xyz=\"0 nan 0\"> is not three finite numbers"));
  EXPECT_THAT(load_error(xml_with(R"(<link name="a"/><link name="a"/>)")), HasSubstr("link 'a' is defined more than once"));
  EXPECT_THAT(load_error(xml_with(R"(<link name="a"/><link name="b"/>)")), HasSubstr("several root links ('a', 'b')"));
  EXPECT_THAT(load_error("<robt/>"), HasSubstr("no <robot> element"));
  EXPECT_THAT(load_error(xml_with("")), HasSubstr("the robot has no <link>"));
  EXPECT_THAT(load_error(xml_with(R"(<link name="a"/><link name="b"/>
    <joint name="j" type="fixed"><child link="b"/></joint>)")),
              HasSubstr("joint 'j' has no <parent link="));
}

// ---- hardening (docs/bad_input.md): inputs that used to crash, pass silently or mislead --------
namespace {

// A planar chain of `links` links (links - 1 continuous joints about z, each 1 mm along x).
std::string planar_chain(int links) {
  std::string xml = "<robot name=\"chain\">";
  for (int i = 0; i < links; ++i) xml += "<link name=\"l" + std::to_string(i) + "\"/>";
  for (int i = 1; i < links; ++i)
    xml += "<joint name=\"j" + std::to_string(i) + "\" type=\"continuous\"><parent link=\"l" + std::to_string(i - 1) +
           "\"/><child link=\"l" + std::to_string(i) + "\"/><origin xyz=\"0.001 0 0\"/><axis xyz=\"0 0 1\"/></joint>";
  return xml + "</robot>";
}

std::string one_link_with(const std::string& inertial) {
  return xml_with(R"(<link name="a"/><link name="b">)" + inertial + R"(</link>
    <joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint>)");
}

std::string write_temp(const std::string& name, const std::string& bytes) {
  const std::string path = std::string(JUGGLER_BINARY_DIR) + "/test_urdf_" + name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

// The deepest element nesting of a parsed TinyXML document (the root element counts 1),
// walked with an explicit stack.
int dom_depth(const TiXmlDocument& doc) {
  int deepest = 0;
  std::vector<std::pair<const TiXmlNode*, int>> stack;
  for (const TiXmlElement* e = doc.FirstChildElement(); e; e = e->NextSiblingElement()) stack.emplace_back(e, 1);
  while (!stack.empty()) {
    const auto [node, depth] = stack.back();
    stack.pop_back();
    deepest = std::max(deepest, depth);
    for (const TiXmlElement* c = node->FirstChildElement(); c; c = c->NextSiblingElement()) stack.emplace_back(c, depth + 1);
  }
  return deepest;
}

// A random document TinyXML accepts, built from the constructs the loader's depth scan
// must read exactly as TinyXML does: quoted and unquoted attributes holding '<', '>',
// "</" and entities, text with entities, comments and CDATA holding tags, unknown nodes,
// declarations inside elements, and TinyXML's "&#x...x;" entity quirk, which swallows
// everything up to the ';' (tags included).
void random_element(std::mt19937& rng, int depth, int max_depth, std::string& out) {
  auto pick = [&](int n) { return static_cast<int>(rng() % static_cast<unsigned>(n)); };
  static const char* attrs[] = {R"( a="x</b>y")", R"( b='<c d="1">')", " c=plain", R"( d="&lt;&#60;&amp;")",
                                R"( e='a>b/>c')", R"( f="&quot;")", " g = \"1\" "};
  static const char* fillers[] = {"text &amp; more", "<!-- <x> </x> </a> -->", "<![CDATA[ <y></y></a> ]]>",
                                  "<!DOCTYPE z [ <!ELEMENT z ANY> ]>", "<?php echo 1; ?>", "<?xml version='1.0' ?>",
                                  "&#x<q><r><s>x;", "&#123;", "<empty/>", "<e2 k='v'/>"};
  const std::string name = "n" + std::to_string(depth);
  out += "<" + name;
  unsigned used = 0;   // distinct attributes (TinyXML stops at a repeated one)
  for (int k = pick(3); k > 0; --k) {
    const int a = pick(7);
    if (!(used & (1u << a))) out += attrs[a];
    used |= 1u << a;
  }
  if (depth >= max_depth || pick(8) == 0) {
    out += depth >= max_depth ? "></" + name + ">" : "/>";
    return;
  }
  out += ">";
  for (int k = 1 + pick(3); k > 0; --k) {
    if (pick(3) == 0) out += fillers[pick(10)];
    else random_element(rng, depth + 1, max_depth, out);
    out += pick(2) ? "\n" : "";
  }
  out += "</" + name + ">";
}

}  // namespace

TEST(UrdfHardening, A10000LinkChainIsRefusedPastTheDepthLimitAndA1000LinkChainLoads) {
  const std::string deep = load_error(planar_chain(10000));
  EXPECT_THAT(deep, HasSubstr("the kinematic tree is 10000 links deep (root 'l0' to link 'l9999')"));
  EXPECT_THAT(deep, HasSubstr("more than UrdfLoadOptions::max_tree_depth = 1000"));
  EXPECT_THAT(load_error(planar_chain(1001)), HasSubstr("1001 links deep"));
  // At the limit: loaded, copied (KDL copies recurse per level), flattened, and its
  // forward kinematics is the closed form of a planar chain: with every joint at t the
  // tip is at 1 mm * sum_{k=1..n} (cos(k t), sin(k t)) (link l0 at the origin).
  const RobotDescription d = load_urdf_string(planar_chain(1000));
  ASSERT_EQ(d.num_joints(), 999);
  const KDL::Tree copy = d.tree;
  EXPECT_EQ(copy.getNrOfSegments(), 999u);
  const RobotModel m(d);
  KinematicsData data(m);
  const double t = 0.003;
  forward_kinematics(m, data, VecX::Constant(999, t));
  Vec3 expected = Vec3::Zero();
  for (int k = 1; k <= 999; ++k) expected += 0.001 * Vec3(std::cos((k - 1) * t), std::sin((k - 1) * t), 0.0);
  // (joint k sits 1 mm along x of link k-1, whose angle is (k-1) t)
  EXPECT_LT((pose_of(m, data, "l999").translation() - expected).norm(), 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(pose_of(m, data, "l999").linear()).angle(), std::fmod(999 * t, 2 * kPi), 1e-9);
  UrdfLoadOptions shallow;
  shallow.max_tree_depth = 10;
  EXPECT_THAT(load_error(planar_chain(11), shallow), HasSubstr("11 links deep"));
  EXPECT_EQ(load_urdf_string(planar_chain(10), shallow).num_joints(), 9);
}

TEST(UrdfHardening, FortyThousandNestedElementsAreRefusedBeforeTinyXmlRecurses) {
  std::string xml = "<robot name=\"deep\">";
  for (int i = 0; i < 40000; ++i) xml += "<a>";
  for (int i = 0; i < 40000; ++i) xml += "</a>";
  xml += "</robot>";
  EXPECT_GT(xml.size(), 280000u);
  const std::string e = load_error(xml);
  EXPECT_THAT(e, HasSubstr("elements nested more than 64 deep at line 1, column 209"));   // the 65th level
  // Closes that TinyXML does not see do not hide nesting: in a comment, in an attribute
  // value, swallowed by TinyXML's "&#x...x;" entity rule.
  for (const std::string& hidden : {std::string("<a><!-- </a> -->"), std::string("<a x=\"</a>\">"),
                                    std::string("<a>&#x</a>x;")}) {
    std::string doc = "<robot name=\"r\">";
    for (int i = 0; i < 100; ++i) doc += hidden;
    EXPECT_THAT(load_error(doc), HasSubstr("elements nested more than 64 deep")) << hidden;
  }
  // What TinyXML would read past the end of the text for is refused.
  EXPECT_THAT(load_error("<robot name=\"r\"><!-- open"), HasSubstr("XML error at line 1, column 17: unterminated comment"));
  EXPECT_THAT(load_error("<robot name=\"r\"><![CDATA[ x"), HasSubstr("unterminated CDATA section"));
  EXPECT_THAT(load_error("<robot name=\"r"), HasSubstr("unterminated attribute value"));
}

TEST(UrdfHardening, TheDepthScanMeasuresWhatTinyXmlBuilds) {
  // 300 random documents: the scan's depth equals the depth of TinyXML's own tree, i.e.
  // a limit of that depth passes the scan and one less is refused by it.
  std::mt19937 rng(18);
  for (int trial = 0; trial < 300; ++trial) {
    std::string body;
    random_element(rng, 1, 2 + static_cast<int>(rng() % 12), body);
    const std::string doc = (trial % 3 == 0 ? "<?xml version=\"1.0\" encoding='UTF-8'?>\n<!-- head -->\n" : "") + body;
    TiXmlDocument parsed;
    parsed.Parse(doc.c_str());
    ASSERT_FALSE(parsed.Error()) << parsed.ErrorDesc() << "\n" << doc;
    const int depth = dom_depth(parsed);
    UrdfLoadOptions at, below;
    at.max_xml_depth = std::max(depth, 2);
    below.max_xml_depth = depth - 1;
    EXPECT_THAT(load_error(doc, at), Not(HasSubstr("nested more than"))) << doc;
    if (depth - 1 >= 2) {
      EXPECT_THAT(load_error(doc, below), HasSubstr("nested more than")) << doc;
    }
  }
}

TEST(UrdfHardening, InertialsAreValidated) {
  const std::string inertia = R"(<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>)";
  // urdfdom fails on these and keeps the link with a zero inertia: refused here.
  EXPECT_THAT(load_error(one_link_with("<inertial><mass value=\"nan\"/>" + inertia + "</inertial>")),
              HasSubstr("link 'b': <mass value=\"nan\"> must be a finite number >= 0 (kg)"));
  EXPECT_THAT(load_error(one_link_with("<inertial><origin xyz=\"1e999 0 0\"/><mass value=\"1\"/>" + inertia + "</inertial>")),
              HasSubstr("link 'b' <inertial>: <origin xyz=\"1e999 0 0\"> is not three finite numbers"));
  EXPECT_THAT(load_error(one_link_with("<inertial><mass value=\"2\"/></inertial>")),
              HasSubstr("link 'b': <inertial> has no <inertia"));
  EXPECT_THAT(load_error(one_link_with(R"(<inertial><mass value="2"/><inertia ixx="1" iyy="1" izz="1"/></inertial>)")),
              HasSubstr("<inertia> has no ixy attribute"));
  EXPECT_THAT(load_error(one_link_with(R"(<inertial><mass value="2"/><inertia ixx="1" iyy="inf" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>)")),
              HasSubstr("<inertia iyy=\"inf\"> is not a finite number"));
  // Negative mass (total_mass() used to return -5) and negative inertia.
  EXPECT_THAT(load_error(one_link_with("<inertial><mass value=\"-5\"/>" + inertia + "</inertial>")),
              HasSubstr("link 'b': <mass value=\"-5\"> must be a finite number >= 0 (kg)"));
  const std::string negative = load_error(one_link_with(
      R"(<inertial><mass value="1"/><inertia ixx="-1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>)"));
  EXPECT_THAT(negative, HasSubstr("link 'b': <inertia> is not positive semi-definite (principal moments -1, 1, 1 kg m^2)"));
  // Positive diagonal, indefinite tensor: eigenvalues 1 -+ 2 and 1.
  EXPECT_THAT(load_error(one_link_with(
                  R"(<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="2" ixz="0" iyz="0"/></inertial>)")),
              HasSubstr("principal moments -1, 1, 3 kg m^2"));
  // Finite inputs whose conversion to the link frame (m c c^T) overflows.
  EXPECT_THAT(load_error(one_link_with("<inertial><origin xyz=\"1e9 0 0\"/><mass value=\"1e300\"/>" + inertia +
                                       "</inertial>")),
              HasSubstr("link 'b': its inertia overflows"));
  EXPECT_THAT(load_error(one_link_with("<inertial><mass value=\"1\"/>" + inertia + "</inertial><inertial/>")),
              HasSubstr("link 'b' has more than one <inertial>"));
  // Valid: a massless virtual link, a point mass (zero tensor), a rank-2 (rod) tensor.
  for (const char* ok : {R"(<inertial><mass value="0"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>)",
                         R"(<inertial><mass value="3"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>)",
                         R"(<inertial><mass value="1"/><inertia ixx="0.5" iyy="0.5" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>)"}) {
    const RobotDescription d = load_urdf_string(one_link_with(ok));
    EXPECT_GE(d.total_mass(), 0.0);
  }
  EXPECT_DOUBLE_EQ(load_urdf_string(one_link_with(R"(<inertial><mass value="3"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>)")).total_mass(), 3.0);
}

TEST(UrdfHardening, OriginsAreCheckedComponentByComponent) {
  // 1e308 + 1e308 overflows, but each component is finite: the message says what is wrong.
  const std::string e = load_error(xml_with(R"(<link name="a"/><link name="b"/>
    <joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin xyz="1e308 1e308 0"/></joint>)"));
  EXPECT_THAT(e, HasSubstr("joint 'j': <origin xyz=\"1e308 1e308 0\"> has a component beyond 1e9 m in magnitude"));
  EXPECT_THAT(e, Not(HasSubstr("not three finite numbers")));
  // At the bound: loaded, and the frame is exactly the origin.
  const RobotDescription d = load_urdf_string(xml_with(R"(<link name="a"/><link name="b"/>
    <joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin xyz="1e9 -1e9 0.5" rpy="1e300 0 0"/></joint>)"));
  const KDL::Frame f = GetTreeElementSegment(d.tree.getSegment("b")->second).pose(0.0);
  EXPECT_EQ(f.p.x(), 1e9);
  EXPECT_EQ(f.p.y(), -1e9);
  EXPECT_EQ(f.p.z(), 0.5);
  EXPECT_THAT(load_error(xml_with(R"(<link name="a"/><link name="b"/>
    <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="1e308 1e308 0"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>)")),
              Not(HasSubstr("not three finite numbers")));   // a valid (huge) axis direction
  EXPECT_THAT(load_error(xml_with(R"(<link name="a"/><link name="b"/>
    <joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <mimic joint="j" multiplier="nan"/></joint>)")),
              HasSubstr("joint 'j': <mimic multiplier=\"nan\"> is not a finite number"));
}

TEST(UrdfHardening, BinaryDataDirectoriesAndNonXmlGetClearMessages) {
  // Random binary, as a string and as a file.
  std::mt19937 rng(7);
  std::string binary(4096, '\0');
  for (char& c : binary) c = static_cast<char>(rng() & 0xFF);
  EXPECT_THAT(load_error(binary), HasSubstr("not a text file"));
  const std::string bin_path = write_temp("random.bin", binary);
  try {
    load_urdf_file(bin_path);
    ADD_FAILURE() << "binary file loaded";
  } catch (const std::runtime_error& err) {
    EXPECT_THAT(err.what(), HasSubstr("URDF: not a text file"));
    EXPECT_THAT(err.what(), HasSubstr("[in " + bin_path + "]"));
  }
  // Binary without a NUL byte: not UTF-8.
  EXPECT_THAT(load_error("\xff\xfe<robot name=\"x\"/>"), HasSubstr("not a text file: invalid UTF-8 at line 1, column 1"));
  EXPECT_THAT(load_error("<robot name=\"\xc3\x28\"/>"), HasSubstr("not a text file: invalid UTF-8 at line 1, column 14"));
  EXPECT_THAT(load_error("<robot>\n\x01\x02</robot>"), HasSubstr("not a text file: a control character at line 2, column 1"));
  // UTF-8 names and a leading byte-order mark are fine.
  EXPECT_EQ(load_urdf_string("\xEF\xBB\xBF<robot name=\"r\xC3\xB6\"><link name=\"\xE2\x82\xAC\"/></robot>").root_link,
            "\xE2\x82\xAC");
  // A directory, a missing file, an empty file, a text that is not XML, an oversized one.
  auto file_error = [](const std::string& path, const UrdfLoadOptions& o = {}) {
    try {
      load_urdf_file(path, o);
    } catch (const std::runtime_error& err) {
      return std::string(err.what());
    }
    return std::string("(no exception)");
  };
  const std::string dir = std::string(JUGGLER_SOURCE_DIR) + "/examples";
  EXPECT_EQ(file_error(dir), "URDF: file '" + dir + "': is a folder (directory), not a regular file");
  EXPECT_THAT(file_error(dir + "/no_such.urdf"), HasSubstr("file '" + dir + "/no_such.urdf': cannot open"));
  EXPECT_THAT(file_error(write_temp("empty.urdf", "")), HasSubstr("URDF: the description is empty"));
  EXPECT_THAT(load_error(" \n\t "), HasSubstr("the description is empty"));
  EXPECT_THAT(load_error("hello, robot\nworld"), HasSubstr("not XML: the text does not start with '<' (at line 1, column 1)"));
  UrdfLoadOptions small;
  small.max_bytes = 100;
  EXPECT_THAT(load_error(planar_chain(3), small), HasSubstr("bytes, more than UrdfLoadOptions::max_bytes = 100"));
  EXPECT_THAT(file_error(write_temp("chain3.urdf", planar_chain(3)), small), HasSubstr("bytes, more than the limit of 100 bytes"));
  // Not regular files: refused after open and fstat, before any read (a FIFO without a
  // writer would block a plain read forever; /dev/zero never ends).
  EXPECT_EQ(file_error("/dev/zero"), "URDF: file '/dev/zero': is a character device, not a regular file");
  const std::string fifo = std::string(JUGGLER_BINARY_DIR) + "/test_urdf_fifo.urdf";
  std::remove(fifo.c_str());
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(file_error(fifo), "URDF: file '" + fifo + "': is a FIFO (named pipe), not a regular file");
  std::remove(fifo.c_str());
  // Invalid options.
  UrdfLoadOptions bad;
  bad.max_tree_depth = 0;
  EXPECT_THROW(load_urdf_string(planar_chain(3), bad), std::invalid_argument);
  try {
    bad.validate();
  } catch (const std::invalid_argument& err) {
    EXPECT_THAT(err.what(), HasSubstr("UrdfLoadOptions.max_tree_depth = 0: expected an integer in [1, 1000]"));
  }
}

// ---- the loader's invariants and time bound (docs/bad_input.md) --------------------------

namespace {

/// Two links joined by one revolute joint, with the given <axis>, <limit> and the child's
/// <inertial> (empty: none).
std::string one_joint(const std::string& axis, const std::string& limit, const std::string& inertial = "") {
  return xml_with("<link name=\"a\"/><link name=\"b\">" + inertial +
                  "</link><joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/>"
                  "<origin xyz=\"0 0 0.5\"/><axis xyz=\"" + axis + "\"/>" + limit + "</joint>");
}
const std::string kLimit = "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>";
std::string inertial(const std::string& mass, const std::string& ixx, const std::string& iyy, const std::string& izz) {
  return "<inertial><mass value=\"" + mass + "\"/><inertia ixx=\"" + ixx + "\" iyy=\"" + iyy + "\" izz=\"" + izz +
         "\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>";
}

}  // namespace

TEST(UrdfInvariants, AxesShorterThanKdlsThresholdAreRefused) {
  // KDL treats an axis below 1e-6 as zero: 1e-7 loaded and gave NaN frames at every q.
  EXPECT_THAT(load_error(one_joint("1e-7 0 0", kLimit)), HasSubstr("joint 'j': <axis> has norm 1e-07, below KDL's 1e-6"));
  // Just above it: loads, and the frame at q = 0.3 is the rotation about x by 0.3.
  const RobotDescription d = load_urdf_string(one_joint("2e-6 0 0", kLimit));
  const RobotModel m(d);
  KinematicsData k(m);
  forward_kinematics(m, k, VecX::Constant(1, 0.3));
  const Iso3& T = k.world_T_frame[static_cast<std::size_t>(m.require_frame("b"))];
  EXPECT_NEAR(T.linear()(1, 1), std::cos(0.3), 1e-12);
  EXPECT_NEAR(T.linear()(2, 1), std::sin(0.3), 1e-12);
  EXPECT_NEAR(T.translation().z(), 0.5, 1e-15);
}

TEST(UrdfInvariants, LimitsAreFiniteOrderedAndNonZero) {
  EXPECT_THAT(load_error(one_joint("0 0 1", "<limit lower=\"-1e308\" upper=\"1e308\" effort=\"1\" velocity=\"1\"/>")),
              HasSubstr("joint 'j': <limit> lower -1e+308, upper 1e+308: expected finite limits within 1e9"));
  EXPECT_EQ(load_urdf_string(one_joint("0 0 1", "<limit lower=\"-1e9\" upper=\"1e9\" effort=\"1\" velocity=\"1\"/>"))
                .joints[0].upper, 1e9);
  // A zero velocity or effort limit used to become "unlimited": refused, the joint named.
  for (const char* field : {"velocity", "effort"}) {
    std::string limit = kLimit;
    limit.replace(limit.find(std::string(field) + "=\"1\""), std::strlen(field) + 4, std::string(field) + "=\"0\"");
    EXPECT_THAT(load_error(one_joint("0 0 1", limit)),
                HasSubstr(std::string("joint 'j': <limit ") + field + "=\"0\">: a zero limit is refused"));
    UrdfLoadOptions legacy;
    legacy.strict = false;   // the public files' reading: 0 = no limit given
    const RobotDescription d = load_urdf_string(one_joint("0 0 1", limit), legacy);
    EXPECT_EQ(std::string(field) == "velocity" ? d.joints[0].velocity : d.joints[0].effort,
              std::numeric_limits<double>::infinity());
  }
  EXPECT_THAT(load_error(one_joint("0 0 1", "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1e999\"/>")),
              HasSubstr("<limit velocity=\"1e999\"> must be a finite number > 0"));
}

TEST(UrdfInvariants, InertiasArePhysicalAndTheTotalMassFinite) {
  // The triangle inequality of the principal moments (1 + 1 < 3).
  EXPECT_THAT(load_error(one_joint("0 0 1", kLimit, inertial("1", "1", "1", "3"))),
              HasSubstr("link 'b': <inertia> violates the triangle inequality (principal moments 1 + 1 < 3 kg m^2"));
  EXPECT_NO_THROW(load_urdf_string(one_joint("0 0 1", kLimit, inertial("1", "1", "1", "2"))));   // a thin disc
  // Two links of 1e308 kg each: each finite, the sum is not.
  const std::string heavy = xml_with("<link name=\"a\">" + inertial("1e308", "1", "1", "1") + "</link><link name=\"b\">" +
                                     inertial("1e308", "1", "1", "1") +
                                     "</link><joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>");
  EXPECT_THAT(load_error(heavy), HasSubstr("the total mass of the links is not finite"));
  // The public files that break the two strict checks: named, and loaded in legacy mode.
  EXPECT_THAT(load_error(read_input_file(kUrdfDir + "pr2.urdf", std::size_t{4} << 20, "test")),
              HasSubstr("link 'sensor_mount_link': <inertia> violates the triangle inequality"));
  EXPECT_THAT(load_error(read_input_file(kUrdfDir + "romeo.urdf", std::size_t{4} << 20, "test")), ::testing::AnyOf(HasSubstr("a zero limit is refused"),
                                                                    HasSubstr("violates the triangle inequality")));
  UrdfLoadOptions legacy;
  legacy.strict = false;
  EXPECT_EQ(load_urdf_string(read_input_file(kUrdfDir + "pr2.urdf", std::size_t{4} << 20, "test"), legacy).root_link, "base_footprint");
  EXPECT_GT(load_urdf_string(read_input_file(kUrdfDir + "romeo.urdf", std::size_t{4} << 20, "test"), legacy).num_joints(), 30);
}

TEST(UrdfInvariants, OneRobotAndNamesWithoutControlCharacters) {
  EXPECT_THAT(load_error("<robot name=\"a\"><link name=\"l\"/></robot>\n<robot name=\"b\"><link name=\"m\"/></robot>"),
              HasSubstr("a second <robot> element (line 2): a URDF describes one robot"));
  // A decoded "&#10;" in a joint name forged a CSV row.
  EXPECT_THAT(load_error(xml_with("<link name=\"a\"/><link name=\"b\"/><joint name=\"neck,tilt&#10;9,9\" type=\"fixed\">"
                                  "<parent link=\"a\"/><child link=\"b\"/></joint>")),
              HasSubstr("joint 'neck,tilt\\n9,9': the name has a control character"));
}

TEST(UrdfInvariants, MessagesQuoteAtMost64EscapedCharactersAndNothingOfANonXmlFile) {
  // An /etc/shadow-like file: its first bytes used to be echoed.
  const std::string shadow = "root:$6$s3cr3tSALT$h4shh4shh4sh:19000:0:99999:7:::\ndaemon:*:19000:0:99999:7:::\n";
  const std::string e = load_error(shadow);
  EXPECT_THAT(e, HasSubstr("not XML: the text does not start with '<'"));
  for (const char* secret : {"root", "s3cr3t", "h4sh", "daemon", "19000"}) EXPECT_THAT(e, Not(HasSubstr(secret)));
  // A name of 10,000 characters is quoted cut to 64 (and "...").
  const std::string long_name(10000, 'n');
  const std::string m = load_error(xml_with("<link name=\"a\"/><joint name=\"" + long_name +
                                            "\" type=\"fixed\"><parent link=\"a\"/><child link=\"zz\"/></joint>"));
  EXPECT_THAT(m, HasSubstr("joint '" + std::string(64, 'n') + "...': child link 'zz' is not defined"));
  EXPECT_LT(m.size(), 200u);
}

TEST(UrdfInvariants, AnAttributeFloodIsRefusedInLinearTime) {
  // 300,000 attributes on one element (3.2 MB) took more than a minute in TinyXML's
  // quadratic duplicate check; refused by the pre-scan at the 65th.
  std::string flood = "<robot name=\"r\"><link name=\"a\" ";
  for (int i = 0; i < 300000; ++i) flood += "a" + std::to_string(i) + "=\"\" ";
  flood += "/></robot>";
  ASSERT_GT(flood.size(), 3000000u);
  auto t0 = std::chrono::steady_clock::now();
  EXPECT_THAT(load_error(flood), HasSubstr("an element at line 1, column 17 has more than 64 attributes"));
  const double refused_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Elements of 64 attributes: 4 MiB of them pass the per-element cap and are refused
  // by the count of nodes; 3,000 of them (195,001 nodes, just under it) load: the worst
  // that loads.
  std::string element = "<x ";
  for (int i = 0; i < 64; ++i) element += "b" + std::to_string(i) + "=\"\" ";
  element += "/>";
  std::string wide = "<robot name=\"r\"><link name=\"a\"/>";
  while (wide.size() + element.size() + 16 < (std::size_t{4} << 20)) wide += element;
  wide += "</robot>";
  t0 = std::chrono::steady_clock::now();
  EXPECT_THAT(load_error(wide), HasSubstr("more than 200000 XML elements and attributes"));
  const double wide_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string under = "<robot name=\"r\"><link name=\"a\"/>";
  for (int k = 0; k < 3000; ++k) under += element;
  under += "</robot>";
  t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(load_urdf_string(under).root_link, "a");
  const double under_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("RESULT urdf_attribute_flood refused_s=%.4f wide_4MiB_refused_s=%.4f under_cap_load_s=%.3f\n", refused_s,
              wide_s, under_s);
  EXPECT_LT(refused_s, 1.0);
  EXPECT_LT(wide_s, 1.0);
  EXPECT_LT(under_s, 1.0);
  UrdfLoadOptions bad;
  bad.max_xml_attributes = 0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}
