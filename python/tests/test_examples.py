"""The Python examples of examples/python/, run as written from the repository root."""
import os
import subprocess
import sys

import pytest

import juggler as j


def result_line_of(text):
    lines = [l for l in text.splitlines() if l.startswith("RESULT ")]
    assert len(lines) == 1, text
    return lines[0]


def test_baxter_case1_example_equals_the_yaml_scenario(source_dir, tmp_path):
    png = tmp_path / "baxter_case1.png"
    p = subprocess.run([sys.executable, "examples/python/baxter_case1.py", "--out", str(png)], cwd=source_dir,
                       capture_output=True, text=True, timeout=120, env=dict(os.environ))
    assert p.returncode == 0, p.stdout + p.stderr
    # the scenario built in Python (paddles attached from Python) is the YAML twin's
    s = j.load_scenario(str(source_dir / "examples" / "scenarios" / "baxter_case1.yaml"))
    r = j.run(s, progress=False)
    assert r.status == j.SimStatus.ok and r.impact_count == 10
    assert result_line_of(p.stdout) == j.result_line(s.name, r)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000


def test_dask_sweep_example_runs_as_written(source_dir):
    """examples/python/dask_sweep.py at a tiny size (its 200-sample figure is in docs/python.md)."""
    p = subprocess.run([sys.executable, "examples/python/dask_sweep.py", "--samples", "6", "--impacts", "4"],
                       cwd=source_dir, capture_output=True, text=True, timeout=120, env=dict(os.environ))
    assert p.returncode == 0, p.stdout + p.stderr
    line = result_line_of(p.stdout)
    assert line.startswith("RESULT dask samples=6 workers=2 ratio=") and line.endswith(" equal=1"), line
    fields = dict(kv.split("=") for kv in line.split()[2:])
    assert float(fields["ratio"]) > 0 and float(fields["startup_s"]) > 0
