"""The robot bindings: forward kinematics of the shared Panda URDF against its published
Denavit-Hartenberg parameters, and the Jacobian against central differences."""
import math
import os
import pathlib
import time

import numpy as np
import pytest

import juggler as j

PANDA = pathlib.Path(__file__).resolve().parents[2] / "examples" / "robot" / "panda.urdf"

# Franka Emika's Panda, modified (Craig) DH: (a, d, alpha) per joint, then the flange.
PANDA_DH = [(0, 0.333, 0), (0, 0, -math.pi / 2), (0, 0.316, math.pi / 2), (0.0825, 0, math.pi / 2),
            (-0.0825, 0.384, -math.pi / 2), (0, 0, math.pi / 2), (0.088, 0, math.pi / 2)]


def craig(a, d, alpha, theta):
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array([[ct, -st, 0, a], [st * ca, ct * ca, -sa, -d * sa], [st * sa, ct * sa, ca, d * ca], [0, 0, 0, 1]])


def panda_flange(q7):
    T = np.eye(4)
    for (a, d, alpha), th in zip(PANDA_DH, q7):
        T = T @ craig(a, d, alpha, th)
    return T @ craig(0, 0.107, 0, 0)


@pytest.fixture(scope="module")
def panda():
    return j.Robot.from_urdf_file(str(PANDA))


def test_panda_fk_matches_dh(panda):
    assert panda.root_name == "panda_link0"
    arm = [panda.joint_names.index(f"panda_joint{i}") for i in range(1, 8)]
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = panda.neutral_configuration()
        q7 = rng.uniform(panda.lower_limits[arm], panda.upper_limits[arm])
        q[arm] = q7
        T = panda.forward_kinematics(q, "panda_link8")
        assert np.max(np.abs(T - panda_flange(q7))) < 1e-12


def test_panda_jacobian_matches_central_differences(panda):
    arm = [panda.joint_names.index(f"panda_joint{i}") for i in range(1, 8)]
    q0 = panda.neutral_configuration()
    q0[arm] += np.array([0.3, -0.4, 0.2, -0.5, 0.1, 0.6, -0.2])
    point = np.array([0.0, 0.0, 0.1])  # the tool point, 0.1 m along the flange's z
    J = panda.jacobian(q0, "panda_link8", point)
    assert J.shape == (6, panda.nq)
    h = 1e-6
    for k in range(panda.nq):
        dq = np.zeros(panda.nq)
        dq[k] = h
        Tp, Tm = panda.forward_kinematics(q0 + dq, "panda_link8"), panda.forward_kinematics(q0 - dq, "panda_link8")
        dp = ((Tp[:3, :3] @ point + Tp[:3, 3]) - (Tm[:3, :3] @ point + Tm[:3, 3])) / (2 * h)
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ panda.forward_kinematics(q0, "panda_link8")[:3, :3].T
        w = np.array([W[2, 1], W[0, 2], W[1, 0]])
        assert np.max(np.abs(J[:3, k] - dp)) < 1e-8
        assert np.max(np.abs(J[3:, k] - w)) < 1e-8


def test_robot_bad_input_raises_the_cpp_messages(panda):
    with pytest.raises(ValueError) as e:
        panda.forward_kinematics(np.zeros(3), "panda_link8")
    assert str(e.value).startswith(f"Robot q has 3 entries: expected nq = {panda.nq}")
    q = panda.neutral_configuration()
    q[2] = math.nan
    with pytest.raises(ValueError, match=r"Robot q\[2\] = nan: expected finite joint positions"):
        panda.forward_kinematics(q, "panda_link8")
    with pytest.raises(ValueError) as e:
        panda.forward_kinematics(panda.neutral_configuration(), "nope")
    assert str(e.value) == "RobotModel: no frame (link) named 'nope'"
    with pytest.raises(RuntimeError) as e:
        j.Robot.from_urdf_string("<robot name='r'><link name='a'/>")
    assert str(e.value).startswith("URDF: ")


