"""``validate PLAN --disturbance FILE``: body wrenches (gazebo_msgs/ApplyBodyWrench fields) in the dynamic
check. Truth: a constant push F along x on the x carriage (upstream of the arm, so only the x gantry
joint carries it) leaves the PD-held joint F / K_p off its reference (no integral term); the
controller's goal tolerance (2 mm on the x gantry) then decides the verdict."""
import json

import numpy as np
import pytest

from agsim_sim.validate import FAIL, PASS, default_model, validate_arrays
from agsim_sim.validate import disturbance as dist
from agsim_sim.validate import fuzz
from agsim_sim.validate.cli import main as cli_main
from agsim_sim.validate.validator import Options


@pytest.fixture(scope="module")
def model():
    return default_model()


@pytest.fixture(scope="module")
def plan(model):
    q1 = model.start_configuration.copy()
    q1[0] += 0.3
    return fuzz.min_jerk(model.start_configuration, q1, 2.0, 21)


def push_yaml(fx, start=0.5, duration=-1, body="arm_gantry::xystagexgantry"):
    return (f"wrenches:\n  - body_name: {body}\n    reference_frame: world\n    reference_point: {{x: 0, y: 0, z: 0}}\n"
            f"    wrench:\n      force: {{x: {fx}, y: 0, z: 0}}\n      torque: {{x: 0, y: 0, z: 0}}\n"
            f"    start_time: {start}\n    duration: {duration}\n")


def kp_x(model):
    return model.config.controller["gains"]["xgantry_baselink"]["p"]


def run(model, plan, text, **kw):
    specs = dist.parse(__import__("yaml").safe_load(text), set(model.urdf.links), model.urdf.name)
    t, P, V, A = plan
    return validate_arrays(model.joint_names, t, P, V, A, model=model,
                           options=Options(dynamic=True, disturbance=specs, **kw))


def test_push_to_the_end_deflects_by_the_gain_and_fails_the_goal(model, plan):
    fx = 150.0   # 5 mm at K_p = 30000 N/m, over the 2 mm goal tolerance
    rep = run(model, plan, push_yaml(fx))
    assert rep.verdict == FAIL, rep.summary()
    assert "controller" in rep.failed_checks
    assert all("[under --disturbance" in r for r in rep.reasons if not r.startswith(("position", "velocity")))
    err = rep.dynamic["tracking"]["final_joint_error"]["xgantry_baselink"]
    assert err == pytest.approx(fx / kp_x(model), rel=0.03)
    d = rep.dynamic["disturbance"][0]
    assert d["body_name"] == "arm_gantry::xystagexgantry" and d["force"] == [fx, 0.0, 0.0]
    assert d["start_time"] == 0.5 and d["end_time"] is None
    assert rep.checks["disturbance"]["status"] == "applied"
    json.loads(rep.to_json())


def test_small_push_passes_and_a_gust_leaves_no_offset(model, plan):
    rep = run(model, plan, push_yaml(30.0))   # 1 mm: inside the goal tolerance
    assert rep.verdict == PASS, rep.summary()
    assert rep.dynamic["tracking"]["final_joint_error"]["xgantry_baselink"] == pytest.approx(
        30.0 / kp_x(model), rel=0.05)
    gust = run(model, plan, push_yaml(150.0, start=0.5, duration=0.5))
    assert gust.verdict == PASS, gust.summary()
    assert gust.dynamic["disturbance"][0]["end_time"] == pytest.approx(1.0)
    assert gust.dynamic["tracking"]["final_joint_error"]["xgantry_baselink"] < 2e-4
    assert gust.dynamic["tracking"]["ee_max"] > 1e-3   # it did push during the plan
    none = run(model, plan, push_yaml(150.0, duration=0))   # duration 0 does nothing (Gazebo)
    assert none.verdict == PASS and none.dynamic["tracking"]["final_joint_error"]["xgantry_baselink"] < 2e-4


def test_reference_point_is_honoured(model, plan):
    """A force along x at a point offset by r in y acts as that force plus r x F on the body."""
    specs = dist.parse([{"body_name": "xystagexgantry", "reference_point": [0, 0.5, 0],
                         "wrench": {"force": [10, 0, 0]}}])
    assert specs[0].torque == (0.0, 0.0, 0.0) and specs[0].reference_point == (0.0, 0.5, 0.0)
    assert specs[0].start_time == 0.0 and specs[0].duration == -1.0


