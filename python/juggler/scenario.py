"""Scenarios built in Python, runs with a progress bar, results as NumPy tables.

A scenario dict has the keys of the YAML format (include/juggler/config/scenario.h,
docs/python.md): it is written as JSON text (a subset of YAML) and parsed by the one C++
parser, sim::parse_scenario, so a dict and the equivalent YAML file give the same
scenario, with the same error messages.
"""
import json
import sys
import threading

import numpy as np

from . import _juggler


def _plain(x):
    """JSON for NumPy values: arrays as lists, NumPy scalars as numbers."""
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"scenario dict: a {type(x).__name__} is not a scenario value (numbers, strings, lists, dicts)")


def scenario_yaml(d):
    """The scenario dict as YAML text (JSON flow style). ValueError for NaN or infinite numbers."""
    if not isinstance(d, dict):
        raise TypeError("scenario_from_dict: expected a dict with the keys of the YAML format")
    try:
        return json.dumps(d, default=_plain, allow_nan=False)
    except ValueError as e:
        raise ValueError(f"scenario dict: {e} (NaN and infinity are not scenario values)") from None


def scenario_from_dict(d, base_dir="."):
    """A Scenario from a dict with the YAML format's keys (relative paths: against base_dir).

    Errors are those of the YAML parser: RuntimeError naming the key ('<dict>: unknown key
    ...'), ValueError from the values' validation.
    """
    return _juggler.parse_scenario(scenario_yaml(d), str(base_dir), "<dict>")


def paddle_mount(link, position=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0), frame=None):
    """A paddle attached to URDF link `link` at (position (m), rpy (rad), R = Rz Ry Rx) in
    the link's frame, for scenario['robot']['paddles']['right' | 'left']: the paddle frame
    (origin at the centre of the hitting surface, z its outward normal) is added to the
    model, the URDF file is not edited. frame: its name (default '<link>_paddle')."""
    return {"frame": frame or f"{link}_paddle", "link": link, "position": [float(v) for v in position],
            "rpy": [float(v) for v in rpy]}


def run(scenario, progress=None):
    """Run a scenario (juggler._juggler.run) and return its SimResult; no files are written
    (juggler.run_with_outputs writes the scenario's output: folder, the replay included).

    progress: True shows a tqdm progress bar of impacts on stderr, False none, None (the
    default) only when stderr is a terminal (interactive). The run releases the GIL either
    way; with the bar it runs in a worker thread while this one draws.
    """
    if progress is None:
        progress = sys.stderr.isatty()
    if not progress:
        return _juggler.run(scenario)
    from tqdm import tqdm

    counter = _juggler.RunProgress()
    out = {}

    def work():
        try:
            out["result"] = _juggler.run_with_progress(scenario, counter)
        except BaseException as e:  # re-raised in the caller's thread
            out["error"] = e

    total = scenario.scheduled_impacts or None
    t = threading.Thread(target=work, name="juggler.run", daemon=True)
    with tqdm(total=total, desc=scenario.name, unit="impact", file=sys.stderr, leave=False) as bar:
        t.start()
        while t.is_alive():
            t.join(0.1)
            bar.update(counter.impacts - bar.n)
        bar.update(counter.impacts - bar.n)
    if "error" in out:
        raise out["error"]
    return out["result"]


IMPACT_COLUMNS = [("index", "i4"), ("paddle", "i4"), ("time", "f8"), ("planned_time", "f8"), ("error", "f8"),
                  ("plan_error", "f8"), ("paddle_speed", "f8"), ("point", "f8", (3,)),
                  ("expected", "f8", (3,)), ("target", "f8", (3,)), ("v_minus", "f8", (3,)),
                  ("v_plus", "f8", (3,))]


def impact_table(result):
    """The per-impact outcomes of a SimResult as a NumPy structured array, one row per kept
    impact (oldest first): index (1-based), paddle (0 right, 1 left), time and planned_time
    (s), error and plan_error (m), paddle_speed (m/s), point, expected, target (m, world) and
    v_minus, v_plus (m/s, world)."""
    n = len(result.impact_index)
    t = np.zeros(n, dtype=IMPACT_COLUMNS)
    for name, *_ in IMPACT_COLUMNS:
        t[name] = getattr(result, "impact_" + name)
    return t


def _install():
    _juggler.Scenario.from_dict = staticmethod(scenario_from_dict)
    _juggler.SimResult.impact_table = impact_table


_install()
