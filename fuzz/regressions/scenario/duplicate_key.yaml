name: dup
ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}
schedule: {intervals: [0.3, 0.5]}
paddles: kinematic
planner: {ball: {mass: 0.0027, mass: 0.1}}
