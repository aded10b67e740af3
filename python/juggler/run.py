"""Run a juggling scenario from a YAML file: the Python mirror of run_scenario.

    python3 -m juggler.run FILE.yaml [--kinematic] [--linear] [--noise] [--out DIR] [--urdf FILE]

Prints the run's message and ends with the same RESULT line as run_scenario (a progress
bar of impacts on stderr when it is a terminal). Exit
status: 0 completed within the envelope, 1 completed outside it or failed, 2 bad
arguments or setup error (the C++ message on stderr). Not mirrored yet: the per-impact
table, the CSV traces, the gnuplot figures and the replay page (run_scenario writes
them); --out and --no-figures are accepted and write nothing.
"""
import argparse
import sys

import juggler


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m juggler.run", description=__doc__.splitlines()[0])
    p.add_argument("scenario", help="the scenario file (format: include/juggler/config/scenario.h)")
    p.add_argument("--kinematic", action="store_true", help="paddles move exactly as planned (no robot)")
    p.add_argument("--linear", action="store_true", help="linear joint interpolation between ticks")
    p.add_argument("--noise", action="store_true", help="sensor noise 1 mm, 0.02 m/s")
    p.add_argument("--out", help="accepted for run_scenario compatibility (no files are written)")
    p.add_argument("--urdf", help="replace the robot's (first part's) URDF")
    p.add_argument("--no-figures", action="store_true", help="accepted for run_scenario compatibility")
    a = p.parse_args(argv)
    try:
        s = juggler.load_scenario(a.scenario)
        if a.kinematic:
            s.mode = juggler.PaddleMode.kinematic
        if a.linear:
            s.interpolation = juggler.JointInterpolation.linear
        if a.noise:
            s.position_sigma = 1e-3
            s.velocity_sigma = 0.02
        if a.urdf and s.urdf:
            s.urdf = a.urdf
        r = juggler.run(s)
    except (ValueError, RuntimeError) as e:
        print(f"juggler.run: {e}", file=sys.stderr)
        return 2
    print(f"{s.name}: {r.message}")
    print(juggler.result_line(s.name, r))
    return 0 if r.status.is_ok else 1


if __name__ == "__main__":
    sys.exit(main())
