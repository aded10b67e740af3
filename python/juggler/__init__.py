"""juggler: dual-hand nonprehensile ball juggling after Serra et al., IFAC 2017.

Python bindings (pybind11) of the C++ library: the ball (parameters, adaptive
Dormand-Prince flight, the impact reset map), the per-impact solver, least squares on
Python residuals (least_squares), the SE(3) segment planner, the robot (kinematics,
CLIK), the scenarios (YAML or dicts, run with a progress bar, results as arrays) and
Monte-Carlo sweeps on dask.distributed (dask_sweep; the module juggler.sweep).
World frame, z up (gravity along -z), SI units (m, m/s, rad/s, s, kg); vectors are
NumPy arrays of shape (3,), rotations (3, 3). Statuses are Python enums with the C++
sign convention (0 ok, > 0 degraded but usable, < 0 failure). Setup errors raise
ValueError (C++ std::invalid_argument) or RuntimeError (std::runtime_error) with the
C++ messages. See docs/python.md.
"""
from ._juggler import *  # noqa: F401,F403
from ._juggler import __version__  # noqa: F401
from .scenario import impact_table, paddle_mount, run, scenario_from_dict, scenario_yaml  # noqa: F401,E402
from . import sweep  # noqa: F401,E402  (the module; calling it is the deprecated name of dask_sweep)
from .sweep import dask_sweep, sweep_serial  # noqa: F401,E402
