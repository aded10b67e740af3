# Case study 3's tempo as a preference (docs/timing.md): the shrinking intervals 0.6 s down
# to 0.3 s are the desired ones, each chosen in [0.25, 0.8] s within the robot's limits
# (the cost: the deviation from the tempo). On the case-study robot the limits do not bind:
# the loop keeps the tempo and no hit comes early (beside case3_paper.yaml, where they do).
name: case3-auto
ball: {position: [0.25, 0.0, 0.4], velocity: [1.65, -0.2, 0.05]}
schedule:
  intervals: [0.3, 0.6, 0.55, 0.5, 0.45, 0.4, 0.35, 0.3]
  rule: previous_impact
  first_target: [0.0, 0.0, 0.0]
timing: {mode: chosen, cost: tempo, range: [0.25, 0.8]}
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
sensor: {position_sigma: 0.0, velocity_sigma: 0.0, latency: 0.0, seed: 1}
output: juggler_output/case3-auto