def test_robot_objects_cannot_be_poisoned(panda):
    """docs/bad_input.md: a failed call leaves the object as it was; every float argument,
    rotation and count is validated."""
    clik = j.Clik(panda, ["panda_link8"])
    q = panda.neutral_configuration()
    T = panda.forward_kinematics(q, "panda_link8")
    target = j.PoseTarget(T[:3, 3], T[:3, :3])
    # A wrong-size q: invalid_input, q_next = q; the next call is as if it never happened.
    q_bad, r_bad = clik.step(np.zeros(3), [target])
    assert r_bad.status == j.ClikStatus.invalid_input and q_bad.shape == (3,)
    q_next, r = clik.step(q, [target])
    assert r.status == j.ClikStatus.ok and q_next.shape == (panda.nq,)
    assert np.max(np.abs(q_next - q)) < 1e-12  # at the target already: no motion
    # solve: bounded steps, tolerances that compare.
    with pytest.raises(ValueError, match=r"Clik.solve max_steps = 2000000: expected \[1, 25000\]"):
        clik.solve(q, [target], max_steps=2000000)
    for tol in (math.nan, -1.0):
        with pytest.raises(ValueError, match="position_tol"):
            clik.solve(q, [target], max_steps=10, position_tol=tol)
        with pytest.raises(ValueError, match="orientation_tol"):
            clik.solve(q, [target], max_steps=10, orientation_tol=tol)
    with pytest.raises(ValueError, match="Clik gaze"):
        clik.step(q, [target], gaze=[math.nan, 0, 0])
    # Still usable: a solve towards a moved target converges.
    moved = j.PoseTarget(T[:3, 3] + np.array([0.02, 0, 0]), T[:3, :3])
    q_sol, r = clik.solve(q, [moved], max_steps=5000, position_tol=1e-9, orientation_tol=1e-9)
    assert r.max_position_error < 1e-9
    assert np.max(np.abs(panda.forward_kinematics(q_sol, "panda_link8")[:3, 3] - moved.position)) < 2e-9
    # Rotations: 2R, -R (det -1), 0 and NaN are not rotations; a rotation about z is.
    R = T[:3, :3]
    for bad in (2 * R, -R, np.zeros((3, 3)), np.full((3, 3), math.nan)):
        with pytest.raises(ValueError, match="PoseTarget rotation: expected a rotation matrix"):
            j.PoseTarget([0, 0, 0], bad)
    c, s = math.cos(0.3), math.sin(0.3)
    assert np.allclose(j.PoseTarget([0, 0, 0], np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])).rotation[0, 1], -s)
    with pytest.raises(ValueError, match="PoseTarget position"):
        j.PoseTarget([math.nan, 0, 0])
    # A Jacobian at a NaN point raises instead of returning NaN.
    with pytest.raises(ValueError, match="Robot.jacobian point: expected 3 finite numbers"):
        panda.jacobian(q, "panda_link8", [math.nan, 0, 0])


def test_urdf_files_that_are_not_files_are_refused_fast(tmp_path):
    """A FIFO, /dev/zero and a folder given as the URDF: refused after open + fstat (a FIFO
    used to block forever, /dev/zero to read until memory ran out)."""
    fifo = tmp_path / "robot.urdf"
    os.mkfifo(fifo)
    t0 = time.monotonic()
    with pytest.raises(RuntimeError, match="is a FIFO"):
        j.Robot.from_urdf_file(str(fifo))
    with pytest.raises(RuntimeError, match="is a character device"):
        j.Robot.from_urdf_file("/dev/zero")
    with pytest.raises(RuntimeError, match="is a folder"):
        j.Robot.from_urdf_file(str(tmp_path))
    assert time.monotonic() - t0 < 1.0
    # A file that is not XML is not quoted (an /etc/shadow-like file was echoed).
    shadow = tmp_path / "shadow"
    shadow.write_text("root:$6$s3cr3t$h4sh:19000:0:99999:7:::\n")
    with pytest.raises(RuntimeError) as e:
        j.Robot.from_urdf_file(str(shadow))
    assert "not XML" in str(e.value) and "s3cr3t" not in str(e.value) and "root:" not in str(e.value)


def test_least_squares_iterations_are_capped():
    o = j.LmOptions()
    o.max_iterations = 1000000000
    with pytest.raises(ValueError, match="LmOptions.max_iterations = 1000000000: expected at most 100000"):
        j.least_squares(lambda x: x - 1.0, [0.0], options=o)
    o.max_iterations = 100000
    assert abs(j.least_squares(lambda x: x - 1.0, [0.0], options=o).x[0] - 1.0) < 1e-12


def test_public_files_with_unphysical_inertias_or_zero_limits_load_only_when_asked():
    romeo = str(PANDA.parent / "romeo.urdf")
    with pytest.raises(RuntimeError, match="a zero limit is refused|triangle inequality"):
        j.Robot.from_urdf_file(romeo)
    r = j.Robot.from_urdf_file(romeo, strict=False)
    assert r.nq > 30 and np.all(r.velocity_limits > 0)
    with pytest.raises(RuntimeError, match="link 'sensor_mount_link': <inertia> violates the triangle inequality"):
        j.Robot.from_urdf_file(str(PANDA.parent / "pr2.urdf"))
    assert j.Robot.from_urdf_file(str(PANDA.parent / "pr2.urdf"), strict=False).root_name == "base_footprint"
