// A robot from a public URDF, paddles attached (docs/architecture.md, "Compose your own"):
// two Franka Panda arms from one file, prefixed r_ and l_, each paddle 1 cm beyond the
// hand's tool point. The rest poses are illustrative: when they are out of reach the
// constructor throws with the remaining error, and this prints it.
#include <array>
#include <cstdio>
#include <exception>
#include <memory>

#include <juggler/robot/juggling_robot.h>
#include <juggler/sim/paddles.h>
#include <juggler/config/scenario.h>
using namespace juggler;

int main() {
  const std::string panda = sim::data_file("robot/panda.urdf");
  robot::JugglingRobotDescription d;
  Eigen::Isometry3d right_base = Eigen::Isometry3d::Identity(), left_base = right_base, hand_T_paddle = right_base;
  right_base.translation() = Vec3(0.0, -0.3, -0.5);
  left_base.translation() = Vec3(0.7, -0.3, -0.5);
  hand_T_paddle.translation() = Vec3(0.0, 0.0, 0.01);           // paddle z = surface normal
  d.parts = {{panda, "", "r_", right_base}, {panda, "", "l_", left_base}};
  d.paddles[juggling::kRight] = {"r_paddle", "r_panda_hand_tcp", hand_T_paddle};
  d.paddles[juggling::kLeft] = {"l_paddle", "l_panda_hand_tcp", hand_T_paddle};
  d.initial_guess = {{"r_panda_joint4", -2.0}, {"l_panda_joint4", -2.0}};
  std::array<robot::PoseTarget, 2> rest;                        // model.md section 4
  rest[0].world_p = Vec3(0.0, 0.0, -0.1);
  rest[1].world_p = Vec3(0.7, 0.0, -0.1);
  try {
    auto robot = std::make_shared<const robot::JugglingRobot>(d, rest);   // setup: may throw
    auto paddles = std::make_unique<sim::RobotPaddles>(robot, sim::RobotPaddleOptions());
    std::printf("two Pandas: %d joints, paddles %s and %s\n", robot->model()->nq(), "r_paddle", "l_paddle");
  } catch (const std::exception& e) {
    std::printf("not built: %s\n", e.what());
  }
  return 0;
}
