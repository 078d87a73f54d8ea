"""Plan validator (agsim_sim.validate): parsers, each static check alone, the dynamic check, CLI, outputs."""
import json
import os

import numpy as np
import pytest

from agsim_sim.validate import (FAIL, INVALID, PASS, PlanError, default_model, parse_csv_text, parse_obstacle,
                                parse_yaml_text, validate_arrays, validate_file, validate_plan)
from agsim_sim.validate import fuzz
from agsim_sim.validate.cli import main as cli_main

STATIC = dict(dynamic=False)


@pytest.fixture(scope="module")
def model():
    return default_model()


@pytest.fixture(scope="module")
def good(model):
    """Thesis experiment 1 as a 5 s minimum-jerk move of the x gantry (positions, velocities, accelerations)."""
    return fuzz.min_jerk(model.start_configuration, model.config.named_states["thesis_goal_reached"], 5.0, 26)


def move(model, q1, duration, count=41, q0=None):
    return fuzz.min_jerk(model.start_configuration if q0 is None else q0, q1, duration, count)


def only(rep, check):
    """The report failed with exactly this check, and one reason naming it."""
    assert rep.verdict == FAIL, rep.summary()
    assert rep.failed_checks == [check], rep.summary()
    assert len(rep.reasons) == 1 and rep.reasons[0].startswith(check + ":"), rep.reasons


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


# --- a good plan passes, in every format ---------------------------------------------------------------------

def test_good_plan_passes_static(model, good):
    t, P, V, A = good
    for args in ((P, V, A), (P, V), (P,)):
        rep = validate_arrays(model.joint_names, t, *args, model=model, **STATIC)
        assert rep.verdict == PASS, rep.summary()
        statics = ("finite", "timing", "position", "velocity", "acceleration", "torque", "collision")
        assert all(rep.checks[c]["status"] == "pass" for c in statics)
    assert rep.checks["workspace"]["status"] == "skipped"


def test_good_plan_passes_dynamic_with_tracking_figures(model, good, tmp_path):
    t, P, V, A = good
    path = write(tmp_path, "good.yaml", fuzz.yaml_text(model.joint_names, t, P, V, A))
    rep = validate_file(path, model)
    assert rep.verdict == PASS, rep.summary()
    d = rep.dynamic
    assert d["error_code"] == 0 and d["contacts"] == [] and d["saturated_joints"] == []
    tr = d["tracking"]
    assert set(tr["joint_max"]) == set(model.joint_names)
    assert 0 < tr["ee_rms"] <= tr["ee_max"] < 0.05  # PD tracking lags a few cm at most
    assert tr["final_ee_error"] < 0.005
    for c in ("controller", "tracking", "contact", "saturation"):
        assert rep.checks[c]["status"] == "pass"


def test_yaml_csv_and_arrays_agree(model, good, tmp_path):
    t, P, V, A = good
    y = parse_yaml_text(fuzz.yaml_text(model.joint_names, t, P, V, A), model.joint_names)
    c = parse_csv_text(fuzz.csv_text(model.joint_names, t, P, V), model.joint_names)
    assert y.interpolation == "quintic" and c.interpolation == "cubic"
    np.testing.assert_allclose(y.times, t, atol=1e-9)
    np.testing.assert_allclose(y.positions, P)
    np.testing.assert_allclose(c.positions, P)
    np.testing.assert_allclose(c.velocities, V)


def test_joint_order_is_normalised(model, good):
    t, P, V, A = good
    perm = np.arange(model.n)[::-1]
    names = [model.joint_names[i] for i in perm]
    rep = validate_arrays(names, t, P[:, perm], V[:, perm], A[:, perm], model=model, **STATIC)
    assert rep.verdict == PASS, rep.summary()


