"""The module installed into a prefix inside the build folder imports and plans (ctest
python_installed_module, after python_install)."""
import os
import subprocess
import sys

import pytest


def test_installed_module_imports_from_the_prefix(tmp_path):
    site = os.environ.get("JUGGLER_PYTHON_PREFIX_SITE")
    if not site:
        pytest.skip("run by ctest after the install step")
    code = ("import juggler, numpy as np; "
            "p = juggler.make_default_impact_solver().solve(juggler.BallState([0.25, 0, 0.4], [1.65, -0.2, 0.05]), "
            "0.3, 0.5, np.zeros(3)); "
            "print(juggler.__file__); print(np.max(np.abs(p.v_plus - [-1.550312, 0.123286, 2.549615])))")
    env = dict(os.environ, PYTHONPATH=site)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path, timeout=60)
    assert out.returncode == 0, out.stderr
    path, dv = out.stdout.split()
    assert path.startswith(site) and float(dv) < 1e-6


def test_installed_module_runs_the_baxter_example(source_dir, tmp_path):
    """examples/python/baxter_case1.py as written, from the repository root, on the installed module."""
    site = os.environ.get("JUGGLER_PYTHON_PREFIX_SITE")
    if not site:
        pytest.skip("run by ctest after the install step")
    env = dict(os.environ, PYTHONPATH=site)
    out = subprocess.run([sys.executable, "examples/python/baxter_case1.py", "--out", str(tmp_path / "b.png")],
                         capture_output=True, text=True, env=env, cwd=source_dir, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    result = [l for l in out.stdout.splitlines() if l.startswith("RESULT baxter_case1 ")]
    assert len(result) == 1 and " impacts=10 " in result[0] and " status=ok " in result[0], out.stdout
    assert (tmp_path / "b.png").stat().st_size > 5000
