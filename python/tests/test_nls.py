"""juggler.least_squares: the library's Levenberg-Marquardt (docs/nls.md) on Python residuals.

Oracles: NIST StRD Misra1a's certified parameters, standard deviations and residual sum of
squares (the thresholds tests/test_nist.cpp asserts for the same solver in C++: parameters
to LRE >= 6, standard deviations to LRE >= 4), NumPy's linear least squares for a linear
model (parameters and s2 (A^T A)^-1), and the analytic-Jacobian solve against the
central-difference one. Bad input raises with the message naming what is wrong.
"""
import math
import os
import pathlib

import numpy as np
import pytest

import juggler

NIST = pathlib.Path(__file__).resolve().parents[2] / "data" / "nist"


def read_nist(name):
    """(x, y, start1, start2, certified, certified_sd, certified_rss) of a NIST StRD file."""
    lines = (NIST / f"{name}.dat").read_text().splitlines()
    start1, start2, cert, sd = [], [], [], []
    rss = None
    data_at = None
    for i, line in enumerate(lines):
        t = line.split()
        if len(t) >= 6 and t[0].startswith("b") and t[1] == "=":
            start1.append(float(t[2]))
            start2.append(float(t[3]))
            cert.append(float(t[4]))
            sd.append(float(t[5]))
        if line.startswith("Residual Sum of Squares:"):
            rss = float(t[-1])
        if t[:3] == ["Data:", "y", "x"]:
            data_at = i + 1
    xy = np.array([[float(v) for v in l.split()] for l in lines[data_at:] if l.strip()])
    return xy[:, 1], xy[:, 0], np.array(start1), np.array(start2), np.array(cert), np.array(sd), rss


def lre(value, certified):
    err = np.max(np.abs(np.asarray(value) - certified) / np.abs(certified))
    return 15.0 if err == 0 else -math.log10(err)


@pytest.fixture(scope="module")
def misra1a():
    return read_nist("Misra1a")


def misra_fun(x, y):
    return lambda b: b[0] * (1.0 - np.exp(-b[1] * x)) - y


def misra_jac(x):
    return lambda b: np.column_stack([1.0 - np.exp(-b[1] * x), b[0] * x * np.exp(-b[1] * x)])


@pytest.mark.parametrize("start", [1, 2])
def test_misra1a_certified_values_analytic_jacobian(misra1a, start):
    x, y, s1, s2, cert, sd, rss = misra1a
    r = juggler.least_squares(misra_fun(x, y), s1 if start == 1 else s2, jac=misra_jac(x))
    assert r.success, r.status
    assert r.status == juggler.LmStatus.ok and r.success
    assert r.converged_by in (juggler.LmCriterion.gradient, juggler.LmCriterion.function, juggler.LmCriterion.step)
    assert lre(r.x, cert) >= 6.0
    assert lre(2.0 * r.cost, rss) >= 6.0
    assert r.covariance_status == juggler.CovarianceStatus.ok
    assert lre(np.sqrt(np.diag(r.covariance)), sd) >= 4.0
    assert r.fun.shape == (14,)
    np.testing.assert_allclose(r.fun, misra_fun(x, y)(r.x), rtol=0, atol=1e-12)
    assert r.iterations >= 1 and r.jacobian_evaluations >= 1


def test_misra1a_central_differences_agree_with_analytic(misra1a):
    x, y, s1, _, cert, sd, _ = misra1a
    a = juggler.least_squares(misra_fun(x, y), s1, jac=misra_jac(x))
    cov = juggler.CovarianceOptions()
    cov.rank_tolerance = 1e-6
    d = juggler.least_squares(misra_fun(x, y), s1, covariance=cov)
    assert d.success, d.status
    assert lre(d.x, cert) >= 6.0
    # b1 and b2 correlate strongly: the differences' 1e-10 Jacobian error moves x by ~1e-7
    np.testing.assert_allclose(d.x, a.x, rtol=1e-6)
    assert lre(np.sqrt(np.diag(d.covariance)), sd) >= 4.0
    assert d.residual_evaluations > a.residual_evaluations  # 2n per Jacobian


def test_linear_model_equals_numpy_lstsq():
    rng = np.random.default_rng(3)
    t = np.linspace(-1, 2, 40)
    A = np.column_stack([np.ones_like(t), t, t * t])
    y = A @ [0.5, -1.25, 2.0] + 0.01 * rng.standard_normal(t.size)
    r = juggler.least_squares(lambda p: A @ p - y, np.zeros(3), jac=lambda p: A)
    ref, res, *_ = np.linalg.lstsq(A, y, rcond=None)
    np.testing.assert_allclose(r.x, ref, rtol=0, atol=1e-12)
    assert r.cost == pytest.approx(0.5 * res[0], rel=1e-10)
    s2 = res[0] / (t.size - 3)
    np.testing.assert_allclose(r.covariance, s2 * np.linalg.inv(A.T @ A), rtol=1e-8)
    assert r.residual_variance == pytest.approx(s2, rel=1e-10)


def test_bounds_hold_the_parameter():
    # min (x - 2)^2 + (y + 1)^2 with x <= 1: x sits at its bound, y free
    r = juggler.least_squares(lambda p: np.array([p[0] - 2.0, p[1] + 1.0]), [0.0, 0.0],
                              bounds=([-np.inf, -np.inf], [1.0, np.inf]))
    assert r.status.usable
    np.testing.assert_allclose(r.x, [1.0, -1.0], atol=1e-9)


