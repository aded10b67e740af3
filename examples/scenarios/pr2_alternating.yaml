# The paper's alternating pattern on Willow Garage's PR2 for 100 impacts, every interval
# free in [0.3, 0.8] s, chosen online for the smallest peak joint speed relative to its
# limit with a margin to the position limits (docs/timing.md). The robot as in
# pr2_case1.yaml.
name: pr2_alternating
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
robot:
  urdf: ../robot/pr2.urdf
  strict_urdf: false
  position: [0.35, 0.5, -0.6]
  rpy: [0, 0, -1.5707963267948966]
  paddles:
    right: {frame: right_paddle, link: r_wrist_roll_link, position: [0.15, 0, 0], rpy: [0, 0, 1.5707963267948966]}
    left:  {frame: left_paddle, link: l_wrist_roll_link, position: [0.15, 0, 0], rpy: [0, 0, 1.5707963267948966]}
  locked_joints: [torso_lift_joint, head_pan_joint, head_tilt_joint, laser_tilt_mount_joint, r_gripper_l_finger_joint, r_gripper_r_finger_joint, l_gripper_l_finger_joint, l_gripper_r_finger_joint]
  initial_guess: {torso_lift_joint: 0.15, r_shoulder_pan_joint: -0.3, r_shoulder_lift_joint: 1.0, r_elbow_flex_joint: -1.0, r_wrist_flex_joint: -0.1,
                  l_shoulder_pan_joint: 0.3, l_shoulder_lift_joint: 1.0, l_elbow_flex_joint: -1.0, l_wrist_flex_joint: -0.1}
  paddle_radius: 0.15
sensor: {position_sigma: 0.0, velocity_sigma: 0.0, latency: 0.0, seed: 1}
output: juggler_output/pr2_alternating
