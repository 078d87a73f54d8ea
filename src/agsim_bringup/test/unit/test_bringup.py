"""Unit tests of agsim_bringup's ROS-free parts: experiments, metrics, report writing."""
import json
import os
import types

import numpy as np
import pytest

from agsim_bringup import experiments as X
from agsim_bringup import metrics
from agsim_bringup.plan import Plan, finite_difference_velocities
from agsim_bringup.record import Execution, dump_json, run_metrics
from agsim_bringup.report import Doc, fmt
from agsim_bringup.report_build import headline, metric_rows


def test_references_start_at_the_start_end_effector():
    sine, e, _, source = X.references()
    assert source == "agsim_aico.arm"
    for ref in (sine, e):
        assert ref.shape == (X.TRACK_T + 1, 3)
        assert np.allclose(ref[0], X.START_EE, atol=1e-4)
    assert np.allclose(e[-1], X.START_EE, atol=1e-4)            # a closed curve
    assert np.isclose(e[:, 0].max() - e[:, 0].min(), 2 * 0.6, atol=1e-3)    # agsim_aico's 0.6 x 0.25 m
    assert np.isclose(e[:, 1].max() - e[:, 1].min(), 2 * 0.25, atol=1e-3)
    assert np.all(e[:, 0] >= X.START_EE[0] - 1e-9)              # the x gantry starts at its lower limit
    assert np.all((e[:, 1] > -2.852 + 0.3) & (e[:, 1] < -1.25 - 0.3))   # well inside the tank's width


def test_select_experiments():
    exps = X.arm_experiments()
    assert [e.number for e in exps] == [1, 2, 3, 4, 5, 6]
    assert [e.number for e in X.select(exps, quick=True)] == [3]
    assert [e.number for e in X.select(exps, ["1", "track_sine"])] == [1, 4]
    with pytest.raises(ValueError, match="unknown experiment"):
        X.select(exps, ["9"])
    # experiment 3's AICO problem is experiment 1's, 6's is 5's
    assert exps[0].aico_key() == exps[2].aico_key()
    assert exps[4].aico_key() == exps[5].aico_key()
    assert exps[0].aico_key() != exps[1].aico_key()


def test_path_length_and_travel():
    p = np.array([[0, 0, 0], [3, 4, 0], [3, 4, 12]], float)
    assert metrics.path_length(p) == pytest.approx(17.0)
    q = np.zeros((3, 9))
    q[1, 0], q[2, 0], q[1, 4] = 1.0, 0.5, -0.2
    assert metrics.travel(q, metrics.GANTRY) == pytest.approx(1.5)
    assert metrics.travel(q, metrics.ARM) == pytest.approx(0.4)


def test_jerk_is_zero_for_a_straight_constant_speed_line_and_grows_with_wiggles():
    t = np.linspace(0, 2, 201)
    line = np.stack([t, 0 * t, 0 * t], 1)
    wiggle = np.stack([t, 0.01 * np.sin(20 * t), 0 * t], 1)
    assert metrics.jerk(t, line)[0] == pytest.approx(0.0, abs=1e-6)
    assert metrics.jerk(t, wiggle)[0] > 1.0


def test_tracking_and_deviation():
    ref = np.zeros((5, 3))
    p = ref + np.array([0.001, -0.002, 0.0])
    te = metrics.tracking_error(p, ref)
    assert np.allclose(te["rms"], [0.001, 0.002, 0.0])
    assert te["mean_norm"] == pytest.approx(np.sqrt(5e-6))
    t = np.arange(5.0)
    dmax, drms = metrics.deviation(t, p, t, ref)
    assert dmax == pytest.approx(np.sqrt(5e-6))


def test_finite_difference_velocities_rest_at_the_ends():
    t = np.linspace(0, 1, 11)
    q = np.outer(t, np.ones(9))
    v = finite_difference_velocities(t, q)
    assert np.allclose(v[0], 0) and np.allclose(v[-1], 0) and np.allclose(v[5], 1.0)


def fake_fk(q):
    return np.array([q[0], q[1], q[2]])


