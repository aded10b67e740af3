name: type-error
ball: {position: [0.25, 0, 0.4], velocity: fast}
schedule: {intervals: [0.3, 0.5], rule: previous_impact, first_target: [0, 0, 0], repeat: many}
