"""Monte-Carlo sweeps on Dask (docs/python.md): the module juggler.sweep.

`juggler.dask_sweep(...)` (this module's dask_sweep) runs a sweep on dask.distributed;
`sweep_serial(...)` the same in this process; `write_csv(table, path)` writes a table.
Calling the module itself, `juggler.sweep(...)`, is the old name of dask_sweep: it still
works for one release and warns (DeprecationWarning).

The unit of work is the C++ run_sweep_sample (include/juggler/study/sweep.h): one sample's
row is a function of (spec, sample index) only, so the table is the same whatever the
number of workers, the batching or the order the tasks finish in. Tasks are batches of
sample indices; each returns its rows as text fields in the C++ column order
(sweep_fields), and the table is assembled sorted by sample as a NumPy structured array
with exactly the C++ sweep's columns (sweep_columns). The GIL is released while C++ runs.
"""
import functools
import math
import os
import pathlib
import sys
import types
import warnings

import numpy as np

from . import _juggler
from .scenario import scenario_yaml

# Column types (study/sweep.h, SweepRow; the integer() and text() fields of record() in
# src/study/sweep.cpp): the integers and the text; every other column (the varied values
# and draws, the errors, the times) is float64. A column the C++ sweep adds later is
# float64 if every row parses as a number, else text.
_INTEGER = {"sample": "i8", "sensor_seed": "u8", "impacts": "i8", "scheduled_impacts": "i8", "drops": "i8",
            "non_finite_errors": "i8", "envelope_exits": "i8", "identifying": "i8", "kd_identified": "i8",
            "e_identified": "i8", "model_updates": "i8"}
_TEXT = {"status", "drop_reason", "message"}


def make_spec(scenario, vary=(), samples=10, seed=1, impacts=0, kinematic=False):
    """The sweep's plain description (picklable: sent to the workers) and its validated SweepSpec.

    scenario: a YAML file (str or pathlib.Path; read here and sent as text, relative paths
    resolved against its folder, so workers need only the files it names, e.g. a URDF) or a
    scenario dict (juggler.scenario_from_dict's format, relative paths against the working
    directory). vary: PATH=SPEC strings (SweepParameter). ValueError from the C++
    validation, naming the field.
    """
    if isinstance(scenario, dict):
        yaml, base = scenario_yaml(scenario), os.getcwd()
    elif isinstance(scenario, (str, os.PathLike)):
        path = pathlib.Path(scenario)
        try:
            yaml = path.read_text()
        except OSError as e:
            raise RuntimeError(f"juggler.sweep scenario {str(path)!r}: {e.strerror}") from None
        base = str(path.resolve().parent)
    else:
        raise TypeError("juggler.sweep scenario: expected a YAML file path or a scenario dict")
    if isinstance(vary, str):
        vary = [vary]
    desc = {"scenario_yaml": yaml, "base_dir": base, "vary": [str(v) for v in vary], "samples": int(samples),
            "seed": int(seed), "impacts": int(impacts), "kinematic": bool(kinematic)}
    spec = _spec_of(_key(desc))
    spec.validate()
    return desc, spec


@functools.lru_cache(maxsize=4)
def _spec_of(items):
    d = dict(items)
    return _juggler.SweepSpec(scenario_yaml=d["scenario_yaml"], base_dir=d["base_dir"], vary=list(d["vary"]),
                              samples=d["samples"], seed=d["seed"], impacts=d["impacts"], kinematic=d["kinematic"])


def _key(desc):
    return tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in desc.items()))


def run_batch(desc, samples):
    """A task: the rows (text fields, C++ column order) of the given sample indices."""
    return _juggler.run_sweep_fields(_spec_of(_key(desc)), list(samples))


def table(columns, rows):
    """Rows of text fields (column order) as a structured array sorted by sample."""
    rows = sorted(rows, key=lambda r: int(r[0]))
    cols = list(zip(*rows)) if rows else [() for _ in columns]
    dtype, data = [], []
    for name, col in zip(columns, cols):
        if name in _INTEGER:
            dtype.append((name, _INTEGER[name]))
            data.append([int(v) for v in col])
            continue
        if name not in _TEXT:
            try:
                data.append([float(v) for v in col])
                dtype.append((name, "f8"))
                continue
            except ValueError:
                pass
        width = max([len(v) for v in col] + [1])
        dtype.append((name, f"U{width}"))
        data.append(list(col))
    t = np.empty(len(rows), dtype=dtype)
    for (name, _), d in zip(dtype, data):
        t[name] = d
    return t


