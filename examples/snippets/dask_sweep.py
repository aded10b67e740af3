import numpy as np
import juggler

if __name__ == "__main__":  # the workers are processes: they import this file
    path = juggler.data_file("scenarios/soak_alternating_camera.yaml")
    vary = ["world.rebound.restitution=scale:0.97:1.03", "world.ball.drag_scale=uniform:0.9:1.1"]
    t = juggler.dask_sweep(path, vary=vary, samples=8, seed=1, impacts=10, kinematic=True,
                           workers=2, progress=False)      # a LocalCluster of 2 workers (default os.cpu_count())
    # juggler.dask_sweep(..., client=client)               # a dask.distributed.Client
    # juggler.dask_sweep(..., client="tcp://scheduler:8786")  # a running cluster
    serial = juggler.sweep_serial(path, vary=vary, samples=8, seed=1, impacts=10, kinematic=True)
    same = all(np.array_equal(t[c], serial[c], equal_nan=t[c].dtype.kind == "f")
               for c in t.dtype.names if c != "wall_s")          # wall_s: the clock
    print(f"{len(t)} samples, {np.count_nonzero(t['status'] == 'ok')} ok; equal to the serial run: {same}")
    print(t[t["status"] == "ok"]["p95_error_mm"])
