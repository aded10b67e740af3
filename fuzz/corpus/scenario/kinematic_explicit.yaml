name: explicit-kinematic
ball: {position: [0.5, -0.2, 0.5], velocity: [1, -0.2, 0.05]}
schedule:
  intervals: [0.3, 0.5, 0.5]
  repeat: 5
  rule: explicit
  targets: [[0, 0, 0], [0, -0.01, 0.06], [0.7, -0.085, 0.1026]]
  timing: paper
paddles: kinematic
planner:
  ball: {mass: 2.7e-3, radius: 0.02, drag_coefficient: 0.45}
  rebound: {Avv: [[0.3, 0, 0], [0, 0.3, 0], [0, 0, -0.8]], Avw: [[0, 0.014, 0], [-0.014, 0, 0], [0, 0, 0]],
            Awv: [[0, -52.8, 0], [52.8, 0, 0], [0, 0, 0]], Aww: [[-0.05, 0, 0], [0, -0.05, 0], [0, 0, 1]]}
  impact: {prediction: forward, orientation: normal_velocity, placement: ball_centre, initial_guess: drag_free}
world:
  ball: {drag_scale: 1.2}
  rebound: {right: {restitution: 0.75}, left: {k_p: 2e-3}}
  paddle_radius: [0.15, 0.12]
  paddle_delay: 0.002
  floor_height: -0.6
simulator: {dt: 0.001, miss_window: 0.1, time_margin: 1.0}
output: ""
