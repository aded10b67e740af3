# Case 2's mixed sequence (docs/model.md section 7) as a pattern (docs/timing.md): the
# paper's eight impacts (left, right, right, left, ...: two in a row on the right), then a
# cycle that keeps the double right hit and closes on itself (left -> right, a right hop,
# right -> left), repeated for 100 impacts. Case 2's throws have its fixed 0.5 s; the
# cycle's are chosen in [0.4, 0.7] s with 0.5 s as the desired tempo.
name: pattern-case2-mixed
ball: {position: [0.5, -0.2, 0.5], velocity: [1.0, -0.2, 0.05]}
pattern:
  first_interval: 0.3
  impacts: 100
  cycle: 3
  throws:
    - {hand: left, target: [0.0, 0.0, 0.0], interval: 0.5}
    - {hand: right, target: [0.0, -0.01, 0.06], interval: 0.5}
    - {hand: right, target: [0.7, -0.085, 0.1026], interval: 0.5}
    - {hand: left, target: [0.0, -0.02, 0.12], interval: 0.5}
    - {hand: right, target: [0.7, -0.095, 0.1626], interval: 0.5}
    - {hand: left, target: [0.0, -0.03, 0.18], interval: 0.5}
    - {hand: right, target: [0.7, -0.105, 0.2226], interval: 0.5}
    # the cycle (impact 8 on): left -> right, right hop, right -> left
    - {hand: left, target: [0.0, -0.01, 0.06], interval: {min: 0.4, max: 0.7, desired: 0.5}}
    - {hand: right, target: [0.0, -0.02, 0.12], interval: {min: 0.4, max: 0.7, desired: 0.5}}
    - {hand: right, target: [0.7, -0.085, 0.1026], interval: {min: 0.4, max: 0.7, desired: 0.5}}
timing: {mode: chosen, cost: tempo}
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
output: juggler_output/pattern-case2-mixed
