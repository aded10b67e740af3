# A one-hand bounce (docs/timing.md): each paddle hits the ball twice in a row, a hop on
# itself, then a pass to the other paddle (left hop, left -> right, right hop, right ->
# left), 0.5 s between impacts, repeated for 100 impacts. Between its two hits a paddle
# goes straight from one impact state to the next (docs/model.md section 4). Each hop
# drifts 0.1 m towards the other paddle: a purely vertical throw stops at the ball's slow
# apex, where the impact solver's flight mesh exceeds its work bound (kWorkLimit).
name: pattern-one-hand-bounce
ball: {position: [0.25, 0.0, 0.4], velocity: [1.65, -0.2, 0.05]}
pattern:
  first_interval: 0.3
  impacts: 100
  throws:
    - {hand: left, target: [0.6, 0.0, 0.05], interval: 0.5}
    - {hand: left, target: [0.0, 0.0, 0.0], interval: 0.5}
    - {hand: right, target: [0.1, 0.0, 0.05], interval: 0.5}
    - {hand: right, target: [0.7, 0.0, 0.0], interval: 0.5}
timing: {mode: fixed, check: true}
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
output: juggler_output/pattern-one-hand-bounce
