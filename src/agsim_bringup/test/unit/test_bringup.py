"""Unit tests of agsim_bringup's ROS-free parts: experiments, metrics, report writing."""
import json
import os
import types

import numpy as np
import pytest

from agsim_aico.experiments import catalogue as X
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
    assert [e.number for e in exps] == [1, 2, 3, "3b", 4, 5, 6, 12]
    assert [e.number for e in X.select(exps, quick=True)] == [3]
    assert [e.number for e in X.select(exps, ["3b"])] == ["3b"]
    assert [e.number for e in X.select(exps, ["1", "track_sine"])] == [1, 4]
    with pytest.raises(ValueError, match="unknown experiment"):
        X.select(exps, ["9"])
    # experiment 3's AICO problem is experiment 1's, 6's is 5's
    assert exps[0].aico_key() == exps[2].aico_key()
    assert exps[5].aico_key() == exps[6].aico_key()
    assert exps[0].aico_key() != exps[1].aico_key()
    # 3b is 3 with an obstacle: not the same AICO problem (its plan must not be reused)
    assert exps[3].aico_key() != exps[2].aico_key() and exps[3].obstacles and not exps[2].obstacles
    assert sorted(["6", "3b", 1, "3", 12, "2"], key=X.experiment_order) == [1, "2", "3", "3b", "6", 12]


def test_wave_probe_blocks_the_straight_line():
    """Experiment 3b's probe must block the straight start-goal EE line (within its radius + the 5 cm margin,
    over the line's height) and leave the start clear."""
    from agsim_aico.obstacles import ArmCollision
    from agsim_description import load_model
    robot = load_model()
    probe = X.wave_probe()
    # the straight EE line passes within the probe's radius + 5 cm of its axis
    s = np.linspace(0, 1, 200)[:, None]
    line = X.START_EE + s * (X.GOAL - X.START_EE)
    axis_dist = np.hypot(line[:, 0] - probe.position[0], line[:, 1] - probe.position[1])
    assert axis_dist.min() < probe.dimensions[1] + 0.05
    zlo, zhi = probe.position[2] - probe.dimensions[0] / 2, probe.position[2] + probe.dimensions[0] / 2
    assert zlo < line[:, 2].min() and line[:, 2].max() < zhi
    col = ArmCollision(robot, [probe], eps=0.0)
    assert col.distances(X.START[None]).min() > 0.05     # the start is clear of it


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
    # experiment 3b: shorter AICO path with clearance on both -> reproduced; a plan into the probe -> differs
    e3b = exps["3b"]
    ra, rr = make_run(e3b, "aico"), make_run(e3b, "rrt", detour=0.3)
    ra["planned"]["clearance_m"], rr["planned"]["clearance_m"] = 0.05, 0.01
    rows, checks = headline({"3b": {"runs": {"aico": ra, "rrt": rr}, "errors": [], "claim": "", "shared": {}}})
    assert rows[0][0].startswith("3b") and rows[0][3].startswith("reproduced"), rows[0]
    assert "clearance to the probe planned AICO 50 mm vs RRT 10 mm" in rows[0][2]
    assert checks["exp3b_rrt_clearance_m"] == 0.01
    rr["planned"]["clearance_m"] = -0.002
    rows, _ = headline({"3b": {"runs": {"aico": ra, "rrt": rr}, "errors": [], "claim": "", "shared": {}}})
    assert rows[0][3].startswith("differs: a plan touches")
    assert any(row[0].startswith("arm clearance") for row in metric_rows({"runs": {"aico": ra}})[1])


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


def test_tracking_metrics_hold_a_retimed_plan_point_for_point():
    """AICO's tracking plan retimed with ramps and a lag (aico_node's timing.time_tracking) is compared
    waypoint k to reference point k, its execution at the waypoints' times; RRT's own timing by fraction."""
    e5 = X.get(5)
    n = e5.T + 1
    t = 1.1 * e5.h * np.arange(n) + 0.3 * np.sin(np.linspace(0, np.pi, n))     # slower and not uniform
    q = np.zeros((n, 9))
    q[:, :3] = e5.reference
    plan = Plan("aico", "test", ["j%d" % i for i in range(9)], t, q)
    ex = Execution("sim", t + 0.0, q + 0.001, e5.reference + 0.001, True, 0)
    m = run_metrics(e5, plan, ex, fake_fk)
    assert m["planned"]["tracking_mean_m"] == pytest.approx(0.0, abs=1e-12)
    assert m["planned"]["compared"] == "waypoint k to reference point k"
    assert m["executed"]["tracking_mean_m"] == pytest.approx(np.sqrt(3) * 0.001, rel=1e-6)
    rrt = run_metrics(e5, Plan("rrt", "test", plan.joint_names, t, q), None, fake_fk)
    assert rrt["planned"]["tracking_mean_m"] > 0.01     # the same points at their own times, compared by fraction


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


