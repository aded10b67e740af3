"""The SE(3) minimum-acceleration planner and CLIK from Python (docs/python.md).

Oracles: the segment's boundary conditions (sample(0) is the start, sample(T) the goal:
pose and twist), the cubic Hermite translation's closed form at T/2 and its rest-to-rest
cost 12 |dp|^2 / T^3, the closed-form rotation's rest-to-rest cost 12 theta^2 / T^3, the
general (boundary value) rotation against the same boundary conditions; CLIK: one step
shrinks a small position error by (1 - K dt) and repeated steps reach a reachable pose
(the forward kinematics of another configuration) on the semi-humanoid to 1e-9 m.
"""
import numpy as np
import pytest

import juggler


def rot(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def check_state(sample, state, tol):
    np.testing.assert_allclose(sample.position, state.position, atol=tol)
    np.testing.assert_allclose(sample.rotation, state.rotation, atol=tol)
    np.testing.assert_allclose(sample.linear_velocity, state.linear_velocity, atol=tol)
    np.testing.assert_allclose(sample.angular_velocity, state.angular_velocity, atol=tol)


def test_rest_to_rest_closed_form():
    a = juggler.MotionState([0.1, -0.2, 0.3], rot([0, 0, 1], 0.2))
    b = juggler.MotionState([0.4, 0.1, 0.0], rot([0, 0, 1], 0.2) @ rot([1, 2, 3], 0.7))
    T = 0.4
    seg = juggler.MinAccelSegment()
    r = seg.plan(a, b, T)
    assert r.status == juggler.PlanStatus.ok and r.kind == juggler.SegmentKind.closed_form
    st, s0 = seg.sample(0.0)
    assert st == juggler.PlanStatus.ok
    check_state(s0, a, 1e-12)
    st, s1 = seg.sample(T)
    check_state(s1, b, 1e-12)
    _, mid = seg.sample(T / 2)
    np.testing.assert_allclose(mid.position, (a.position + b.position) / 2, atol=1e-14)
    dp = b.position - a.position
    assert seg.translation_cost == pytest.approx(12 * dp @ dp / T**3, rel=1e-12)
    assert seg.rotation_cost == pytest.approx(12 * 0.7**2 / T**3, rel=1e-9)
    st, clamped = seg.sample(T + 1.0)
    assert st == juggler.PlanStatus.time_clamped
    check_state(clamped, b, 1e-12)


def test_general_segment_meets_its_boundary_twists():
    a = juggler.MotionState([0, 0, 0], np.eye(3), [1.0, 0.0, 0.5], [0.5, -1.0, 2.0])
    b = juggler.MotionState([0.3, 0.2, 0.1], rot([1, 0, 0], 0.5), [0.0, 1.0, 0.0], [-1.0, 0.3, 0.2])
    T = 0.5
    seg = juggler.MinAccelSegment()
    r = seg.plan(a, b, T)
    assert r.status.usable and r.kind == juggler.SegmentKind.general and r.residual < 1e-9
    _, s0 = seg.sample(0.0)
    check_state(s0, a, 1e-9)
    _, s1 = seg.sample(T)
    check_state(s1, b, 1e-9)
    # translation: cubic Hermite, p(T/2) = (pa + pb)/2 + T/8 (va - vb)
    _, mid = seg.sample(T / 2)
    np.testing.assert_allclose(mid.position, (a.position + b.position) / 2 + T / 8 * (a.linear_velocity - b.linear_velocity),
                               atol=1e-14)
    # sample_many gives the same numbers as sample, rotations orthonormal throughout
    t = np.linspace(0, T, 11)
    d = seg.sample_many(t)
    assert d["position"].shape == (11, 3) and d["rotation"].shape == (11, 3, 3)
    assert np.all(d["status"] == juggler.PlanStatus.ok.value)
    for i in (0, 4, 10):
        _, s = seg.sample(t[i])
        np.testing.assert_array_equal(d["position"][i], s.position)
        np.testing.assert_array_equal(d["angular_velocity"][i], s.angular_velocity)
    for R in d["rotation"]:
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)


def test_trajectory_is_continuous_and_hits_each_goal():
    rest = juggler.MotionState([0, 0, -0.1])
    hit = juggler.MotionState([0.1, 0.05, 0.0], rot([0, 1, 0], 0.3), [0.2, 0.0, 1.5], [0.0, 0.5, 0.0])
    tr = juggler.PaddleTrajectory()
    assert tr.reset(1.0, rest) == juggler.PlanStatus.ok
    assert tr.append(hit, 0.3).status.usable
    assert tr.append(rest, 0.5).status.usable
    assert len(tr) == 2 and tr.end_time == pytest.approx(1.8)
    _, s = tr.sample(1.0)
    check_state(s, rest, 1e-12)
    _, s = tr.sample(1.3)
    check_state(s, hit, 1e-9)
    _, s = tr.sample(1.8)
    check_state(s, rest, 1e-9)
    st, _ = tr.sample(0.0)
    assert st == juggler.PlanStatus.time_clamped


