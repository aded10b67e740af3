"""The scenario bindings against the C++ run_scenario of the same build."""
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import juggler as j


def result_line_of(text, detail=False):
    """The RESULT line (detail=False) or the RESULT <name>_detail line of a program's output."""
    lines = [l for l in text.splitlines() if l.startswith("RESULT ") and (l.split()[1].endswith("_detail") == detail)]
    assert len(lines) == 1, text
    return lines[0]


def test_pr2_writes_its_replay_and_reports_the_identified_model(source_dir, run_scenario_exe, tmp_path):
    # PR2 (examples/scenarios/pr2_identify.yaml): the world's drag is 1.2 x the planner's and
    # its restitution 0.72. juggler.run_with_outputs writes what run_scenario writes, the
    # replay included, and reports the same two RESULT lines.
    path = str(source_dir / "examples/scenarios/pr2_identify.yaml")
    cpp = subprocess.run([run_scenario_exe, path, "--no-figures", "--out", str(tmp_path / "cpp")],
                         capture_output=True, text=True, timeout=300)
    assert cpp.returncode in (0, 1), cpp.stderr
    s = j.load_scenario(path)
    out = j.run_with_outputs(s, output_dir=str(tmp_path / "py" / s.name), figures=False, allow_outside_output=True)
    r = out.result
    assert j.result_line(s.name, r) == result_line_of(cpp.stdout)
    assert out.result_detail_line(s.name) == result_line_of(cpp.stdout, detail=True)
    for f in ["replay.html", "replay_data.js", "juggler-viewer.js", "pr2_identify_impacts.csv",
              "pr2_identify_summary.txt", "pr2_identify_joints.csv"]:
        assert (tmp_path / "py" / s.name / f).is_file(), (f, out.notes)
    assert out.replay_html.endswith("replay.html")
    # the figures: numpy's p95 of every error, the identified model within 3 sd of the truth
    assert r.p95_error == pytest.approx(float(np.percentile(r.errors, 95)), rel=1e-12)
    d = out.detail()
    assert d["identifying"]
    kd, e = d["identification"]["kd"], d["identification"]["e"]
    assert kd["identified"] and e["identified"]
    kd_true = 1.2 * j.BallParams().kd()
    assert abs(kd["value"] - kd_true) < 3 * kd["sd"], (kd, kd_true)
    assert abs(e["value"] - 0.72) < 3 * e["sd"], e
    assert d["timing"]["decisions"] == 40 and d["timing"]["fixed"] == 40


def test_infeasible_plans_name_the_joint_that_binds(source_dir):
    # Fixed case 3 on Baxter (docs/timing.md): the last plans beyond the limits. Every
    # infeasible plan names its joint, at (speed: the preview models CLIK's velocity bounds)
    # or beyond its limit, as the C++ detail line does.
    s = j.load_scenario(str(source_dir / "examples/scenarios/baxter_case3_fixed.yaml"))
    s.output_dir = ""  # no output folder: nothing written
    out = j.run_with_outputs(s)
    d = out.detail()
    assert out.dir == "" and out.notes == []
    line = j.result_line(s.name, out.result)
    infeasible = int(line.split("infeasible_plans=")[1].split()[0])
    assert len(d["binding"]) == d["timing"]["infeasible"] == infeasible >= 1, line
    for b in d["binding"]:
        assert b["joint_name"] in out.joint_names
        assert (b["ratio"] >= 1.0 - 1e-9) if b["limit"] in ("speed", "acceleration") else (b["ratio"] < 0.0), b


def test_module_entry_point_writes_the_outputs(source_dir, run_scenario_exe, tmp_path):
    case1 = str(source_dir / "examples/scenarios/case1.yaml")
    py = subprocess.run([sys.executable, "-m", "juggler.run", case1, "--no-figures", "--out", str(tmp_path / "o")],
                        capture_output=True, text=True, timeout=60, env=os.environ, cwd=tmp_path)
    assert py.returncode == 0, py.stderr
    assert (tmp_path / "o" / "case1" / "case1_impacts.csv").is_file()
    cpp = subprocess.run([run_scenario_exe, case1, "--no-figures", "--out", str(tmp_path / "c")],
                         capture_output=True, text=True, timeout=60)
    assert result_line_of(py.stdout, detail=True) == result_line_of(cpp.stdout, detail=True)


