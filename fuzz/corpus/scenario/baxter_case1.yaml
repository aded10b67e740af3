# Case 1's pattern on Rethink Robotics' Baxter, from its public URDF in
# examples/robot (shipped, with its licence: examples/robot/README.md). Two paddles attached to the hands
# by the scenario (the URDF is not edited): each paddle's surface is 5 cm beyond the hand
# frame, its normal opposite to the hand's z axis (hand pointing down, paddle facing up).
# Baxter stands at y = 0.8 m facing -y (the world x axis runs from its right arm to its
# left), its base 0.2 m below the world origin.
name: baxter_case1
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
  urdf: ../robot/baxter.urdf
  position: [0.35, 0.8, -0.2]
  rpy: [0, 0, -1.5707963267948966]
  paddles:
    right: {frame: right_paddle, link: right_hand_link, position: [0, 0, 0.05], rpy: [3.141592653589793, 0, 0]}
    left:  {frame: left_paddle, link: left_hand_link, position: [0, 0, 0.05], rpy: [3.141592653589793, 0, 0]}
  locked_joints: [head_pan, l_gripper_l_finger_joint, l_gripper_r_finger_joint, r_gripper_l_finger_joint,
                  r_gripper_r_finger_joint]
  # baxter_tools' "untucked" arms, a start near the rest poses
  initial_guess: {right_s0: 0.08, right_s1: -1.0, right_e0: 1.19, right_e1: 1.94, right_w0: -0.67, right_w1: 1.03,
                  right_w2: 0.5, left_s0: -0.08, left_s1: -1.0, left_e0: -1.19, left_e1: 1.94, left_w0: 0.67,
                  left_w1: 1.03, left_w2: -0.5}
  paddle_radius: 0.15
output: juggler_output/baxter_case1
