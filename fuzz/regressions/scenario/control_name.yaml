name: "neck,tilt\n9,9"
ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}
schedule: {intervals: [0.3, 0.5]}
paddles: kinematic
