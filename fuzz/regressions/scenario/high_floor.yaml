name: high-floor
ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}
schedule: {intervals: [0.3, 0.5], rule: previous_impact, first_target: [0, 0, 0]}
world: {floor_height: 10}
paddles: kinematic
