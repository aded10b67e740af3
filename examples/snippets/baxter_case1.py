import math, os, tempfile, juggler, matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

mount = lambda side: juggler.paddle_mount(f"{side}_hand_link", (0, 0, 0.05), (math.pi, 0, 0), frame=f"{side}_paddle")
arm = {"s0": 0.08, "s1": -1.0, "e0": 1.19, "e1": 1.94, "w0": -0.67, "w1": 1.03, "w2": 0.5}  # untucked
guess = {f"{side}_{j}": (v if side == "right" or j in ("s1", "e1", "w1") else -v)
         for side in ("right", "left") for j, v in arm.items()}
scenario = juggler.Scenario.from_dict({
    "name": "baxter_case1",
    "ball": {"position": [0.25, 0.0, 0.4], "velocity": [1.65, -0.2, 0.05]},
    "schedule": {"intervals": [0.3] + [0.5] * 9, "rule": "previous_impact", "first_target": [0, 0, 0]},
    "rest": {"right": {"position": [0.0, 0.0, -0.1]}, "left": {"position": [0.7, 0.0, -0.1]}},
    "paddles": "robot",
    "robot": {"urdf": juggler.data_file("robot/baxter.urdf"), "position": [0.35, 0.8, -0.2], "rpy": [0, 0, -math.pi / 2],
              "paddles": {"right": mount("right"), "left": mount("left")},
              "locked_joints": ["head_pan"] + [f"{s}_gripper_{f}_finger_joint" for s in "lr" for f in "lr"],
              "initial_guess": guess, "paddle_radius": 0.15},
    "output": ""})
result = juggler.run(scenario)
t = result.impact_table()
plt.bar(t["index"], t["error"] * 1e3)
plt.xlabel("impact"); plt.ylabel("error (mm)")
plt.savefig(os.path.join(tempfile.gettempdir(), "baxter_case1.png"))
print(juggler.result_line(scenario.name, result))