def test_unicycle_claim_table_from_claims_json(tmp_path):
    """agsim_aico's claims.json becomes the claim / measured / verdict table, with each claim's figures."""
    from agsim_bringup.report_build import figure_numbers, unicycle_section
    assert figure_numbers("Figs. 44-45") == {44, 45} and figure_numbers("Fig. 35") == {35}
    assert figure_numbers("Figs. 41, 42") == {41, 42}
    d = tmp_path / "aico"
    d.mkdir()
    claims = [{"experiment": 1, "figure": "Fig. 18", "claim": "arm", "measured": "x", "verdict": "met"},
              {"experiment": 7, "figure": "Fig. 35", "claim": "reaches the goal", "measured": "0.01 m",
               "verdict": "met: within one step"},
              {"experiment": 10, "figure": "Figs. 44-45", "claim": "re-aims", "measured": "0.2 m",
               "verdict": "not met"}]
    (d / "claims.json").write_text(json.dumps(claims))
    for name in ("fig35_uni7_path.png", "fig44_uni10_a.png", "fig45_uni10_b.png", "fig18_arm1.png", "other.png"):
        (d / name).write_bytes(b"png")
    doc = Doc("t")
    unicycle_section(doc, str(d), str(tmp_path))
    tables = [b for b in doc.blocks if b[0] == "table"]
    assert len(tables) == 1 and tables[0][1] == ["experiment", "figure", "thesis claim", "measured here", "verdict"]
    assert [r[0] for r in tables[0][2]] == [7, 10]        # the arm's claims are not the unicycle's
    heads = [b[2] for b in doc.blocks if b[0] == "h"]
    assert heads[:2] == ["Experiment 7: Fig. 35", "Experiment 10: Fig. 44, Fig. 45"]
    rows = [b[1] for b in doc.blocks if b[0] == "imgs"]
    assert [os.path.basename(p) for p, _ in rows[1]] == ["fig44_uni10_a.png", "fig45_uni10_b.png"]
    assert {os.path.basename(p) for p, _ in rows[2]} == {"fig18_arm1.png", "other.png"}
    assert not any(b[0] == "code" for b in doc.blocks)
    html = doc.html(str(tmp_path))
    assert "<span class='ok'>met: within one step</span>" in html and "<span class='bad'>not met</span>" in html


def test_legend_wraps_at_item_boundaries():
    from agsim_bringup.snapshots import wrap_legend
    items = [f"colour{k}: item {k}" for k in range(8)]
    lines = wrap_legend(", ".join(items), 300, char_px=10)
    assert all(len(x) * 10 <= 300 for x in lines)
    assert ", ".join(lines).replace(",,", ",") == ", ".join(items)
    assert wrap_legend("a: b", 10) == ["a: b"]      # one item longer than the width stays whole


def test_browser_check_finds_a_broken_image_in_a_generated_report(tmp_path):
    """The check the quick-demo rostest runs on report.html can fail: a report with a missing image."""
    import shutil
    if not any(shutil.which(b) for b in ("chromium", "chromium-browser", "google-chrome")):
        pytest.skip("no chromium")
    from agsim_aico import figures as plots
    from agsim_sweep.browser import check_page
    good = plots.cost_curves(str(tmp_path / "good.png"), [("a", [3.0, 2.0, 1.0])])
    doc = Doc("t")
    doc.images([(good, "good")])
    doc.write(str(tmp_path / "ok.md"), str(tmp_path / "ok.html"))
    rep = check_page(str(tmp_path / "ok.html"))
    assert rep.ok and len(rep.images) == 1, (rep.errors, rep.images)
    doc.image(str(tmp_path / "missing.png"), "missing")
    doc.write(str(tmp_path / "bad.md"), str(tmp_path / "bad.html"))
    rep = check_page(str(tmp_path / "bad.html"))
    assert not rep.ok and [os.path.basename(i["src"]) for i in rep.broken_images] == ["missing.png"]
