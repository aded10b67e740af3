"""Scenarios built in Python (juggler.scenario_from_dict): the same scenario as the YAML
file gives the same RESULT line; paddles attached to URDF links from Python give the run
of the URDF's own paddle frames; the progress bar changes nothing in the run; the
per-impact table equals the SimResult arrays; bad dicts raise the parser's messages."""
import copy

import numpy as np
import pytest

import juggler as j

CASE1 = {
    "name": "case1",
    "ball": {"position": [0.25, 0.0, 0.4], "velocity": [1.65, -0.2, 0.05], "spin": [0, 0, 0]},
    "schedule": {"intervals": [0.3] + [0.5] * 9, "rule": "previous_impact", "first_target": [0.0, 0.0, 0.0],
                 "timing": "consistent"},
    "rest": {"right": {"position": [0.0, 0.0, -0.1], "rpy": [0, 0, 0]},
             "left": {"position": np.array([0.7, 0.0, -0.1]), "rpy": [0, 0, 0]}},
    "paddles": "robot",
    "robot": {
        "urdf": "../robot/semi_humanoid.urdf",
        "paddles": {"right": {"frame": "right_paddle"}, "left": {"frame": "left_paddle"}},
        "gaze": {"frame": "gaze_frame", "axis": [1, 0, 0]},
        "locked_joints": ["base_x", "base_y", "base_yaw"],
        "initial_guess": {"r_shoulder_pitch": -0.1, "r_shoulder_roll": -0.3, "r_shoulder_yaw": 0.3, "r_elbow": -1.45,
                          "l_shoulder_pitch": -0.1, "l_shoulder_roll": 0.3, "l_shoulder_yaw": -0.3, "l_elbow": -1.45,
                          "neck_tilt": 0.5},
        "paddle_radius": 0.15,
        "interpolation": "cubic",
    },
    "sensor": {"position_sigma": 0.0, "velocity_sigma": 0.0, "latency": 0.0, "seed": 1},
    "output": "",
}


@pytest.fixture
def scenarios_dir(source_dir):
    return source_dir / "examples" / "scenarios"


@pytest.fixture(scope="module")
def yaml_line():
    from conftest import SOURCE_DIR
    s = j.load_scenario(str(SOURCE_DIR / "examples" / "scenarios" / "case1.yaml"))
    return j.result_line(s.name, j.run(s, progress=False))


def test_dict_equals_yaml(scenarios_dir, yaml_line):
    s = j.Scenario.from_dict(CASE1, base_dir=scenarios_dir)
    r = j.run(s, progress=False)
    assert r.status == j.SimStatus.ok and r.impact_count == 10
    assert j.result_line(s.name, r) == yaml_line
    assert s.scheduled_impacts == 10


def test_paddles_attached_from_python_equal_the_urdf_frames(scenarios_dir, yaml_line):
    d = copy.deepcopy(CASE1)
    # the URDF's own r_hand_to_paddle / l_hand_to_paddle joints, as attachments
    d["robot"]["paddles"] = {
        "right": j.paddle_mount("r_hand_link", (0.03, 0, -0.1), (1.570796327, 0, 1.570796327), frame="py_right"),
        "left": j.paddle_mount("l_hand_link", (0.03, 0, -0.1), (1.570796327, 0, 1.570796327)),
    }
    assert d["robot"]["paddles"]["left"]["frame"] == "l_hand_link_paddle"
    r = j.run(j.scenario_from_dict(d, scenarios_dir), progress=False)
    assert j.result_line("case1", r) == yaml_line


def test_progress_bar_changes_nothing(scenarios_dir, yaml_line, capsys):
    s = j.Scenario.from_dict(CASE1, base_dir=scenarios_dir)
    r = j.run(s, progress=True)
    assert j.result_line(s.name, r) == yaml_line
    err = capsys.readouterr().err
    assert "impact" in err  # tqdm drew on stderr
    # not interactive under pytest: no bar by default
    j.run(s)
    assert capsys.readouterr().err == ""


def test_impact_table_equals_the_arrays(scenarios_dir):
    d = copy.deepcopy(CASE1)
    d["paddles"] = "kinematic"
    r = j.run(j.scenario_from_dict(d, scenarios_dir), progress=False)
    t = r.impact_table()
    assert t.shape == (10,) and t.dtype.names[:3] == ("index", "paddle", "time")
    np.testing.assert_array_equal(t["error"], r.errors)
    np.testing.assert_array_equal(t["point"], r.impact_point)
    np.testing.assert_array_equal(t["index"], np.arange(1, 11))
    np.testing.assert_array_equal(j.impact_table(r)["v_plus"], r.impact_v_plus)


def test_bad_dicts_raise_the_parser_messages(scenarios_dir):
    d = copy.deepcopy(CASE1)
    d["ball"]["colour"] = "white"
    with pytest.raises(RuntimeError, match="<dict>.*colour"):
        j.scenario_from_dict(d, scenarios_dir)
    d = copy.deepcopy(CASE1)
    d["ball"]["position"] = [float("nan"), 0, 0]
    with pytest.raises(ValueError, match="NaN and infinity are not scenario values"):
        j.scenario_from_dict(d, scenarios_dir)
    d = copy.deepcopy(CASE1)
    d["robot"]["paddles"]["right"] = j.paddle_mount("no_such_link")
    with pytest.raises((ValueError, RuntimeError), match="no_such_link"):
        j.run(j.scenario_from_dict(d, scenarios_dir), progress=False)
    with pytest.raises(TypeError, match="expected a dict"):
        j.scenario_from_dict("name: x")