def test_rostopic_echo_yaml_details(model):
    """nan and 1e-05 as rostopic prints them, flow lists, several messages, a FollowJointTrajectory goal."""
    names = "\n".join(f"  - {j}" for j in model.joint_names)
    q = ", ".join(str(v) for v in model.start_configuration)
    text = (f"header: \n  seq: 3\n  stamp: \n    secs: 12\n    nsecs: 5\n  frame_id: ''\njoint_names: \n{names}\n"
            f"points: \n  - \n    positions: [{q}]\n    velocities: []\n    accelerations: []\n    effort: []\n"
            f"    time_from_start: \n      secs: 0\n      nsecs: 0\n"
            f"  - \n    positions: [{q.replace('0.25', '0.25001', 1)}]\n    velocities: []\n    accelerations: []\n"
            f"    effort: []\n    time_from_start: \n      secs: 1\n      nsecs: 500000000\n---\n")
    plan = parse_yaml_text(text + text, model.joint_names, "echo.yaml")
    assert plan.n_points == 2 and plan.times[1] == pytest.approx(1.5)
    assert plan.interpolation == "linear" and any("2 messages" in n for n in plan.notes)
    goal = "goal: \n  trajectory: \n" + "\n".join("    " + ln for ln in text.split("\n")[:-2])
    assert parse_yaml_text(goal, model.joint_names).n_points == 2
    nan = parse_yaml_text(text.replace("0.25001", "nan"), model.joint_names)
    assert np.isnan(nan.positions[1, 0])
    small = parse_yaml_text(text.replace("0.25001", "1e-05"), model.joint_names)
    assert small.positions[1, 0] == pytest.approx(1e-5)


# --- each rule broken alone fails with that reason only -------------------------------------------------

def test_position_limit(model):
    q1 = model.start_configuration.copy()
    q1[0] = 3.05  # x gantry travel ends at 3.0 m
    rep = validate_arrays(model.joint_names, *move(model, q1, 6.0), model=model)
    only(rep, "position")
    v = rep.violations[0]
    assert v.joint == "xgantry_baselink" and v.limit == 3.0 and 0 < v.time < 6.0
    assert "above its upper limit 3 m" in rep.reasons[0]


def test_velocity_limit(model):
    q1 = model.start_configuration.copy()
    q1[0] = 2.65  # 2.4 m in 4 s: peak 1.125 m/s > 1 m/s, peak acceleration 0.87 m/s^2 < 1
    rep = validate_arrays(model.joint_names, *move(model, q1, 4.0), model=model)
    only(rep, "velocity")
    v = rep.violations[0]
    assert v.joint == "xgantry_baselink" and v.limit == 1.0 and 1.0 < v.time < 2.0


def test_velocity_limit_positions_only(model):
    q1 = model.start_configuration.copy()
    q1[0] = 2.65
    t, P, _, _ = move(model, q1, 4.0)
    rep = validate_arrays(model.joint_names, t, P, model=model, **STATIC)
    only(rep, "velocity")
    assert any(v.source == "finite differences of the waypoints" for v in rep.violations)


def test_acceleration_limit(model):
    q1 = model.start_configuration.copy()
    q1[8] = 3.0  # joint_t 3 rad in 1.2 s: 12.01 rad/s^2 > 12
    rep = validate_arrays(model.joint_names, *move(model, q1, 1.2, 31), model=model, **STATIC)
    only(rep, "acceleration")
    assert rep.violations[0].joint == "joint_t"


