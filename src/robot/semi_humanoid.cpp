// The case-study robot's juggling description (see include/juggler/robot/semi_humanoid.h).
#include "juggler/robot/semi_humanoid.h"

namespace juggler::robot::semi_humanoid {

JugglingRobotDescription description(const std::string& urdf_path, bool with_gaze) {
  JugglingRobotDescription d;
  RobotPart part;
  part.urdf_path = urdf_path;
  d.parts = {part};
  d.paddles[0].frame = kRightPaddle;
  d.paddles[1].frame = kLeftPaddle;
  if (with_gaze) {
    d.gaze_frame = kGazeFrame;
    d.gaze_axis = Vec3::UnitX();
  }
  d.locked_joints = {"base_x", "base_y", "base_yaw"};
  d.paddle_radius = kPaddleRadius;
  for (const char* side : {"r_", "l_"}) {
    const double s = side[0] == 'r' ? -1.0 : 1.0;   // roll outwards: negative on the right
    const std::string p(side);
    d.initial_guess.emplace_back(p + "shoulder_pitch", -0.1);
    d.initial_guess.emplace_back(p + "shoulder_roll", 0.3 * s);
    d.initial_guess.emplace_back(p + "shoulder_yaw", -0.3 * s);
    d.initial_guess.emplace_back(p + "elbow", -1.45);
  }
  d.initial_guess.emplace_back("neck_tilt", 0.5);
  return d;
}

std::shared_ptr<const RobotModel> load_model(const std::string& urdf_path) {
  return std::make_shared<const RobotModel>(load_urdf_file(urdf_path));
}

ClikFrames clik_frames(bool with_gaze) {
  ClikFrames frames;
  frames.end_effectors = {kRightPaddle, kLeftPaddle};
  if (with_gaze) {
    frames.gaze_frame = kGazeFrame;
    frames.gaze_axis = Vec3::UnitX();
  }
  return frames;
}

ClikOptions clik_options() {
  ClikOptions options;
  options.locked_joints = description("").locked_joints;
  return options;
}

std::array<PoseTarget, 2> rest_targets(const Vec3& right_p0, const Vec3& left_p0) {
  std::array<PoseTarget, 2> targets;
  targets[0].world_p = right_p0;
  targets[1].world_p = left_p0;
  return targets;
}

VecX initial_guess(const RobotModel& model) {
  VecX q = VecX::Zero(model.nq());
  for (const auto& g : description("").initial_guess) q[model.require_joint(g.first)] = g.second;
  return q;
}

VecX rest_configuration(Clik& clik, const std::array<PoseTarget, 2>& targets) {
  const Vec3 gaze = 0.5 * (targets[0].world_p + targets[1].world_p) + description("").gaze_rest_offset;
  return solve_rest_configuration(clik, initial_guess(clik.model()), targets, gaze);
}

}  // namespace juggler::robot::semi_humanoid
