# Case study 1 with a noisy state sensor: sigma 1 mm on the position, 0.02 m/s on the velocity.
name: case1-noise
ball: {position: [0.25, 0.0, 0.4], velocity: [1.65, -0.2, 0.05]}
schedule:
  intervals: [0.3, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
  rule: previous_impact
  first_target: [0.0, 0.0, 0.0]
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
sensor: {position_sigma: 0.001, velocity_sigma: 0.02, latency: 0.0, seed: 1}
envelope: {target_error: 0.05}      # the noise alone moves the ball by centimetres
output: juggler_output/case1-noise