def test_torque_limit(model):
    """joint_l swinging about the horizontal arm (gravity 76 Nm) with y-track motion: about 106 Nm."""
    base = model.start_configuration.copy()
    base[3], base[5], base[7] = -1.7, -0.1, 0.0
    A, yamp = 0.2, 0.2
    w, wy = min(np.sqrt(5.8 / A), 2.9 / A), min(np.sqrt(0.95 / yamp), 0.95 / yamp)
    t = np.linspace(0, 4 * np.pi / w, 200)
    P, V, Acc = np.tile(base, (t.size, 1)), np.zeros((t.size, 9)), np.zeros((t.size, 9))
    P[:, 3] += A * np.sin(w * t)
    V[:, 3], Acc[:, 3] = A * w * np.cos(w * t), -A * w * w * np.sin(w * t)
    P[:, 1] += yamp * np.sin(wy * t)
    V[:, 1], Acc[:, 1] = yamp * wy * np.cos(wy * t), -yamp * wy * wy * np.sin(wy * t)
    rep = validate_arrays(model.joint_names, t, P, V, Acc, model=model)
    only(rep, "torque")
    v = rep.violations[0]
    assert v.joint == "joint_l" and abs(v.limit) == 100.0 and abs(v.value) > 100.0
    assert "Nm" in rep.reasons[0]


def test_collision_with_tank_wall(model):
    """The wrist lowered into the +y wall of the tank (EE target (1.0, -1.275, 1.15))."""
    q1 = np.array([0.2634, 0.6356, 3.1415, 0.1675, -0.0129, 0.4322, -0.0049, -0.587, 0.0])
    rep = validate_arrays(model.joint_names, *move(model, q1, 8.0), model=model)
    only(rep, "collision")
    v = rep.violations[0]
    assert v.joint.endswith("/tank") and v.source == "tank" and 0 < v.time < 8.0
    assert "(tank)" in rep.reasons[0] and "penetrates" in rep.reasons[0]


def test_nan(model, good):
    t, P, V, A = (x.copy() for x in good)
    P[7, 4] = np.nan
    rep = validate_arrays(model.joint_names, t, P, V, A, model=model)
    only(rep, "finite")
    v = rep.violations[0]
    assert v.joint == "joint_e" and v.waypoint == 7 and v.time == pytest.approx(t[7])
    assert all(rep.checks[c]["status"] == "skipped" for c in ("position", "torque", "collision", "tracking"))


def test_nan_in_csv_and_yaml(model, good, tmp_path):
    t, P, V, A = (x.copy() for x in good)
    P[3, 2] = np.nan
    for name, text in (("n.csv", fuzz.csv_text(model.joint_names, t, P)),
                       ("n.yaml", fuzz.yaml_text(model.joint_names, t, P, V, A))):
        rep = validate_file(write(tmp_path, name, text), model, **STATIC)
        only(rep, "finite")
        assert rep.violations[0].joint == "joint_s" and "line" in rep.reasons[0]


def test_bad_csv_header(model, good, tmp_path):
    t, P, _, _ = good
    text = fuzz.csv_text(model.joint_names, t, P).replace("joint_u", "joint_x", 1)
    rep = validate_file(write(tmp_path, "bad.csv", text), model)
    assert rep.verdict == INVALID and rep.exit_code == 2 and len(rep.reasons) == 1
    assert "line 1" in rep.reasons[0] and "header" in rep.reasons[0] and "joint_x" in rep.reasons[0]


def test_bad_yaml_header(model, good, tmp_path):
    t, P, V, A = good
    text = fuzz.yaml_text(model.joint_names, t, P, V, A)
    text = text.replace("    secs: 0\n    nsecs:         0", "    secs: -4\n    nsecs: 0", 1)
    rep = validate_file(write(tmp_path, "bad.yaml", text), model)
    assert rep.verdict == INVALID and len(rep.reasons) == 1
    assert "line 4" in rep.reasons[0] and "header.stamp.secs" in rep.reasons[0]
    text = fuzz.yaml_text(model.joint_names, t, P, V, A).replace("  seq: 0", "  sequence: 0", 1)
    rep = validate_file(write(tmp_path, "bad2.yaml", text), model)
    assert rep.verdict == INVALID and "header" in rep.reasons[0] and "line 1" in rep.reasons[0]


def test_non_increasing_time(model, good):
    t, P, V, A = (x.copy() for x in good)
    t[10] = t[9]
    rep = validate_arrays(model.joint_names, t, P, V, A, model=model)
    only(rep, "timing")
    assert rep.violations[0].waypoint == 10 and "does not increase" in rep.reasons[0]


