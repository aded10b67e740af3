# Case 3's shrinking intervals (0.6 s down to 0.3 s, consistent timing) on Baxter, from the
# public URDF with its real limits (shoulders and elbows 1.5 rad/s): each plan is checked
# against the robot's limits before it is committed (docs/timing.md), and those beyond
# them are reported (timing.on_infeasible: refuse would stop the run there instead).
name: baxter_case3_fixed
ball: {position: [0.25, 0.0, 0.4], velocity: [1.65, -0.2, 0.05]}
schedule:
  intervals: [0.3, 0.6, 0.55, 0.5, 0.45, 0.4, 0.35, 0.3]
  rule: previous_impact
  first_target: [0.0, 0.0, 0.0]
timing: {mode: fixed, check: true, on_infeasible: report}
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
output: juggler_output/baxter_case3_fixed
