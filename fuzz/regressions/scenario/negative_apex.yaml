name: low-apex
ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}
paddles: kinematic
timing: {mode: chosen}
pattern: {throws: [{hand: right, apex: -1}, {hand: left, apex: 0.6}]}