def test_planner_bad_input_gives_statuses_or_value_error():
    seg = juggler.MinAccelSegment()
    a = juggler.MotionState()
    assert seg.plan(a, a, 0.0).status == juggler.PlanStatus.invalid_duration
    assert seg.plan(juggler.MotionState([np.nan, 0, 0]), a, 0.3).status == juggler.PlanStatus.non_finite_input
    assert seg.plan(juggler.MotionState(rotation=2 * np.eye(3)), a, 0.3).status == juggler.PlanStatus.not_rotation
    st, _ = juggler.MinAccelSegment().sample(0.1)
    assert st == juggler.PlanStatus.not_planned
    o = juggler.SegmentOptions()
    o.orthonormal_tolerance = 1.0
    with pytest.raises(ValueError, match="SegmentOptions.orthonormal_tolerance"):
        seg.plan(a, a, 0.3, o)


@pytest.fixture(scope="module")
def semi_humanoid(request):
    from conftest import SOURCE_DIR
    return juggler.Robot.from_urdf_file(str(SOURCE_DIR / "examples" / "robot" / "semi_humanoid.urdf"))


def clik_for(robot):
    o = juggler.ClikOptions()
    o.locked_joints = ["base_x", "base_y", "base_yaw"]
    return juggler.Clik(robot, ["right_paddle", "left_paddle"], options=o)


def targets_at(robot, q):
    out = []
    for f in ("right_paddle", "left_paddle"):
        T = robot.forward_kinematics(q, f)
        out.append(juggler.PoseTarget(T[:3, 3], T[:3, :3]))
    return out


def test_clik_converges_to_a_reachable_pose(semi_humanoid):
    robot = semi_humanoid
    q0 = robot.neutral_configuration()
    rng = np.random.default_rng(5)
    q1 = q0.copy()
    movable = [i for i, n in enumerate(robot.joint_names) if not n.startswith("base_")]
    q1[movable] += rng.uniform(-0.15, 0.15, len(movable))
    q1 = np.clip(q1, robot.lower_limits, robot.upper_limits)
    targets = targets_at(robot, q1)
    q, r = clik_for(robot).solve(q0, targets, max_steps=5000, position_tol=1e-10, orientation_tol=1e-10)
    assert r.status.usable, r.status
    for t, f in zip(targets, ("right_paddle", "left_paddle")):
        T = robot.forward_kinematics(q, f)
        assert np.linalg.norm(T[:3, 3] - t.position) < 1e-9
        np.testing.assert_allclose(T[:3, :3], t.rotation, atol=1e-9)
    assert np.all(q >= robot.lower_limits - 1e-12) and np.all(q <= robot.upper_limits + 1e-12)


def test_clik_step_shrinks_the_error_by_one_minus_k_dt(semi_humanoid):
    robot = semi_humanoid
    c = clik_for(robot)
    q0 = robot.neutral_configuration()
    targets = targets_at(robot, q0)
    targets[0].position = targets[0].position + np.array([1e-4, -5e-5, 2e-5])
    q, r0 = c.step(q0, targets)
    assert r0.status.usable
    _, r1 = c.step(q, targets)
    o = juggler.ClikOptions()
    assert r1.max_position_error / r0.max_position_error == pytest.approx(1 - o.gain_position * o.dt, abs=0.01)
    # locked base joints do not move
    locked = [i for i, n in enumerate(robot.joint_names) if n in ("base_x", "base_y", "base_yaw")]
    np.testing.assert_array_equal(q[locked], q0[locked])


def test_clik_bad_input(semi_humanoid):
    robot = semi_humanoid
    with pytest.raises(ValueError, match="no_such_frame"):
        juggler.Clik(robot, ["no_such_frame"])
    c = clik_for(robot)
    q0 = robot.neutral_configuration()
    q, r = c.step(np.full(robot.nq, np.nan), targets_at(robot, q0))
    assert r.status == juggler.ClikStatus.invalid_input
    with pytest.raises(ValueError, match="targets has 1 entries: expected one per end effector"):
        c.step(q0, targets_at(robot, q0)[:1])
    o = juggler.ClikOptions()
    o.dt = -1.0
    with pytest.raises(ValueError, match=r"ClikOptions::dt = -1.000000: expected a step in \(0, 0.1\] s"):
        juggler.Clik(robot, ["right_paddle"], options=o)


def test_with_frame_attaches_a_paddle_to_a_link(semi_humanoid):
    robot = semi_humanoid
    T = np.eye(4)
    T[:3, :3] = rot([1, 0, 0], np.pi)
    T[:3, 3] = [0, 0, 0.05]
    r2 = robot.with_frame("my_paddle", "r_hand_link", T)
    q = robot.neutral_configuration()
    np.testing.assert_allclose(r2.forward_kinematics(q, "my_paddle"), robot.forward_kinematics(q, "r_hand_link") @ T,
                               atol=1e-14)
    with pytest.raises(ValueError, match="no_link"):
        robot.with_frame("p", "no_link", T)
    with pytest.raises(ValueError, match="link_T_frame"):
        robot.with_frame("p", "r_hand_link", 2 * np.eye(4))
