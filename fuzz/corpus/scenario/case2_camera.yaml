# Case study 2 (docs/model.md section 7): eight impacts on explicit targets, two in a row on the right. On the camera (docs/perception.md).
name: case2_camera
ball: {position: [0.5, -0.2, 0.5], velocity: [1.0, -0.2, 0.05]}
schedule:
  intervals: [0.3, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
  rule: explicit
  targets:
    - [0.0, 0.0, 0.0]
    - [0.0, -0.01, 0.06]
    - [0.7, -0.085, 0.1026]
    - [0.0, -0.02, 0.12]
    - [0.7, -0.095, 0.1626]
    - [0.0, -0.03, 0.18]
    - [0.7, -0.105, 0.2226]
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
sensor:                             # the camera and the ball-state estimator (docs/perception.md)
  kind: camera
  frame_rate: 200
  latency: 0.01
  noise_sigma: 0.001
  drop_probability: 0.02
  outlier_probability: 0.01
  outlier_radius: 0.05
  occlusion_distance: 0.04
  seed: 2
  replan: true
  replan_period: 0.02
planner: {commit_time: 0.05}
output: juggler_output/case2_camera