def write_csv(table, path):
    """A sweep table as CSV: a header of the columns, text fields quoted per RFC 4180 (as
    the C++ write_sweep_csv: always quoted, an inner quote doubled, newlines kept inside
    the quotes), numbers in the shortest form that reads back (repr). Written to a
    temporary name beside `path` and renamed into place (os.replace): a killed writer
    leaves the previous file whole (docs/bad_input.md, "Outputs")."""
    import tempfile

    def cell(v):
        if isinstance(v, str):
            return '"' + v.replace('"', '""') + '"'
        return repr(float(v)) if isinstance(v, float) else str(v)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=os.path.basename(path) + ".tmp-", dir=folder)
    try:
        with os.fdopen(fd, "w", newline="") as f:
            f.write(",".join(table.dtype.names) + "\n")
            for row in table.tolist():
                f.write(",".join(cell(v) for v in row) + "\n")
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp's 0600 would make the table private
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def batches(samples, size):
    return [list(range(i, min(i + size, samples))) for i in range(0, samples, size)]


def sweep_serial(scenario, vary=(), samples=10, seed=1, impacts=0, kinematic=False):
    """The same table computed here, one sample after another (no Dask): the reference."""
    desc, spec = make_spec(scenario, vary, samples, seed, impacts, kinematic)
    return table(spec.columns(), run_batch(desc, range(spec.samples)))


def dask_sweep(scenario, vary=(), samples=10, seed=1, client=None, impacts=0, kinematic=False, batch_size=None,
               workers=None, progress=None):
    """A Monte-Carlo sweep of `samples` runs of a scenario through dask.distributed.

    scenario: a YAML file or a scenario dict (see make_spec); vary: PATH=SPEC strings
    (e.g. 'world.rebound.restitution=scale:0.85:1.15', include/juggler/study/sweep.h);
    seed: the sweep's seed (sample k's draws and sensor noise are functions of (seed, k));
    impacts: impacts per sample (0: the scenario's; more stretches its pattern);
    kinematic: paddles move as planned (no robot).
    client: None starts a LocalCluster of `workers` (default os.cpu_count()) single-threaded
    process workers on this machine and closes it afterwards; a dask.distributed.Client or a
    scheduler address ('tcp://host:8786') runs on that cluster (workers need this module
    and the files the scenario names). Tasks are batches of batch_size sample indices
    (default: about 8 batches per worker thread).
    progress: a tqdm bar of finished samples (None: when stderr is a terminal).

    Returns a NumPy structured array with the C++ sweep's columns (SweepSpec.columns(),
    docs/sweep.md), one row per sample sorted by sample: equal, wall_s aside, to
    sweep_serial and to the C++ run_sweep whatever the number of workers.
    """
    import sys

    from dask.distributed import Client, LocalCluster, as_completed

    desc, spec = make_spec(scenario, vary, samples, seed, impacts, kinematic)
    own = []
    try:
        if client is None:
            n = workers or os.cpu_count() or 1
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
            own.append(cluster)
            client = Client(cluster)
            own.append(client)
        elif isinstance(client, str):
            client = Client(client)
            own.append(client)
        threads = sum(client.nthreads().values()) or 1
        size = batch_size or max(1, math.ceil(spec.samples / (8 * threads)))
        futures = client.map(run_batch, [desc] * len(batches(spec.samples, size)), batches(spec.samples, size),
                             pure=False)
        if progress is None:
            progress = sys.stderr.isatty()
        rows = []
        bar = None
        if progress:
            from tqdm import tqdm
            bar = tqdm(total=spec.samples, desc="sweep", unit="sample", file=sys.stderr, leave=False)
        try:
            for f in as_completed(futures):
                part = f.result()
                rows.extend(part)
                if bar:
                    bar.update(len(part))
        finally:
            if bar:
                bar.close()
        return table(spec.columns(), rows)
    finally:
        for c in reversed(own):
            c.close()


class _CallableModule(types.ModuleType):
    """juggler.sweep is this module; calling it is the deprecated name of dask_sweep."""

    def __call__(self, *args, **kwargs):
        warnings.warn("juggler.sweep(...) is deprecated: call juggler.dask_sweep(...) (juggler.sweep is the module)",
                      DeprecationWarning, stacklevel=2)
        return dask_sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
