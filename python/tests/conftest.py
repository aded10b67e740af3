import os
import pathlib

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("JUGGLER_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))


@pytest.fixture
def source_dir():
    return SOURCE_DIR


@pytest.fixture
def run_scenario_exe():
    """The C++ run_scenario of the same build (set by CMake when examples are built)."""
    exe = os.environ.get("JUGGLER_RUN_SCENARIO")
    if not exe or not os.path.exists(exe):
        pytest.skip("the C++ run_scenario is not built (JUGGLER_BUILD_EXAMPLES=OFF)")
    return exe
