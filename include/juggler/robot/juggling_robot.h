#pragma once
// A juggling robot for any URDF (docs/architecture.md, "Composition"): one or more URDF
// parts placed in the world frame, two paddle frames (existing links, or frames attached
// to any link at a given pose, so that the user does not edit the URDF), an optional
// gaze frame, the locked joints, an initial guess for the rest solve and the paddle
// radius. JugglingRobot turns such a description into the kinematic model, the CLIK
// frames and options, and the joint configuration that puts both paddles at rest.
//
//   robot::JugglingRobotDescription d;
//   d.parts = {{"baxter.urdf", "", "", world_T_baxter}};
//   d.paddles[0] = {"right_paddle", "right_hand", hand_T_paddle};   // attach to a link
//   d.paddles[1] = {"left_paddle", "left_hand", hand_T_paddle};
//   robot::JugglingRobot robot(d, rest_targets);        // setup: throws naming the problem
//   auto clik = robot.make_clik();                      // one per thread
//
// Paddle frame convention: origin at the centre of the hitting surface, z = outward
// normal (docs/model.md section 2). The world frame is the frame the paddle rest poses
// and the ball live in; each part's URDF root sits in it at world_T_root.
#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "juggler/core/types.h"
#include "juggler/robot/clik.h"
#include "juggler/robot/robot_model.h"
#include "juggler/robot/urdf_loader.h"

namespace juggler::robot {

/// One URDF of an assembled robot.
struct RobotPart {
  std::string urdf_path;  ///< the file (relative paths: to the working directory)
  std::string urdf_xml;   ///< or the text itself (used when urdf_path is empty)
  /// Prepended to every link and joint name of this part (two copies of one arm need
  /// two prefixes); "" keeps the names.
  std::string prefix;
  Iso3 world_T_root = Iso3::Identity();  ///< pose of the part's root link in the world
  /// UrdfLoadOptions::strict for this part's URDF: false accepts the quirks of some public
  /// files (placeholder inertias that break the triangle inequality, zero limits read as
  /// none; docs/bad_input.md). A scenario's `robot.strict_urdf`.
  bool strict_urdf = true;
};

/// The parts under one world root named `world_name` (each part's root link hangs from
/// it, fixed, at its world_T_root), names prefixed, joints renumbered in the tree's q
/// order, limits and mimic relations kept. A single part with no prefix and an identity
/// pose is returned as loaded (the URDF root is then the world frame). Throws
/// std::runtime_error naming the part and the problem (unreadable URDF, duplicate names).
RobotDescription assemble_robot(const std::vector<RobotPart>& parts, const std::string& world_name = "world");

/// Adds the fixed frame `name` to `link` at link_T_frame (a paddle surface, a camera).
/// Throws std::invalid_argument if the link does not exist or the name is taken.
void attach_frame(RobotDescription& description, const std::string& name, const std::string& link,
                  const Iso3& link_T_frame);

/// Where a paddle surface is on the robot.
struct PaddleMount {
  /// The paddle's frame: an existing link when `link` is empty, else the name of the
  /// frame attached to `link` at link_T_paddle.
  std::string frame;
  std::string link;
  Iso3 link_T_paddle = Iso3::Identity();
};

/// What the rest solve must reach to be accepted, per paddle (it aims at 1e-10 m and rad
/// regardless, so a reachable rest pose is solved to the numerical floor).
struct RestSolveTolerance {
  double position = 1e-6;     ///< m, in (0, 0.01]
  double orientation = 1e-6;  ///< rad, in (0, 0.01]
};

struct JugglingRobotDescription {
  std::vector<RobotPart> parts;
  std::array<PaddleMount, 2> paddles;  ///< right (juggling::kRight), left
  std::string gaze_frame;              ///< "" = no gaze task
  Vec3 gaze_axis = Vec3::UnitX();      ///< viewing direction in the gaze frame
  std::vector<std::string> locked_joints;
  /// Start of the rest solve: joint name -> value; unnamed joints start at 0 (clamped
  /// into their limits).
  std::vector<std::pair<std::string, double>> initial_guess;
  double paddle_radius = 0.15;         ///< m, in (0, 1]
  /// During the rest solve the gaze looks at the paddles' midpoint plus this (m).
  Vec3 gaze_rest_offset = Vec3(0.0, 0.0, 0.3);
  /// CLIK options (its locked_joints are extended by the list above).
  ClikOptions clik;
  /// The rest solve's acceptance (a scenario's robot.rest_tolerance: {position, orientation}).
  RestSolveTolerance rest_tolerance;
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

class JugglingRobot {
 public:
  /// Loads and assembles the parts, attaches the paddles, builds the model and solves
  /// the configuration with both paddles at `rest` (CLIK from the initial guess, aiming at
  /// 1e-10 m and rad, accepted within description.rest_tolerance and the joint limits).
  /// Throws std::invalid_argument / std::runtime_error naming the problem: an unknown link
  /// or joint, or rest poses out of reach (naming the paddle, its remaining error and the
  /// joints left at a limit), or a joint outside its limits (naming the limits, and the
  /// master of a mimic joint).
  JugglingRobot(const JugglingRobotDescription& description, const std::array<PoseTarget, 2>& rest);

  const JugglingRobotDescription& description() const { return description_; }
  std::shared_ptr<const RobotModel> model() const { return model_; }
  /// The assembled description the model was built from (the KDL tree with its
  /// inertias, the paddle frames attached, the joints with limits and dynamics): what a
  /// physics engine's model is generated from (docs/mujoco.md).
  const RobotDescription& assembled_description() const { return assembled_; }
  const ClikFrames& clik_frames() const { return frames_; }
  const ClikOptions& clik_options() const { return clik_options_; }
  /// A new CLIK on the shared model (one per thread).
  std::unique_ptr<Clik> make_clik() const;
  /// A CLIK on the same frames with other options (the feasibility preview's velocity solve).
  std::unique_ptr<Clik> make_clik(const ClikOptions& options) const;
  /// Frame index of paddle k (0 right, 1 left) in model().
  int paddle_frame(int k) const { return paddle_frames_[static_cast<std::size_t>(k)]; }
  /// The joint configuration with both paddles at rest.
  const VecX& rest_configuration() const { return q_rest_; }
  /// The initial guess as a full joint vector.
  const VecX& initial_configuration() const { return q_guess_; }

 private:
  JugglingRobotDescription description_;
  RobotDescription assembled_;
  std::shared_ptr<const RobotModel> model_;
  ClikFrames frames_;
  ClikOptions clik_options_;
  std::array<int, 2> paddle_frames_{{-1, -1}};
  VecX q_rest_, q_guess_;
};

/// Converges CLIK from q to fixed paddle targets with the gaze on `gaze_point` (when the
/// CLIK has a gaze task), aiming at 1e-10 m / rad, accepted within `tolerance` per paddle
/// and the joint limits. Throws std::runtime_error naming the paddle and how far it got,
/// the joints left at a position limit, or the joint outside its limits.
VecX solve_rest_configuration(Clik& clik, const VecX& q0, const std::array<PoseTarget, 2>& targets,
                              const Vec3& gaze_point, const RestSolveTolerance& tolerance = {});

}  // namespace juggler::robot