def test_huber_loss_resists_an_outlier():
    t = np.linspace(0, 1, 21)
    y = 3.0 * t + 1.0
    y[10] += 5.0  # one gross outlier
    fun = lambda p: p[0] * t + p[1] - y
    plain = juggler.least_squares(fun, [0.0, 0.0])
    robust = juggler.least_squares(fun, [0.0, 0.0], loss="huber", f_scale=0.01)
    assert abs(plain.x[1] - 1.0) > 0.1
    np.testing.assert_allclose(robust.x, [3.0, 1.0], atol=2e-3)


def test_residual_that_raises_is_reraised():
    calls = []

    def fun(p):
        calls.append(1)
        if len(calls) > 3:
            raise ZeroDivisionError("boom in the residual")
        return np.array([p[0] - 1.0, p[1]])

    with pytest.raises(ZeroDivisionError, match="boom in the residual"):
        juggler.least_squares(fun, [0.0, 0.0])


def test_wrong_shapes_raise_value_error():
    with pytest.raises(ValueError, match=r"fun returned shape \(3,\): expected a vector of shape \(2,\)"):
        n = []
        juggler.least_squares(lambda p: np.zeros(2 if not n.append(1) and len(n) == 1 else 3) + p[0] + 1, [0.0])
    with pytest.raises(ValueError, match=r"jac returned shape \(2, 2\): expected shape \(2, 1\)"):
        juggler.least_squares(lambda p: np.array([p[0], p[0] - 1]), [0.5], jac=lambda p: np.eye(2))
    with pytest.raises(ValueError, match=r"fun\(x0\) returned shape \(2, 2\)"):
        juggler.least_squares(lambda p: np.eye(2), [0.5])


def test_bad_input_raises_naming_the_field():
    f = lambda p: np.array([p[0] - 1.0])
    with pytest.raises(ValueError, match=r"x0\[1\] = nan: expected finite"):
        juggler.least_squares(f, [0.0, float("nan")])
    with pytest.raises(ValueError, match="loss = 'l2'"):
        juggler.least_squares(f, [0.0], loss="l2")
    o = juggler.LmOptions()
    o.max_iterations = 0
    with pytest.raises(ValueError, match="LmOptions.max_iterations = 0"):
        juggler.least_squares(f, [0.0], options=o)
    with pytest.raises(ValueError, match="bounds\\[0\\] \\(lower\\) has 2 entries: expected 1"):
        juggler.least_squares(f, [0.0], bounds=([0, 0], [1]))
    with pytest.raises(ValueError, match="LmOptions.loss.scale"):
        juggler.least_squares(f, [0.0], loss="huber", f_scale=-1.0)


def test_status_enums_from_the_tables():
    assert juggler.LmStatus.ok.value == 0 and juggler.LmStatus.ok.description == "converged"
    assert not hasattr(juggler.LmStatus, "converged_function")  # a criterion, not a status: LmCriterion
    assert juggler.LmStatus.invalid_input.value == -3
    assert juggler.LmStatus.stalled.is_degraded and juggler.LmStatus.non_finite.is_failure
    assert juggler.LmStatus.max_iterations.description == "iteration cap reached"
    assert juggler.ImpactStatus.work_limit.value == -13
    assert juggler.FlightStatus.step_size_underflow.description == "step size underflow"
    assert not hasattr(juggler.FlightStatus, "event")  # FlightResult.event_hit, with status ok


class _Counted:
    """A residual (and Jacobian) that counts its own calls: the independent count."""

    def __init__(self, fun, jac=None):
        self.fun, self.jac, self.nfev, self.njev = fun, jac, 0, 0

    def f(self, p):
        self.nfev += 1
        return self.fun(p)

    def j(self, p):
        self.njev += 1
        return self.jac(p)


def test_evaluation_counts_are_the_calls_python_saw(misra1a):
    x, y, start1, _, _, _, _ = misra1a
    model = lambda b: y - b[0] * (1 - np.exp(-b[1] * x))
    jac = lambda b: np.column_stack([-(1 - np.exp(-b[1] * x)), -b[0] * x * np.exp(-b[1] * x)])
    for use_jac in (False, True):
        c = _Counted(model, jac)
        r = juggler.least_squares(c.f, start1, jac=c.j if use_jac else None)
        assert r.status == juggler.LmStatus.ok
        assert r.residual_evaluations == c.nfev and c.nfev > 1
        if use_jac:
            assert r.jacobian_evaluations == c.njev and c.njev >= 1
        else:  # every Jacobian by central differences: 2 n calls of fun each, counted in nfev
            assert c.nfev >= 1 + 2 * len(start1) * r.jacobian_evaluations


def test_an_infeasible_start_is_refused_as_scipy_refuses_it():
    scipy_optimize = pytest.importorskip("scipy.optimize", reason="python3-scipy is installed by scripts/install-deps.sh")
    fun = lambda p: np.array([p[0] - 2.0, p[1] + 1.0])
    bounds = ([-np.inf, -np.inf], [1.0, np.inf])
    with pytest.raises(ValueError, match="infeasible"):
        scipy_optimize.least_squares(fun, [3.0, 0.0], bounds=bounds)
    with pytest.raises(ValueError, match="x0\\[0\\] = 3.0+ is outside its bounds .*: x0 is infeasible"):
        juggler.least_squares(fun, [3.0, 0.0], bounds=bounds)
    with pytest.raises(ValueError, match="lower <= upper"):
        juggler.least_squares(fun, [0.0, 0.0], bounds=([2.0, -np.inf], [1.0, np.inf]))
    # on the bound is feasible for both, and both find the same optimum
    ours = juggler.least_squares(fun, [1.0, 0.0], bounds=bounds)
    ref = scipy_optimize.least_squares(fun, [1.0, 0.0], bounds=bounds)
    np.testing.assert_allclose(ours.x, ref.x, atol=1e-8)