def test_jump_between_points(model):
    q1 = model.start_configuration.copy()
    q1[4] = 1.5  # joint_e 1.5 rad in one step of 1 s (slow enough for every limit)
    t = np.array([0.0, 1.0, 2.0])
    P = np.vstack([model.start_configuration, model.start_configuration, q1])
    rep = validate_arrays(model.joint_names, t, P, model=model, **STATIC)
    assert "timing" in rep.failed_checks
    assert any(v.joint == "joint_e" and v.waypoint == 2 for v in rep.violations if v.check == "timing")
    assert validate_arrays(model.joint_names, t, P, model=model, max_jump=2.0, **STATIC).verdict == PASS


def test_start_state(model, good):
    t, P, V, A = good
    q = model.start_configuration.copy()
    q[0] += 0.1
    rep = validate_arrays(model.joint_names, t, P, V, A, model=model, start=q, **STATIC)
    # the first point at t = 0 is 0.1 m from where the robot is: the controller drops it and bridges from
    # the robot's state to the next point 0.2 s later, far over the acceleration limit
    assert rep.verdict == FAIL and {"timing", "acceleration"} <= set(rep.failed_checks), rep.summary()
    assert any(r.startswith("timing:") and "drops it" in r for r in rep.reasons)
    rep = validate_arrays(model.joint_names, t + 1.0, P, V, A, model=model, start=q, **STATIC)
    assert rep.verdict == PASS, rep.summary()  # with 1 s to get there the controller interpolates


def test_workspace_bounds(model, good):
    t, P, V, A = good
    rep = validate_arrays(model.joint_names, t, P, V, A, model=model, workspace=[0.0, 2.0, -3, 0, 0, 3], **STATIC)
    only(rep, "workspace")
    assert rep.violations[0].joint == "x" and rep.violations[0].limit == 2.0
    rep = validate_arrays(model.joint_names, t, P, V, A, model=model, workspace=[0.5, 3, -3, 0, 1, 2], **STATIC)
    assert rep.verdict == PASS


def test_extra_obstacle(model, good):
    t, P, V, A = good
    ee_mid = model.fk(P[13])
    ob = parse_obstacle("sphere:%f,%f,%f,0.1@buoy" % tuple(ee_mid))
    rep = validate_arrays(model.joint_names, t, P, V, A, model=model, obstacles=[ob], **STATIC)
    only(rep, "collision")
    assert rep.violations[0].source == "obstacle" and "buoy" in rep.reasons[0]
    with pytest.raises(ValueError):
        parse_obstacle("box:1,2,3")


def test_dynamic_tracking_tolerance(good):
    """A controller tolerance tighter than the PD lag: the simulated controller (running the validator's
    own configuration) aborts PATH_TOLERANCE_VIOLATED and the tracking check names the same tolerance."""
    from agsim_description import load_model
    m = load_model()
    m.config.controller["constraints"]["xgantry_baselink"]["trajectory"] = 0.001
    t, P, V, A = good
    rep = validate_arrays(m.joint_names, t, P, V, A, model=m)
    assert rep.verdict == FAIL and rep.failed_checks[0] == "controller", rep.summary()
    assert "PATH_TOLERANCE_VIOLATED" in rep.reasons[0] and "xgantry_baselink" in rep.reasons[0]
    assert "(tolerance 0.001)" in rep.reasons[0]