def make_run(exp, planner, detour=0.0, err=0.001):
    t = np.linspace(0, exp.duration, exp.T + 1)
    s = t / t[-1]
    q = np.zeros((len(t), 9))
    goal = exp.goal
    q[:, :3] = np.outer(s, goal)
    q[:, 1] += detour * np.sin(np.pi * s)
    plan = Plan(planner, "test", ["j%d" % i for i in range(9)], t, q, cost_history=[10.0, 2.0, 1.0],
                wall_time=0.1, solve_time=0.05)
    qe = q.copy()
    qe[-1, 0] += err
    ex = Execution("sim_node FollowJointTrajectory action", t, qe, np.array([fake_fk(x) for x in qe]), True, 0)
    return run_metrics(exp, plan, ex, fake_fk)


def test_run_metrics_and_headline():
    exps = {e.number: e for e in X.arm_experiments()}
    e3 = exps[3]
    ra, rr = make_run(e3, "aico"), make_run(e3, "rrt", detour=0.3)
    assert ra["executed"]["final_error_m"] == pytest.approx(0.001)
    assert ra["planned"]["final_error_m"] == pytest.approx(0.0)
    assert ra["planned"]["ee_path_length_m"] == pytest.approx(np.linalg.norm(e3.goal), rel=1e-6)
    res = {3: {"runs": {"aico": ra, "rrt": rr}, "errors": [], "claim": e3.claim, "shared": {}}}
    rows, checks = headline(res)
    assert rows[0][0].startswith("3") and rows[0][3] == "reproduced"
    same = {3: {"runs": {"aico": ra, "rrt": make_run(e3, "rrt")}, "errors": [], "claim": e3.claim, "shared": {}}}
    assert headline(same)[0][0][3].startswith("partly: RRT's simplified path is as short as AICO's")
    assert checks["exp3_aico_final_error_executed_m"] == pytest.approx(0.001)
    h, r = metric_rows({"runs": {"aico": ra, "rrt": rr}})
    assert h == ["metric", "AICO planned", "AICO executed (sim)", "RRT planned", "RRT executed (sim)"]
    assert r[0][0] == "final EE error" and r[0][2] == "1 mm"


def test_tracking_metrics():
    e5 = X.arm_experiments()[4]
    t = e5.h * np.arange(e5.T + 1)
    q = np.zeros((len(t), 9))
    q[:, :3] = e5.reference + 0.002
    plan = Plan("aico", "test", ["j%d" % i for i in range(9)], t, q)
    m = run_metrics(e5, plan, None, fake_fk)
    assert np.allclose(m["planned"]["tracking_rms_xyz"], 0.002)
    assert m["planned"]["path_error_mean_m"] <= m["planned"]["tracking_mean_m"] + 1e-12
    assert "executed" not in m


def test_report_markdown_and_html(tmp_path):
    png = tmp_path / "images" / "a.png"
    png.parent.mkdir()
    png.write_bytes(b"\x89PNG")
    d = Doc("T")
    d.h(2, "Section")
    d.p("a **bold** `code` <tag>")
    d.table(["x", "verdict"], [["1|2", "reproduced"], ["3", "failed"]])
    d.image(str(png), "cap")
    d.write(str(tmp_path / "r.md"), str(tmp_path / "r.html"))
    md = (tmp_path / "r.md").read_text()
    html = (tmp_path / "r.html").read_text()
    assert "| 1\\|2 | reproduced |" in md and "![cap](images/a.png)" in md
    assert "<b>bold</b>" in html and "&lt;tag&gt;" in html and "src='images/a.png'" in html
    assert "class='ok'" in html and "class='bad'" in html


def test_fmt_and_json(tmp_path):
    assert fmt(0.00156, "mm", 1e3) == "1.56 mm"
    assert fmt(None) == "n/a" and fmt(float("nan")) == "n/a"
    dump_json({"a": np.arange(3), "b": float("nan"), "c": np.float64(2.5), "d": types.SimpleNamespace and 1},
              str(tmp_path / "x.json"))
    data = json.loads((tmp_path / "x.json").read_text())
    assert data == {"a": [0, 1, 2], "b": None, "c": 2.5, "d": 1}
    assert os.path.getsize(tmp_path / "x.json") > 0