def test_case1_kinematic_result_line_equals_cpp(source_dir, run_scenario_exe, tmp_path):
    case1 = str(source_dir / "examples/scenarios/case1.yaml")
    cpp = subprocess.run([run_scenario_exe, case1, "--kinematic", "--no-figures", "--out", str(tmp_path / "cpp")],
                         capture_output=True, text=True, timeout=60)
    assert cpp.returncode == 0, cpp.stderr
    s = j.load_scenario(case1)
    s.mode = j.PaddleMode.kinematic
    s.output_dir = ""
    r = j.run(s)
    assert j.result_line(s.name, r) == result_line_of(cpp.stdout)
    assert r.result_line(s.name) == result_line_of(cpp.stdout)
    # the arrays: every impact, its error the distance of the actual to the expected point
    assert r.status == j.SimStatus.ok and r.impact_count == 10
    assert r.errors.shape == (10,) and np.array_equal(r.errors, r.impact_error)
    assert np.allclose(np.linalg.norm(r.impact_point - r.impact_expected, axis=1), r.errors, rtol=1e-12, atol=1e-15)
    assert r.max_error == pytest.approx(float(np.max(r.errors)), rel=1e-15)
    assert r.mean_error == pytest.approx(float(np.mean(r.errors)), rel=1e-12)
    assert list(r.impact_index) == list(range(1, 11))
    # the first impact is the solver's case-1 plan
    assert np.max(np.abs(r.impact_v_plus[0] - np.array([-1.550312, 0.123286, 2.549615]))) < 1e-5
    # the RESULT line's own figures are the arrays'
    line = j.result_line(s.name, r)
    assert re.search(r"impacts=10 ", line)
    assert float(re.search(r"max_error_mm=(\S+)", line).group(1)) == pytest.approx(1e3 * r.max_error, abs=5e-5)


def test_case1_robot_result_line_equals_cpp(source_dir, run_scenario_exe, tmp_path):
    # robot paddles (CLIK): nonzero errors, so the line's figures discriminate
    case1 = str(source_dir / "examples/scenarios/case1.yaml")
    cpp = subprocess.run([run_scenario_exe, case1, "--no-figures", "--out", str(tmp_path / "cpp")],
                         capture_output=True, text=True, timeout=60)
    assert cpp.returncode == 0, cpp.stderr
    s = j.load_scenario(case1)
    assert s.mode == j.PaddleMode.robot
    r = j.run(s)
    line = j.result_line(s.name, r)
    assert line == result_line_of(cpp.stdout)
    assert r.mode == j.PaddleMode.robot and r.impact_count == 10 and r.max_error > 1e-6
    assert float(re.search(r"max_error_mm=(\S+)", line).group(1)) == pytest.approx(1e3 * r.max_error, abs=5e-5)
    assert float(re.search(r"mean_error_mm=(\S+)", line).group(1)) == pytest.approx(1e3 * r.mean_error, abs=5e-5)


def test_module_entry_point_prints_the_cpp_result_line(source_dir, run_scenario_exe, tmp_path):
    case1 = str(source_dir / "examples/scenarios/case1.yaml")
    cpp = subprocess.run([run_scenario_exe, case1, "--no-figures", "--out", str(tmp_path / "c")],
                         capture_output=True, text=True, timeout=60)
    py = subprocess.run([sys.executable, "-m", "juggler.run", case1], capture_output=True, text=True, timeout=60,
                        env=os.environ, cwd=tmp_path)
    assert py.returncode == cpp.returncode == 0, py.stderr
    assert result_line_of(py.stdout) == result_line_of(cpp.stdout)


def cpp_setup_error(exe, path):
    cpp = subprocess.run([exe, str(path), "--kinematic", "--no-figures"], capture_output=True, text=True, timeout=60)
    assert cpp.returncode == 2
    prefix = "run_scenario: "
    assert cpp.stderr.startswith(prefix)
    return cpp.stderr[len(prefix):].rstrip("\n")


def test_bad_scenarios_raise_the_cpp_messages(run_scenario_exe, tmp_path):
    unknown = tmp_path / "unknown_key.yaml"
    unknown.write_text("name: t\nball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\n"
                       "schedule: {intervals: [0.3, 0.5], rule: previous_impact, first_target: [0, 0, 0]}\n"
                       "paddles: kinematic\nbogus_key: 1\n")
    with pytest.raises(RuntimeError) as e:
        j.load_scenario(str(unknown))
    assert str(e.value) == cpp_setup_error(run_scenario_exe, unknown)
    assert "bogus_key" in str(e.value)

    nan_ball = tmp_path / "nan_ball.yaml"
    nan_ball.write_text("name: t\nball: {position: [.nan, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\n"
                        "schedule: {intervals: [0.3, 0.5], rule: previous_impact, first_target: [0, 0, 0]}\n"
                        "paddles: kinematic\nplanner: {ball: {mass: -1}}\n")
    with pytest.raises(ValueError) as e:
        j.load_scenario(str(nan_ball))
    assert str(e.value) == cpp_setup_error(run_scenario_exe, nan_ball)

    with pytest.raises(RuntimeError) as e:
        j.load_scenario(str(tmp_path / "missing.yaml"))
    assert "missing.yaml" in str(e.value)


def test_nan_initial_state_raises_the_cpp_message():
    s = j.parse_scenario("name: t\nball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\n"
                         "schedule: {intervals: [0.3, 0.5], rule: previous_impact, first_target: [0, 0, 0]}\n"
                         "paddles: kinematic\n")
    r = j.run(s)
    assert r.status == j.SimStatus.ok and r.impact_count == 2 and r.max_error < 1e-6
    s.initial = j.BallState([math.nan, 0, 0.4], [1.65, -0.2, 0.05])
    with pytest.raises(ValueError) as e:
        j.run(s)
    assert "the initial position, velocity and spin must be finite" in str(e.value)
    with pytest.raises(ValueError) as e2:
        s.validate()
    assert str(e2.value) == str(e.value)
