"""Calling overhead of the juggler Python module (docs/python.md).

One impact plan (case 1's first impact, docs/model.md section 7) called from Python,
against the same plan timed in a C++ loop inside the module (ImpactSolver.time_solves),
in the same process with the same inputs and the same solver object. Each figure is the
median of `repeats` batches of `n` calls (per call). Prints

    RESULT pyplan ratio=<python per call / C++ per call> python_us=... cpp_us=... n=... repeats=...

Run from the repository root:

    PYTHONPATH=build/python /usr/bin/python3 benchmarks/bench_python.py [--n 2000] [--repeats 7]

The target (docs/python.md): ratio <= 2. Exit status 1 above it.
"""
import argparse
import statistics
import sys
import time

import numpy as np

import juggler


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=2000, help="calls per batch")
    p.add_argument("--repeats", type=int, default=7, help="batches (the median is reported)")
    a = p.parse_args(argv)

    solver = juggler.make_default_impact_solver()
    measured = juggler.BallState([0.25, 0.0, 0.4], [1.65, -0.2, 0.05])
    target = np.zeros(3)
    dt_in, dt_out = 0.3, 0.5
    plan = solver.solve(measured, dt_in, dt_out, target)
    if not plan.status.is_ok:
        print(f"bench_python: the case-1 plan failed: {plan.status}", file=sys.stderr)
        return 2
    solve = solver.solve
    py, cpp = [], []
    for _ in range(a.repeats):  # interleaved: both see the same machine load
        t0 = time.perf_counter()
        for _ in range(a.n):
            solve(measured, dt_in, dt_out, target)
        py.append((time.perf_counter() - t0) / a.n)
        cpp.append(solver.time_solves(measured, dt_in, dt_out, target, a.n) / a.n)
    py_us, cpp_us = statistics.median(py) * 1e6, statistics.median(cpp) * 1e6
    ratio = py_us / cpp_us
    print(f"RESULT pyplan ratio={ratio:.3f} python_us={py_us:.2f} cpp_us={cpp_us:.2f} n={a.n} repeats={a.repeats}")
    return 0 if ratio <= 2.0 else 1


if __name__ == "__main__":
    sys.exit(main())
