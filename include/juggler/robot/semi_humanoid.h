#pragma once
// The robot of the case studies (docs/model.md section 6), shipped as
// examples/robot/semi_humanoid.urdf (installed under share/juggler/robot/): 21 joints
// (omnidirectional base x, y, yaw; torso yaw, pitch; neck pan, tilt with two cameras;
// two 7-joint arms), a 0.15 m paddle at each hand, its root at the world origin of the
// case studies. It is one JugglingRobotDescription among others; its frame and joint
// names live here and in the examples only.
#include <array>
#include <memory>
#include <string>

#include "juggler/robot/juggling_robot.h"

namespace juggler::robot::semi_humanoid {

inline constexpr const char* kRightPaddle = "right_paddle";
inline constexpr const char* kLeftPaddle = "left_paddle";
inline constexpr const char* kGazeFrame = "gaze_frame";             ///< x = viewing direction
inline constexpr const char* kLeftCamera = "camera_left_optical";   ///< z = optical axis
inline constexpr const char* kRightCamera = "camera_right_optical";
inline constexpr double kPaddleRadius = 0.15;                        ///< m
inline constexpr int kNumJoints = 21;
/// The URDF's path inside the source tree, and inside the data folder (the source
/// tree's examples/, or share/juggler/ when installed).
inline constexpr const char* kUrdfRelativePath = "examples/robot/semi_humanoid.urdf";
inline constexpr const char* kDataRelativePath = "robot/semi_humanoid.urdf";

/// The juggling description of this robot: paddle and gaze frames, the base locked
/// (base_x, base_y, base_yaw), the hand-set initial guess near the rest poses (arms
/// forward, elbows bent, palms up). `with_gaze` = false drops the gaze task.
JugglingRobotDescription description(const std::string& urdf_path, bool with_gaze = true);

// Shorthands over description() for code that drives this robot's CLIK directly (the
// CLIK tests and benchmark).
/// The model loaded from a URDF file (throws std::runtime_error on a bad file).
std::shared_ptr<const RobotModel> load_model(const std::string& urdf_path);
/// End effectors {right paddle, left paddle}; with_gaze adds the gaze task on kGazeFrame.
ClikFrames clik_frames(bool with_gaze = true);
/// CLIK defaults for this robot: the base (base_x, base_y, base_yaw) locked.
ClikOptions clik_options();
/// Rest poses of docs/model.md section 4: right p0 = (0, 0, -0.1), left (0.7, 0, -0.1), R0 = I.
std::array<PoseTarget, 2> rest_targets(const Vec3& right_p0 = Vec3(0.0, 0.0, -0.1),
                                       const Vec3& left_p0 = Vec3(0.7, 0.0, -0.1));
/// The description's initial guess as a joint vector of `model`.
VecX initial_guess(const RobotModel& model);
/// Both paddles at `targets` (default: rest), from initial_guess(), gaze at the paddles'
/// midpoint raised 0.3 m (solve_rest_configuration).
VecX rest_configuration(Clik& clik, const std::array<PoseTarget, 2>& targets = rest_targets());

}  // namespace juggler::robot::semi_humanoid
