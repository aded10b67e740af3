"""Case 1 (docs/model.md section 7) on Rethink Robotics' Baxter, built in Python.

Loads Baxter's public URDF from examples/robot (shipped with its licence; the path is
relative to the repository root), attaches a paddle to each hand from Python (the URDF is not edited), runs the
ten impacts of case 1 on the robot (CLIK at 1 kHz), plots the error per impact with
matplotlib and prints the RESULT line (the same as
`run_scenario examples/scenarios/baxter_case1.yaml`, the YAML twin of this scenario).

Run from the repository root, with the build-tree module:

    PYTHONPATH=build/python /usr/bin/python3 examples/python/baxter_case1.py [--out baxter_case1.png]

or with the installed one (cmake --install build; /usr/local is on Debian's sys.path,
another prefix needs PYTHONPATH=PREFIX/lib/python3.11/dist-packages).
"""
import argparse
import math
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import juggler  # noqa: E402


def baxter_case1(urdf):
    """Case 1's pattern on Baxter: the scenario of examples/scenarios/baxter_case1.yaml."""
    # Each paddle's surface 5 cm beyond the hand frame, its normal opposite to the hand's z
    # axis (hand pointing down, paddle facing up).
    right = juggler.paddle_mount("right_hand_link", (0, 0, 0.05), (math.pi, 0, 0), frame="right_paddle")
    left = juggler.paddle_mount("left_hand_link", (0, 0, 0.05), (math.pi, 0, 0), frame="left_paddle")
    return {
        "name": "baxter_case1",
        "ball": {"position": [0.25, 0.0, 0.4], "velocity": [1.65, -0.2, 0.05]},
        "schedule": {"intervals": [0.3] + [0.5] * 9, "rule": "previous_impact", "first_target": [0.0, 0.0, 0.0]},
        "rest": {"right": {"position": [0.0, 0.0, -0.1], "rpy": [0, 0, 0]},
                 "left": {"position": [0.7, 0.0, -0.1], "rpy": [0, 0, 0]}},
        "paddles": "robot",
        "robot": {
            "urdf": str(urdf),
            # Baxter stands at y = 0.8 m facing -y, its base 0.2 m below the world origin
            "position": [0.35, 0.8, -0.2],
            "rpy": [0, 0, -math.pi / 2],
            "paddles": {"right": right, "left": left},
            "locked_joints": ["head_pan", "l_gripper_l_finger_joint", "l_gripper_r_finger_joint",
                              "r_gripper_l_finger_joint", "r_gripper_r_finger_joint"],
            # baxter_tools' "untucked" arms, a start near the rest poses
            "initial_guess": {"right_s0": 0.08, "right_s1": -1.0, "right_e0": 1.19, "right_e1": 1.94,
                              "right_w0": -0.67, "right_w1": 1.03, "right_w2": 0.5, "left_s0": -0.08,
                              "left_s1": -1.0, "left_e0": -1.19, "left_e1": 1.94, "left_w0": 0.67,
                              "left_w1": 1.03, "left_w2": -0.5},
            "paddle_radius": 0.15,
        },
        "output": "",
    }


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--urdf", default="examples/robot/baxter.urdf", help="Baxter's URDF")
    p.add_argument("--out", default="baxter_case1.png", help="the figure (PNG)")
    a = p.parse_args(argv)
    urdf = pathlib.Path(a.urdf)
    if not urdf.exists():
        print(f"baxter_case1.py: {urdf} not found (run from the repository root)", file=sys.stderr)
        return 2

    # The robot on its own first: the URDF, and a paddle on the right hand.
    baxter = juggler.Robot.from_urdf_file(str(urdf))
    hand_T_paddle = np.eye(4)
    hand_T_paddle[:3, :3] = np.diag([1.0, -1.0, -1.0])  # rpy (pi, 0, 0)
    hand_T_paddle[2, 3] = 0.05
    with_paddle = baxter.with_frame("right_paddle", "right_hand_link", hand_T_paddle)
    print(f"{baxter.name}: {baxter.nq} joints, right paddle at "
          f"{with_paddle.forward_kinematics(with_paddle.neutral_configuration(), 'right_paddle')[:3, 3]} m "
          f"(neutral configuration, URDF root frame)")

    scenario = juggler.Scenario.from_dict(baxter_case1(urdf))
    result = juggler.run(scenario)  # a progress bar when interactive
    print(f"{scenario.name}: {result.message}")

    t = result.impact_table()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    colours = np.where(t["paddle"] == 0, "tab:red", "tab:blue")
    ax.bar(t["index"], t["error"] * 1e3, color=colours)
    ax.set_xlabel("impact")
    ax.set_ylabel("error (mm)")
    ax.set_title(f"{scenario.name}: error per impact (red: right paddle, blue: left)", fontsize=10)
    ax.set_xticks(t["index"])
    fig.tight_layout()
    fig.savefig(a.out, dpi=100)
    print(f"wrote {a.out}")
    print(juggler.result_line(scenario.name, result))
    return 0 if result.status.is_ok else 1


if __name__ == "__main__":
    sys.exit(main())
