#pragma once
// The MuJoCo model generated from the library's robot description (docs/mujoco.md):
//
//   mujoco::WorldSetting w;                                   // contact, air, ball, floor
//   const std::string xml = mujoco::generate_mjcf(robot, w);  // robot: a JugglingRobot
//   mujoco::Model m = mujoco::Model::load(xml);               // compiled by MuJoCo (no file)
//   m.write_mjcf("world.xml");                                // for MuJoCo's viewer (simulate)
//
// One MuJoCo body per KDL segment (named after the URDF link, posed at the segment's tip
// frame, so body frame = link frame), its joint (hinge or slide, axis, limits, damping,
// Coulomb friction as frictionloss, armature) and its inertia (mass, centre of mass and
// full tensor); fixed segments are bodies without joints. No meshes: only the paddles
// collide. Each paddle frame gets a site of its name and a cylinder of the paddle radius
// and WorldSetting::paddle_thickness whose top face is the paddle surface (z = normal).
// Mimic joints follow their masters through a joint equality. Every other joint has a
// motor (gear 1, control = joint torque or force) limited to the URDF effort. The ball is
// a free body "ball" with a sphere geom "ball" (ellipsoid fluid model), and a plane
// "floor" lies at WorldSetting::floor_height.
//
// The model is loaded through MuJoCo's virtual file system (MuJoCo 2.2.2: mj_loadXML with
// an mjVFS; nothing is written to disk).
#include <array>
#include <memory>
#include <string>
#include <vector>

#include <juggler/ball/state.h>
#include <juggler/core/types.h>
#include <juggler/mujoco/world.h>
#include <juggler/robot/juggling_robot.h>

struct mjModel_;
struct mjData_;

namespace juggler::mujoco {

/// The names the generated model uses.
inline constexpr const char* kBallBody = "ball";
inline constexpr const char* kBallGeom = "ball";
inline constexpr const char* kBallJoint = "ball_free";
inline constexpr const char* kFloorGeom = "floor";
/// The paddle geom of a paddle frame is named kPaddleGeomPrefix + frame.
inline constexpr const char* kPaddleGeomPrefix = "paddle_";
/// Without a robot (generate_mjcf(setting)) the one paddle is this mocap body, its
/// surface at the body origin, normal +z.
inline constexpr const char* kFixedPaddleBody = "paddle";

/// The robot part of a model: a description, its paddle frames and their radius.
struct RobotSpec {
  const robot::RobotDescription* description = nullptr;
  std::array<std::string, 2> paddle_frames;
  double paddle_radius = 0.15;  ///< m, in (0, 1]
};

/// MJCF of the world with this robot. Throws std::invalid_argument on a bad setting (the
/// contact mapping's reason included) and std::runtime_error on a description MuJoCo
/// cannot hold (a KDL joint scale other than 1, a missing paddle frame).
std::string generate_mjcf(const RobotSpec& robot, const WorldSetting& setting);
/// The same for a JugglingRobot (its assembled description, paddles and radius).
std::string generate_mjcf(const robot::JugglingRobot& robot, const WorldSetting& setting);
/// A world without a robot: the ball and one mocap paddle (kFixedPaddleBody) of `radius`
/// at the origin, facing +z (calibration experiments).
std::string generate_mjcf(const WorldSetting& setting, double paddle_radius = 0.15);

/// A compiled MuJoCo model with its data (move-only; frees both).
class Model {
 public:
  /// Compiles MJCF text. Throws std::runtime_error with MuJoCo's message.
  static Model load(const std::string& mjcf);
  Model(Model&&) noexcept;
  Model& operator=(Model&&) noexcept;
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;
  ~Model();

  mjModel_* model() const { return m_; }
  mjData_* data() const { return d_; }
  const std::string& mjcf() const { return mjcf_; }
  /// Writes the MJCF text through viz::AtomicFile; throws viz::OutputError.
  void write_mjcf(const std::string& path) const;

  /// Ids by name (-1 when absent).
  int body(const std::string& name) const;
  int site(const std::string& name) const;
  int geom(const std::string& name) const;
  int joint(const std::string& name) const;

 private:
  Model() = default;
  mjModel_* m_ = nullptr;
  mjData_* d_ = nullptr;
  std::string mjcf_;
};

/// Where the library's joint vector lives in a generated model (resolved once).
struct JointMap {
  std::vector<int> qpos;      ///< per library joint: index in qpos
  std::vector<int> dof;       ///< per library joint: index in qvel / qfrc
  std::vector<int> actuator;  ///< per library joint: its motor, or -1 (mimic joints)
  std::array<int, 2> paddle_site{{-1, -1}};
  int ball_joint = -1;        ///< the ball's free joint (ball_state, set_ball_state)
  int ball_qpos = -1;         ///< 7 entries: position, quaternion (w x y z)
  int ball_dof = -1;          ///< 6 entries: linear velocity (world), angular velocity (ball frame)
  int ball_body = -1;
  int ball_geom = -1;
};
/// Throws std::runtime_error naming a joint or site the model lacks.
JointMap map_joints(const Model& model, const robot::RobotModel& robot, const std::array<std::string, 2>& paddle_frames);

/// Sets the robot joints of qpos to q (library order, mimic joints included) and runs
/// mj_kinematics. q must have robot.nq() entries.
void set_configuration(const Model& model, const JointMap& map, const Eigen::Ref<const Eigen::VectorXd>& q);

/// The ball's state in the world frame (p, v, and the spin w rotated from MuJoCo's ball
/// frame), read from qpos / qvel: what a plant's camera takes its frames of.
ball::BallState ball_state(const Model& model, int ball_joint);
/// Places the ball at `state` (world frame), identity orientation; qpos / qvel only.
void set_ball_state(const Model& model, int ball_joint, const ball::BallState& state);

/// The world pose of a site after mj_kinematics / mj_forward.
robot::Iso3 site_pose(const Model& model, int site);

/// MuJoCo's version string (mj_versionString) and the header's version (222 for 2.2.2).
std::string mujoco_version();

}  // namespace juggler::mujoco