def test_validator_judges_with_the_controllers_goal_time(model):
    """Issue 13 row 1: a planner-style plan (linear, positions only, stopping at the end) that the controller
    completes within its goal_time (3 s) passes; a settle time shorter than the settling fails it, saying so."""
    from agsim_sim.execute import execute_trajectory
    q0 = model.start_configuration
    q1 = q0.copy()
    q1[1] += 0.4            # the y carriage: underdamped under the thesis' gains, it rings after a stop
    t = np.linspace(0.0, 2.0, 9)
    P = q0 + np.outer(t / 2.0, q1 - q0)
    sim = execute_trajectory(model.joint_names, t, P, settle_time=0.0)
    assert sim.success, sim.error_string
    assert sim.finished_at > 2.0 + 1.0   # it settles more than the old fixed 1 s settle_time after the last point
    rep = validate_arrays(model.joint_names, t, P, model=model, max_jump=0)
    assert rep.checks["controller"]["status"] == "pass", rep.summary()
    assert rep.dynamic["goal_time"] == 3.0 and "constraints/goal_time" in rep.dynamic["goal_time_source"]
    assert any("within 3 s after the last point" in n for n in rep.notes)
    short = validate_arrays(model.joint_names, t, P, model=model, max_jump=0, settle_time=0.01)
    assert short.checks["controller"]["status"] == "fail"
    assert "GOAL_TOLERANCE_VIOLATED" in short.reasons[0] and short.dynamic["goal_time"] == 0.01


# --- input errors name the line and field ---------------------------------------------------------------

@pytest.mark.parametrize("edit, line, field", [
    (lambda s: s.replace("    positions: [0.25, ", "    positions: [", 1), 19, "points[0].positions"),
    (lambda s: s.replace("      secs: 0\n", "      secs: soon\n", 1), 24, "points[0].time_from_start.secs"),
    (lambda s: s.replace("  - joint_t\n", "", 1), 7, "joint_names"),
    (lambda s: s.replace("points: ", "points: [", 1), None, None),
])
def test_yaml_errors_name_line_and_field(model, good, edit, line, field):
    t, P, V, A = good
    text = edit(fuzz.yaml_text(model.joint_names, t, P, V, A))
    with pytest.raises(PlanError) as e:
        parse_yaml_text(text, model.joint_names, "x.yaml")
    if line:
        assert e.value.line == line, str(e.value)
        assert e.value.field == field, str(e.value)
        assert f"line {line}" in str(e.value) and field in str(e.value)
    else:
        assert "malformed YAML" in str(e.value) and "line" in str(e.value)


def test_csv_errors_name_line(model, good):
    t, P, _, _ = good
    text = fuzz.csv_text(model.joint_names, t, P).split("\n")
    text[4] = text[4].replace(",", ",x", 1)
    with pytest.raises(PlanError, match=r"line 5: column 'xgantry_baselink'"):
        parse_csv_text("\n".join(text), model.joint_names, "p.csv")
    text = fuzz.csv_text(model.joint_names, t, P).split("\n")
    text[2] = text[2].rsplit(",", 1)[0]
    with pytest.raises(PlanError, match="line 3: 9 columns, the header has 10"):
        parse_csv_text("\n".join(text), model.joint_names, "p.csv")


# --- CLI, JSON, plot, image, bag -------------------------------------------------------------------------

def test_cli_exit_codes_and_outputs(model, good, tmp_path, capsys):
    t, P, V, A = good
    ok = write(tmp_path, "ok.csv", fuzz.csv_text(model.joint_names, t, P))
    out = tmp_path / "r.json"
    png = tmp_path / "p.png"
    assert cli_main([ok, "--no-dynamic", "--json", str(out), "--plot", str(png)]) == 0
    rep = json.loads(out.read_text())
    assert rep["verdict"] == "PASS" and rep["passed"] and rep["reasons"] == []
    assert os.path.getsize(png) > 10000
    assert "PASS" in capsys.readouterr().out
    q1 = model.start_configuration.copy()
    q1[0] = 3.05
    bad = write(tmp_path, "bad.csv", fuzz.csv_text(model.joint_names, *move(model, q1, 6.0)[:2]))
    img = tmp_path / "ee.png"
    assert cli_main([bad, "--no-dynamic", "--json", str(out), "--plot", str(png), "--ee-plot", str(img)]) == 1
    rep = json.loads(out.read_text())
    assert rep["verdict"] == "FAIL" and rep["failed_checks"] == ["position"]
    assert rep["violations"][0]["joint"] == "xgantry_baselink" and os.path.getsize(img) > 10000
    assert "FAIL" in capsys.readouterr().out
    assert cli_main([str(tmp_path / "missing.yaml")]) == 2
    assert "file not found" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        cli_main([ok, "--workspace", "1,2,3"])
    assert e.value.code == 2


