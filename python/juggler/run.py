"""Run a juggling scenario from a YAML file: the Python mirror of run_scenario.

    python3 -m juggler.run FILE.yaml [--kinematic] [--linear] [--noise] [--out DIR] [--urdf FILE]
                                     [--no-figures] [--no-replay] [--allow-outside-output]

Writes the outputs the scenario asks for, as run_scenario does (juggler.run_with_outputs:
the CSV traces and summary, the gnuplot figures and the browser replay, in the scenario's
output: folder, or DIR/<name> with --out), then prints the run's message, what was written
where, and the same two RESULT lines as run_scenario (RESULT <name> ... and RESULT
<name>_detail p95_error_mm=... with the identified model, the timing decisions and the
joint that binds in each infeasible plan). Exit status: 0 completed within the envelope,
1 completed outside it or failed, 2 bad arguments or setup error (the C++ message on
stderr). Not mirrored: run_scenario's per-impact table (juggler.impact_table has it).
"""
import argparse
import os
import sys

import juggler


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m juggler.run", description=__doc__.splitlines()[0])
    p.add_argument("scenario", help="the scenario file (every key: docs/scenario_keys.md)")
    p.add_argument("--kinematic", action="store_true", help="paddles move exactly as planned (no robot)")
    p.add_argument("--linear", action="store_true", help="linear joint interpolation between ticks")
    p.add_argument("--noise", action="store_true", help="sensor noise 1 mm, 0.02 m/s")
    p.add_argument("--out", help="write DIR/<scenario name>/ instead of the scenario's output: folder")
    p.add_argument("--urdf", help="replace the robot's (first part's) URDF")
    p.add_argument("--no-figures", action="store_true", help="no gnuplot figures (CSV files and the replay only)")
    p.add_argument("--no-replay", action="store_true", help="no browser replay")
    p.add_argument("--allow-outside-output", action="store_true",
                   help="let the scenario's own output: folder leave the working folder")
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
        out_dir = os.path.join(a.out, s.name) if a.out else ""
        out = juggler.run_with_outputs(s, output_dir=out_dir, figures=not a.no_figures, replay=not a.no_replay,
                                       allow_outside_output=a.allow_outside_output or bool(a.out))
    except (ValueError, RuntimeError, OSError) as e:
        print(f"juggler.run: {e}", file=sys.stderr)
        return 2
    r = out.result
    print(f"{s.name}: {r.message}")
    for note in out.notes:
        print(f"  {note}")
    print(juggler.result_line(s.name, r))
    print(out.result_detail_line(s.name))
    return 0 if r.status.is_ok else 1


if __name__ == "__main__":
    sys.exit(main())
