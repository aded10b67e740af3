# Case study 1 (docs/model.md section 7) in siteswap notation (docs/patterns.md): "1", one
# ball crossing every beat, a beat of 0.5 s, the first beat on the left paddle, every throw
# aimed at the ball's position at the previous impact. It compiles into case 1's throw list
# (case1.yaml's schedule, alternating.yaml's throws), and the run prints case 1's figures:
# the timing neither chooses nor previews (mode fixed, check false), as case 1's loop.
name: siteswap_1
ball: {position: [0.25, 0.0, 0.4], velocity: [1.65, -0.2, 0.05], spin: [0, 0, 0]}
pattern:
  siteswap: "1"
  beat: 0.5
  start_hand: left
  first_interval: 0.3
  first_target: [0.0, 0.0, 0.0]
  impacts: 10
timing: {mode: fixed, check: false}
rest:
  right: {position: [0.0, 0.0, -0.1], rpy: [0, 0, 0]}
  left:  {position: [0.7, 0.0, -0.1], rpy: [0, 0, 0]}
paddles: robot
robot:                              # the case-study robot (examples/robot/semi_humanoid.urdf)
  urdf: ../../robot/semi_humanoid.urdf
  paddles: {right: {frame: right_paddle}, left: {frame: left_paddle}}
  gaze: {frame: gaze_frame, axis: [1, 0, 0]}
  locked_joints: [base_x, base_y, base_yaw]
  initial_guess: {r_shoulder_pitch: -0.1, r_shoulder_roll: -0.3, r_shoulder_yaw: 0.3, r_elbow: -1.45,
                  l_shoulder_pitch: -0.1, l_shoulder_roll: 0.3, l_shoulder_yaw: -0.3, l_elbow: -1.45, neck_tilt: 0.5}
  paddle_radius: 0.15
  interpolation: cubic
sensor: {position_sigma: 0.0, velocity_sigma: 0.0, latency: 0.0, seed: 1}
output: juggler_output/siteswap_1
