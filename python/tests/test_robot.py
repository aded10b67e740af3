"""The robot bindings: forward kinematics of the shared Panda URDF against its published
Denavit-Hartenberg parameters, and the Jacobian against central differences."""
import math
import os
import pathlib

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
