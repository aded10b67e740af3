"""A Monte-Carlo sweep on a local Dask cluster against the same sweep run serially (docs/python.md).

200 samples of 50 impacts each of the soak scenario (examples/scenarios/soak_alternating_camera.yaml:
the alternating pattern seen through the camera and the ball-state estimator) with
kinematic paddles, the world's rubber restitution and drag varied per sample
(world.rebound.restitution=scale:0.97:1.03, world.ball.drag_scale=uniform:0.9:1.1). The
serial run is juggler.sweep_serial in this process (one core); the Dask run is
juggler.sweep on a LocalCluster of 2 single-threaded process workers, whose start-up
(the cluster, the client, the module imported on every worker) is timed separately.
Prints

    RESULT dask samples=200 workers=2 ratio=<wall dask / wall serial> startup_s=... equal=1

equal=1 when the two tables agree in every column but wall_s (each run's own wall time).
Run from the repository root:

    PYTHONPATH=build/python /usr/bin/python3 examples/python/dask_sweep.py [--samples 200] [--impacts 50] [--workers 2]

(about 4 minutes on 2 cores). Target (docs/python.md): ratio <= 0.65.
"""
import argparse
import pathlib
import sys
import time

import numpy as np

import juggler
from juggler.sweep import write_csv

SCENARIO = pathlib.Path(__file__).resolve().parents[1] / "scenarios" / "soak_alternating_camera.yaml"
VARY = ["world.rebound.restitution=scale:0.97:1.03", "world.ball.drag_scale=uniform:0.9:1.1"]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--samples", type=int, default=200)
    p.add_argument("--impacts", type=int, default=50)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--csv", help="write the Dask table here (CSV)")
    a = p.parse_args(argv)
    from dask.distributed import Client, LocalCluster

    kw = dict(vary=VARY, samples=a.samples, seed=a.seed, impacts=a.impacts, kinematic=True)

    t0 = time.perf_counter()
    serial = juggler.sweep_serial(SCENARIO, **kw)
    serial_s = time.perf_counter() - t0

    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    client.run(lambda: __import__("juggler") and None)  # the module loaded on every worker
    startup_s = time.perf_counter() - t0
    try:
        t0 = time.perf_counter()
        table = juggler.dask_sweep(SCENARIO, client=client, **kw)
        dask_s = time.perf_counter() - t0
    finally:
        client.close()
        cluster.close()

    equal = table.dtype == serial.dtype and all(
        np.array_equal(table[n], serial[n], equal_nan=table[n].dtype.kind == "f")  # NaN: a figure not computed
        for n in table.dtype.names if n != "wall_s")
    if a.csv:
        write_csv(table, a.csv)
    ok = table["status"] == "ok"
    print(f"serial {serial_s:.2f} s, dask {dask_s:.2f} s on {a.workers} workers (start-up {startup_s:.2f} s); "
          f"{ok.sum()}/{len(table)} samples ok, median p95 error {np.median(table['p95_error_mm']):.3f} mm, "
          f"mean sample wall time {np.mean(serial['wall_s']):.3f} s serial, {np.mean(table['wall_s']):.3f} s on the "
          f"workers")
    print(f"RESULT dask samples={a.samples} workers={a.workers} ratio={dask_s / serial_s:.3f} "
          f"startup_s={startup_s:.2f} equal={int(equal)}")
    return 0 if equal else 1


if __name__ == "__main__":
    sys.exit(main())
