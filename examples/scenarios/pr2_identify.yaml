# Online identification on PR2 (docs/identification.md): pr2_case1.yaml's robot and paddles
# in the alternating pattern of soak_mismatch_camera.yaml (fixed targets, the fixed 0.5 s
# interval), seen by the camera with the estimator, in a world
# whose ball has 20 % more drag and whose rubber 10 % less restitution (0.72) than the
# planner believes. run_scenario's RESULT pr2_identify_detail line gives the p95 error, the
# identified k_d and e with their sd, and the timing decisions.
name: pr2_identify
ball: {position: [0.25, 0.0, 0.4], velocity: [1.65, -0.2, 0.05], spin: [0, 0, 0]}
pattern:
  name: alternating_fixed_targets
  first_interval: 0.3
  impacts: 40
  throws:
    - {hand: left, target: [0.0, 0.0, 0.0], interval: 0.5}
    - {hand: right, target: [0.7, 0.0, 0.0], interval: 0.5}
# The fixed interval, not previewed: on PR2 the feasibility preview (docs/timing.md) puts
# the elbows beyond their limits (position margins -0.4 to -11 of the range) while the
# CLIK runs the same plans within them (0 limited steps, 0 tracking steps); with
# check: true the run reports 35 infeasible plans that are not.
timing: {mode: fixed, check: false}
rest:
  right: {position: [0.0, 0.0, -0.1], rpy: [0, 0, 0]}
  left:  {position: [0.7, 0.0, -0.1], rpy: [0, 0, 0]}
paddles: robot
robot:
  urdf: ../robot/pr2.urdf
  strict_urdf: false
  position: [0.35, 0.6, -0.9]
  rpy: [0, 0, -1.5707963267948966]
  paddles:
    right: {frame: right_paddle, link: r_wrist_roll_link, position: [0.12, 0, 0.06], rpy: [0, 0, 0]}
    left:  {frame: left_paddle, link: l_wrist_roll_link, position: [0.12, 0, 0.06], rpy: [0, 0, 0]}
  locked_joints: [torso_lift_joint, head_pan_joint, head_tilt_joint, laser_tilt_mount_joint,
                  r_gripper_l_finger_joint, r_gripper_l_finger_tip_joint, r_gripper_l_parallel_root_joint,
                  r_gripper_r_finger_joint, r_gripper_r_finger_tip_joint, r_gripper_r_parallel_root_joint,
                  l_gripper_l_finger_joint, l_gripper_l_finger_tip_joint, l_gripper_l_parallel_root_joint,
                  l_gripper_r_finger_joint, l_gripper_r_finger_tip_joint, l_gripper_r_parallel_root_joint]
  initial_guess: {torso_lift_joint: 0.1,
                  r_shoulder_pan_joint: -0.3, r_shoulder_lift_joint: 0.6, r_elbow_flex_joint: -1.2, r_wrist_flex_joint: -0.6,
                  l_shoulder_pan_joint: 0.3, l_shoulder_lift_joint: 0.6, l_elbow_flex_joint: -1.2, l_wrist_flex_joint: -0.6}
  paddle_radius: 0.15
sensor:                             # as case1_camera.yaml (docs/perception.md)
  kind: camera
  frame_rate: 200
  latency: 0.01
  noise_sigma: 0.001
  drop_probability: 0.02
  outlier_probability: 0.01
  outlier_radius: 0.05
  occlusion_distance: 0.04
  seed: 1
  replan: true
  replan_period: 0.02
  spin_prior_sigma: 0.5
  identification: {enabled: true, update_model: true, window_flights: 20, window_impacts: 20,
                   min_flights: 5, min_impacts: 5, max_relative_sd: 0.02, max_change: 0.03}
planner: {commit_time: 0.05}
world:
  floor_height: -0.9
  ball: {drag_scale: 1.2}
  rebound: {restitution: 0.72}
output: juggler_output/pr2_identify
