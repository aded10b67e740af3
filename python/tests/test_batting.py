"""The impact solver bindings: the case-1 first impact against the packaging test's reference."""
import math
import threading

import numpy as np
import pytest

import juggler as j

# The first impact of case 1: v+ of tests/packaging/main.cpp (an independent reference, 6 digits).
V_PLUS_REFERENCE = np.array([-1.550312, 0.123286, 2.549615])


def case1_first_plan(solver=None):
    solver = solver or j.make_default_impact_solver()
    return solver.solve(j.BallState([0.25, 0.0, 0.4], [1.65, -0.2, 0.05]), 0.3, 0.5, np.zeros(3))


def test_case1_first_impact_v_plus():
    plan = case1_first_plan()
    assert plan.status == j.ImpactStatus.ok and plan.status.usable
    assert np.max(np.abs(plan.v_plus - V_PLUS_REFERENCE)) < 1e-6
    assert plan.stage1_residual < 1e-10 and plan.stage2_residual < 1e-10


def test_plan_is_self_consistent():
    plan = case1_first_plan()
    # the paddle's normal and rotation, and the reset map of the default racket with the
    # planned paddle velocity gives the planned v+ (docs/model.md sections 2-3)
    assert np.allclose(plan.world_R_paddle @ np.array([0, 0, 1.0]), plan.normal, atol=1e-15)
    assert np.allclose(j.paddle_rotation(plan.theta, plan.phi), plan.world_R_paddle, atol=1e-15)
    v, _ = j.elastic_racket().apply(plan.world_R_paddle, plan.world_v_paddle, plan.v_minus, plan.w_minus)
    assert np.max(np.abs(v - plan.v_plus)) < 1e-12
    # surface contact placement: the paddle centre is one radius below the ball centre along n
    assert np.allclose(plan.world_p_paddle, plan.p_imp - 0.02 * plan.normal, atol=1e-15)
    # the forward flight from (p_imp, v+) over dt_out reaches the target (0, 0, 0)
    r = j.integrate(j.make_flight_model(), j.BallState(plan.p_imp, plan.v_plus, plan.w_plus), 0.5)
    assert np.max(np.abs(r.state.p)) < 1e-9


def test_bad_solver_input():
    solver = j.make_default_impact_solver()
    nan_plan = solver.solve(j.BallState([math.nan, 0, 0.4], [1.65, -0.2, 0.05]), 0.3, 0.5, np.zeros(3))
    assert nan_plan.status == j.ImpactStatus.invalid_measurement and nan_plan.status.is_failure
    assert nan_plan.status.description == "invalid measurement: NaN or infinite ball state"
    assert case1_first_plan(solver).status == j.ImpactStatus.ok  # the solver recovers
    assert solver.solve(j.BallState([0.25, 0, 0.4], [1.65, -0.2, 0.05]), -0.3, 0.5,
                        np.zeros(3)).status == j.ImpactStatus.invalid_interval
    o = j.ImpactOptions()
    o.max_tilt = 0.0
    with pytest.raises(ValueError) as e:
        j.make_default_impact_solver(o)
    assert str(e.value) == "ImpactOptions.max_tilt: expected (0, pi] rad"
    with pytest.raises(ValueError, match=r"BallParams\.mass = nan"):
        j.make_default_impact_solver(ball=j.BallParams(mass=math.nan))


def test_solve_releases_the_gil():
    # Two threads, one solver each, solving while the GIL is released: their plans equal
    # the serial one bit for bit (no shared state between solvers). This checks the
    # threaded use, not the release itself (a held GIL would also pass).
    results = [None, None]

    def work(k):
        s = j.make_default_impact_solver()
        for _ in range(20):
            results[k] = case1_first_plan(s)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    serial = case1_first_plan()
    for r in results:
        assert np.array_equal(r.v_plus, serial.v_plus)
