# The paper's alternating pattern on Baxter for 100 impacts, every interval free in
# [0.3, 0.8] s, chosen for the smallest peak joint speed relative to its limit with a
# margin to the position limits (docs/timing.md). Beside it: baxter_alternating_fixed.yaml.
name: baxter_alternating_free
ball: {position: [0.25, 0.0, 0.4], velocity: [1.65, -0.2, 0.05]}
pattern:
  first_interval: 0.3
  first_target: [0.0, 0.0, 0.0]
  impacts: 100
  throws:
    - {hand: left, interval: [0.3, 0.8]}
    - {hand: right, interval: [0.3, 0.8]}
timing: {mode: chosen, cost: weighted, weights: {joint_speed: 1.0, position_margin: 1.0}}
rest:
  right: {position: [0.0, 0.0, -0.1], rpy: [0, 0, 0]}
  left:  {position: [0.7, 0.0, -0.1], rpy: [0, 0, 0]}
paddles: robot
robot:                              # as baxter_case1.yaml: the public URDF, paddles attached to the hands
  urdf: ../robot/baxter.urdf
  position: [0.35, 0.8, -0.2]
  rpy: [0, 0, -1.5707963267948966]
  paddles:
    right: {frame: right_paddle, link: right_hand_link, position: [0, 0, 0.05], rpy: [3.141592653589793, 0, 0]}
    left:  {frame: left_paddle, link: left_hand_link, position: [0, 0, 0.05], rpy: [3.141592653589793, 0, 0]}
  locked_joints: [head_pan, l_gripper_l_finger_joint, l_gripper_r_finger_joint, r_gripper_l_finger_joint,
                  r_gripper_r_finger_joint]
  initial_guess: {right_s0: 0.08, right_s1: -1.0, right_e0: 1.19, right_e1: 1.94, right_w0: -0.67, right_w1: 1.03,
                  right_w2: 0.5, left_s0: -0.08, left_s1: -1.0, left_e0: -1.19, left_e1: 1.94, left_w0: 0.67,
                  left_w1: 1.03, left_w2: -0.5}
  paddle_radius: 0.15
sensor: {position_sigma: 0.0, velocity_sigma: 0.0, latency: 0.0, seed: 1}
output: juggler_output/baxter_alternating_free
