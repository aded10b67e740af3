"""The ball bindings against closed-form oracles and the C++ validation messages."""
import math

import numpy as np
import pytest

import juggler as j


def test_params_coefficients_closed_form():
    b = j.BallParams()
    # docs/model.md section 1: k_d = rho C_D pi r^2 / (2 m), k_l = rho C_M pi r^3 / (2 m)
    assert b.kd() == pytest.approx(1.225 * 0.45 * math.pi * 0.02**2 / (2 * 2.7e-3), rel=1e-15)
    assert b.kl() == pytest.approx(1.225 * 1.0 * math.pi * 0.02**3 / (2 * 2.7e-3), rel=1e-15)
    assert b.inertia() == pytest.approx(2.0 / 3.0 * 2.7e-3 * 0.02**2, rel=1e-15)


def test_params_nan_raises_the_cpp_message():
    with pytest.raises(ValueError) as e:
        j.BallParams(mass=float("nan")).validate()
    assert str(e.value) == "juggler::ball::BallParams.mass = nan is invalid: expected a finite value > 0 (kg)"
    with pytest.raises(ValueError, match=r"BallParams\.radius = -1 is invalid"):
        j.make_flight_model(j.BallParams(radius=-1.0))


def test_drag_free_flight_is_the_parabola():
    p0, v0 = np.array([0.1, -0.2, 0.3]), np.array([1.0, 0.5, 3.0])
    r = j.integrate(j.drag_free_model(), j.BallState(p0, v0), 0.7)
    assert r.status == j.FlightStatus.ok and r.status.is_ok
    g = np.array([0.0, 0.0, -9.81])
    assert np.max(np.abs(r.state.p - (p0 + v0 * 0.7 + 0.5 * g * 0.7**2))) < 1e-12
    assert np.max(np.abs(r.state.v - (v0 + g * 0.7))) < 1e-12
    assert r.t == pytest.approx(0.7, abs=1e-15)


def test_drag_flight_backward_returns_to_start():
    m = j.make_flight_model(j.BallParams())
    x0 = j.BallState([0.0, 0.0, 0.0], [1.2, -0.3, 4.0], [0.0, 20.0, 5.0])
    fwd = j.integrate(m, x0, 0.6)
    back = j.integrate(m, fwd.state, -0.6, t0=fwd.t)
    assert fwd.status.is_ok and back.status.is_ok
    assert np.max(np.abs(back.state.p - x0.p)) < 1e-9
    assert np.max(np.abs(back.state.v - x0.v)) < 1e-9


def test_plane_event_hits_at_the_parabola_time():
    # drop from z = 1 onto z = 0 with radius 0.02: contact at sqrt(2 (1 - 0.02) / g)
    r = j.integrate(j.drag_free_model(), j.BallState([0, 0, 1.0], [0, 0, 0]), 2.0,
                    plane=([0, 0, 0], [0, 0, 1], 0.02))
    assert r.status == j.FlightStatus.ok and r.event_hit and r.event_index == 0  # an event is not a degradation
    assert r.t == pytest.approx(math.sqrt(2 * 0.98 / 9.81), abs=1e-11)


def test_sampled_flight_matches_the_parabola():
    v0 = np.array([0.0, 0.0, 2.0])
    r, t, x, dropped = j.integrate_sampled(j.drag_free_model(), j.BallState([0, 0, 0], v0), 0.4, sample_dt=0.1)
    assert dropped == 0 and r.status.is_ok
    assert np.allclose(t, [0.0, 0.1, 0.2, 0.3, 0.4], atol=1e-12)
    assert np.max(np.abs(x[:, 2] - (2.0 * t - 0.5 * 9.81 * t**2))) < 1e-10
    assert x.shape == (5, 9)


def test_bad_flight_input_is_a_status():
    m = j.drag_free_model()
    assert j.integrate(m, j.BallState([math.nan, 0, 0], [0, 0, 0]), 0.5).status == j.FlightStatus.invalid_state
    assert j.integrate(m, j.BallState([0, 0, 0], [0, 0, 0]), math.inf).status == j.FlightStatus.invalid_duration
    o = j.Dopri5Options()
    o.rtol = -1.0
    assert j.integrate(m, j.BallState([0, 0, 0], [0, 0, 0]), 0.5, options=o).status.is_failure
    with pytest.raises(ValueError, match=r"Dopri5Options\.rtol"):
        o.validate()
    assert j.FlightStatus.invalid_state.description == "invalid state: NaN or infinite component"


