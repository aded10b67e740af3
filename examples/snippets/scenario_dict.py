import juggler

d = {"name": "mine", "ball": {"position": [0.25, 0, 0.4], "velocity": [1.65, -0.2, 0.05]},
     "schedule": {"intervals": [0.3] + [0.5] * 9, "rule": "previous_impact"},
     "paddles": "robot",
     "robot": {"urdf": juggler.data_file("robot/semi_humanoid.urdf"),
               "paddles": {"right": juggler.paddle_mount("r_hand_link", (0.03, 0, -0.1), (1.570796327, 0, 1.570796327)),
                           "left": juggler.paddle_mount("l_hand_link", (0.03, 0, -0.1), (1.570796327, 0, 1.570796327))},
               "locked_joints": ["base_x", "base_y", "base_yaw"]}}
s = juggler.Scenario.from_dict(d)           # relative paths against base_dir="."
r = juggler.run(s)                          # a progress bar when stderr is a terminal
t = r.impact_table()                        # t["error"] (m), t["point"] (n, 3) ...
print(juggler.result_line(s.name, r))