def test_rosbag_topic(model, good, tmp_path):
    rosbag = pytest.importorskip("rosbag")
    import rospy
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    t, P, V, A = good
    msg = JointTrajectory(joint_names=list(model.joint_names))
    for k in range(len(t)):
        msg.points.append(JointTrajectoryPoint(positions=list(P[k]), velocities=list(V[k]),
                                               accelerations=list(A[k]), time_from_start=rospy.Duration(t[k])))
    path = str(tmp_path / "plan.bag")
    with rosbag.Bag(path, "w") as bag:
        bag.write("/arm/command", msg)
    rep = validate_file(path + ":/arm/command", model, **STATIC)
    assert rep.verdict == PASS and rep.plan["interpolation"] == "quintic", rep.summary()
    assert validate_file(path, model, **STATIC).verdict == PASS  # the only trajectory topic
    rep = validate_file(path + ":/nope", model)
    assert rep.verdict == INVALID and "no topic '/nope'" in rep.reasons[0]


def test_report_json_is_strict(model, good):
    t, P, V, A = (x.copy() for x in good)
    P[2, 0] = np.inf
    for rep in (validate_arrays(model.joint_names, t, P, V, A, model=model),
                validate_arrays(model.joint_names, *good, model=model, **STATIC)):
        d = json.loads(rep.to_json())
        assert d["verdict"] in ("PASS", "FAIL") and isinstance(d["checks"], dict)


def test_single_point_plan(model):
    rep = validate_plan(parse_csv_text("time," + ",".join(model.joint_names) + "\n0," +
                                       ",".join(map(str, model.start_configuration)), model.joint_names),
                        model, **STATIC)
    assert rep.verdict == PASS, rep.summary()


def test_service_handler_without_master(model, good):
    """The service's ROS-free core on real trajectory_msgs messages; bad ones come back INVALID, never raise."""
    import rospy
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    from agsim_sim.validate.service import ValidateService
    t, P, V, A = good
    msg = JointTrajectory(joint_names=list(model.joint_names))
    for k in range(len(t)):
        msg.points.append(JointTrajectoryPoint(positions=list(P[k]), time_from_start=rospy.Duration(t[k])))
    svc = ValidateService(model, current_positions=lambda: model.start_configuration)
    passed, verdict, reasons, text = svc.validate(msg, False)
    assert passed and verdict == PASS and reasons == [] and json.loads(text)["verdict"] == PASS
    msg.points[5].positions = msg.points[5].positions[:4]
    passed, verdict, reasons, text = svc.validate(msg, False)
    assert not passed and verdict == INVALID and "points[5].positions" in reasons[0]
    svc.current_positions = lambda: model.start_configuration + 0.3  # the robot is elsewhere: t=0 jumps
    msg.points[5].positions = list(P[5])
    passed, verdict, reasons, _ = svc.validate(msg, False)
    assert verdict == FAIL and reasons[0].startswith("timing:")


def test_rviz_markers(model, good):
    from agsim_sim.validate.image import _markers
    rep = validate_arrays(model.joint_names, *good, model=model, workspace=[0, 4, -3, 0, 0, 3],
                          obstacles=[parse_obstacle("box:1,-2,0.5,0.2,0.2,0.2")], **STATIC)
    ms = _markers(rep).markers
    assert len(ms[0].points) > 100 and ms[0].header.frame_id == "world"
    assert len(ms) == 5  # planned path, start, end, workspace box, obstacle