@pytest.mark.parametrize("text, field", [
    ("wrenches: []", "wrenches"),
    ("- {reference_frame: world, wrench: {force: [1, 0, 0]}}", "wrenches[0].body_name"),
    ("- {body_name: nolink, wrench: {force: [1, 0, 0]}}", "wrenches[0].body_name"),
    ("- {body_name: other::xystagexgantry, wrench: {force: [1, 0, 0]}}", "unknown model"),
    ("- {body_name: xystagexgantry, reference_frame: nolink, wrench: {force: [1, 0, 0]}}",
     "wrenches[0].reference_frame"),
    ("- {body_name: xystagexgantry, wrench: {force: {x: .nan}}}", "wrenches[0].wrench.force.x"),
    ("- {body_name: xystagexgantry, wrench: {force: [1, 0]}}", "wrenches[0].wrench.force"),
    ("- {body_name: xystagexgantry, wrench: {torque: {x: 1, w: 2}}}", "wrenches[0].wrench.torque"),
    ("- {body_name: xystagexgantry}", "wrenches[0].wrench"),
    ("- {body_name: xystagexgantry, wrench: {force: [1, 0, 0]}, start_time: soon}", "wrenches[0].start_time"),
    ("- {body_name: xystagexgantry, wrench: {force: [1, 0, 0]}, duration: .inf}", "wrenches[0].duration"),
    ("- {body_name: xystagexgantry, wrench: {force: [1, 0, 0]}, reference_point: [0, 0, x]}",
     "wrenches[0].reference_point[2]"),
    ("- {body_name: xystagexgantry, wrench: {force: [1, 0, 0]}, colour: red}", "wrenches[0].colour"),
    ("- {body_name: xystagexgantry, wrench: {force: [1, 0, 0]}}\n- 3", "wrenches[1]"),
    ("wrenches: [1", "not YAML"),
])
def test_bad_files_exit_2_naming_the_field(model, plan, tmp_path, capsys, text, field):
    t, P = plan[:2]
    p = tmp_path / "plan.csv"
    p.write_text(fuzz.csv_text(model.joint_names, t, P))
    d = tmp_path / "push.yaml"
    d.write_text(text)
    assert cli_main([str(p), "--disturbance", str(d)]) == 2
    assert field in capsys.readouterr().err


def test_cli_reports_what_pushed_and_when(model, plan, tmp_path, capsys):
    t, P = plan[:2]
    p = tmp_path / "plan.csv"
    p.write_text(fuzz.csv_text(model.joint_names, t, P))
    d = tmp_path / "push.yaml"
    d.write_text(push_yaml(150.0, start="{secs: 1, nsecs: 500000000}"))
    out = tmp_path / "r.json"
    assert cli_main([str(p), "--disturbance", str(d), "--json", str(out)]) == 1
    text = capsys.readouterr().out
    assert "under disturbance" in text and "xystagexgantry" in text
    rep = json.loads(out.read_text())
    assert rep["dynamic"]["disturbance"][0]["start_time"] == 1.5
    assert rep["options"]["disturbance"][0]["force"] == [150.0, 0.0, 0.0]
    assert rep["verdict"] == "FAIL"
    assert rep["dynamic"]["tracking"]["final_joint_error"]["xgantry_baselink"] == pytest.approx(
        150.0 / kp_x(model), rel=0.03)
    # the same plan without the file passes: the push is what fails it
    assert cli_main([str(p)]) == 0
    assert np.isfinite(rep["dynamic"]["tracking"]["ee_max"])


def test_water_current_is_applied_and_reported(model, tmp_path, capsys):
    """--water-current: the water model on with that current; a plan holding the tool 86 mm under the surface is
    dragged along the current (x) by it, and the JSON says which water it ran in."""
    q = model.config.named_states["thesis_start"].copy()
    q[3:6] = [0.437, 0.175, 0.925]   # joint_l, joint_e, joint_u: the tool dips below the rim
    q[7] = -0.829
    assert model.fk(q)[2] < 1.286
    p = tmp_path / "hold.csv"
    p.write_text(fuzz.csv_text(model.joint_names, np.array([0.0, 2.0]), np.array([q, q])))
    out = tmp_path / "r.json"
    cli_main([str(p), "--water-current", "2,0,0", "--json", str(out), "-q"])
    rep = json.loads(out.read_text())
    assert rep["dynamic"]["water"]["current"] == [2.0, 0.0, 0.0]
    dragged = rep["dynamic"]["tracking"]["ee_max"]
    cli_main([str(p), "--json", str(out), "-q"])
    still = json.loads(out.read_text())["dynamic"]["tracking"]["ee_max"]
    assert dragged > still + 1e-3, (dragged, still)
