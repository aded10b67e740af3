# The soak (docs/soak.md): the alternating pattern with fixed targets near the two
# rest positions (each throw goes to a point above the other paddle's rest, so the impact
# points do not wander as they do under case 1's previous-impact rule), 1,000 impacts, the
# robot in the loop, the loop seeing the ball only through the camera of case1_camera.yaml
# (200 Hz, 10 ms latency, sigma 1 mm, 2 % dropped frames, 1 % outliers) and the estimator,
# the world matching the planner's model. The simulator keeps the last 100 impacts'
# outcomes; every error is streamed into SimResult::error_windows.
name: soak_alternating_camera
ball: {position: [0.25, 0.0, 0.4], velocity: [1.65, -0.2, 0.05], spin: [0, 0, 0]}
pattern:
  name: alternating_fixed_targets
  first_interval: 0.3
  impacts: 1000
  throws:
    - {hand: left, target: [0.0, 0.0, 0.0], interval: 0.5}    # to the right paddle's rest (0, 0, -0.1)
    - {hand: right, target: [0.7, 0.0, 0.0], interval: 0.5}   # to the left paddle's rest (0.7, 0, -0.1)
timing: {mode: fixed, check: true}
rest:
  right: {position: [0.0, 0.0, -0.1], rpy: [0, 0, 0]}
  left:  {position: [0.7, 0.0, -0.1], rpy: [0, 0, 0]}
paddles: robot
robot:                              # the case-study robot (examples/robot/semi_humanoid.urdf)
  urdf: ../robot/semi_humanoid.urdf
  paddles: {right: {frame: right_paddle}, left: {frame: left_paddle}}
  gaze: {frame: gaze_frame, axis: [1, 0, 0]}
  locked_joints: [base_x, base_y, base_yaw]
  initial_guess: {r_shoulder_pitch: -0.1, r_shoulder_roll: -0.3, r_shoulder_yaw: 0.3, r_elbow: -1.45,
                  l_shoulder_pitch: -0.1, l_shoulder_roll: 0.3, l_shoulder_yaw: -0.3, l_elbow: -1.45, neck_tilt: 0.5}
  paddle_radius: 0.15
  interpolation: cubic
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
planner: {commit_time: 0.05}
simulator: {keep_impacts: 100}