def test_a_plane_that_is_not_one_raises():
    """docs/bad_input.md: a NaN or zero normal used to be ignored and the flight reported ok."""
    m = j.drag_free_model()
    x = j.BallState([0, 0, 1.0], [0, 0, 0])
    for normal in ([math.nan, 0, 1], [0, 0, 0], [0, 0, 2], [math.inf, 0, 0]):
        with pytest.raises(ValueError, match="integrate plane normal: expected a finite unit vector"):
            j.integrate(m, x, 1.0, plane=([0, 0, 0], normal, 0.02))
    with pytest.raises(ValueError, match="integrate plane point"):
        j.integrate(m, x, 1.0, plane=([math.nan, 0, 0], [0, 0, 1], 0.02))
    with pytest.raises(ValueError, match="integrate plane ball radius"):
        j.integrate(m, x, 1.0, plane=([0, 0, 0], [0, 0, 1], -0.02))
    # A valid plane: the ball dropped from 1 m touches z = 0.02 (its radius) at sqrt(2 * 0.98 / g).
    r = j.integrate(m, x, 1.0, plane=([0, 0, 0], [0, 0, 1], 0.02))
    assert r.status == j.FlightStatus.ok and r.event_hit
    assert abs(r.t - math.sqrt(2 * 0.98 / 9.81)) < 1e-6


def test_elastic_racket_matrices_and_inverse():
    b = j.BallParams()
    r = j.elastic_racket(1.9e-3, 0.8, b)
    a = 1.9e-3 / 2.7e-3  # docs/model.md section 2: alpha = k_p / m
    assert np.allclose(r.Avv, np.diag([1 - a, 1 - a, -0.8]), atol=1e-15)
    assert r.Avw[0, 1] == pytest.approx(a * 0.02, rel=1e-15)
    R = j.paddle_rotation(0.3, -0.2)
    vm, wm, vp = np.array([0.5, -0.1, -3.0]), np.array([2.0, -5.0, 1.0]), np.array([-1.0, 0.2, 2.5])
    vc = r.paddle_velocity(R, vm, vp, wm)
    v_out, w_out = r.apply(R, vc, vm, wm)
    assert np.max(np.abs(v_out - vp)) < 1e-13  # the inverse reaches v+
    status, vc2, residual = r.paddle_velocity_checked(R, vm, vp, wm)
    assert status == j.ReboundStatus.ok and residual < 1e-13 and np.allclose(vc2, vc, atol=0)
    assert j.paddle_rotation(0.3, -0.2) @ np.array([0, 0, 1.0]) == pytest.approx(
        [math.sin(0.3) * math.cos(-0.2), -math.sin(-0.2), math.cos(0.3) * math.cos(-0.2)], abs=1e-15)


def test_mirror_rebound_reflects_and_is_least_squares():
    r = j.mirror_rebound(1.0)
    v, w = r.apply(np.eye(3), np.zeros(3), np.array([1.0, 2.0, -3.0]), np.array([0.0, 1.0, 0.0]))
    assert np.array_equal(v, [1.0, 2.0, 3.0]) and np.array_equal(w, [0.0, 1.0, 0.0])
    status, _, _ = r.paddle_velocity_checked(np.eye(3), np.array([0, 0, -1.0]), np.array([0, 0, 1.0]), np.zeros(3))
    assert status == j.ReboundStatus.least_squares and status.is_degraded
    nan3 = np.array([math.nan, 0, 0])
    assert r.paddle_velocity_checked(np.eye(3), nan3, nan3, nan3)[0] == j.ReboundStatus.invalid_input


def test_rebound_bad_numbers_raise_the_cpp_messages():
    with pytest.raises(ValueError, match="elastic_racket e"):
        j.elastic_racket(1.9e-3, 1.5)
    bad = np.eye(3)
    bad[0, 0] = math.inf
    with pytest.raises(ValueError) as e:
        j.ReboundModel.from_matrices(bad, np.zeros((3, 3)), np.zeros((3, 3)), np.eye(3))
    assert str(e.value) == "juggler::ball::ReboundModel.Avv has a non-finite entry: expected finite matrices"
