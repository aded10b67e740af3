# Case 1's pattern on two Universal Robots UR5 arms side by side, both from the one public
# URDF in examples/robot (shipped, with its licence: examples/robot/README.md),
# assembled with name prefixes r_ and l_. Each arm's base is 0.3 m behind the world origin
# and 0.3 m below it, facing -y; a paddle sits 5 cm beyond each tool flange, facing up
# when the tool points down.
name: dual_ur5_case1
ball: {position: [0.25, 0.0, 0.4], velocity: [1.65, -0.2, 0.05]}
schedule:
  intervals: [0.3, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
  rule: previous_impact
  first_target: [0.0, 0.0, 0.0]
rest:
  right: {position: [0.0, 0.0, -0.1], rpy: [0, 0, 0]}
  left:  {position: [0.7, 0.0, -0.1], rpy: [0, 0, 0]}
paddles: robot
robot:
  parts:
    - {urdf: ../robot/ur5_robot.urdf, prefix: r_, position: [-0.1, 0.3, -0.3], rpy: [0, 0, -1.5707963267948966]}
    - {urdf: ../robot/ur5_robot.urdf, prefix: l_, position: [0.8, 0.3, -0.3], rpy: [0, 0, -1.5707963267948966]}
  paddles:
    right: {frame: right_paddle, link: r_tool0, position: [0, 0, 0.05], rpy: [3.141592653589793, 0, 0]}
    left:  {frame: left_paddle, link: l_tool0, position: [0, 0, 0.05], rpy: [3.141592653589793, 0, 0]}
  initial_guess: {r_shoulder_lift_joint: -1.2, r_elbow_joint: 1.6, r_wrist_1_joint: -1.97, r_wrist_2_joint: -1.57,
                  l_shoulder_lift_joint: -1.2, l_elbow_joint: 1.6, l_wrist_1_joint: -1.97, l_wrist_2_joint: -1.57}
  paddle_radius: 0.15
output: juggler_output/dual_ur5_case1
