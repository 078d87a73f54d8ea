"""Issue 19, one verdict: 200 plans (AICO reaches, random splines, raw plans, perturbed copies over the limits,
plans through boxes and cylinders; verdict_cases) get the IDENTICAL verdict (verdict and set of failed checks)
from agsim_sim.validate.validate_arrays, the validate CLI (its main(): exit code and --json), the service's
handler (agsim_sim.validate.service.ValidateService with the robot's state, on the JointTrajectory message) and
plan_reach's own judge (agsim_aico.requests.judge_plan), all from the same start (the robot's state q0). The
ROS transport (the /sim/validate_trajectory service, the AICO node's answer, RRT plans of the planner node) is
the rostest test_one_verdict_node. Both verdicts occur, and the report says which start it used."""
import contextlib
import io
import json
import os
import sys
import tempfile
from types import SimpleNamespace

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))
import verdict_cases as vc  # noqa: E402

from agsim_aico.requests import judge_plan  # noqa: E402
from agsim_description import load_model  # noqa: E402
from agsim_sim.validate import validate_arrays  # noqa: E402
from agsim_sim.validate import cli  # noqa: E402
from agsim_sim.validate.service import ValidateService  # noqa: E402
from agsim_sim.validate.validator import Options  # noqa: E402

ROBOT = load_model()


@pytest.fixture(scope="module")
def cases():
    return vc.population(ROBOT)


def verdicts(case, tmp):
    """(verdict, failed checks) of one case by each judge, all from its start q0."""
    name, q0, t, X, V, A, obs, plan = case
    names = ROBOT.joint_names
    out = {}
    rep = validate_arrays(names, t, X, V, A, model=ROBOT, dynamic=False, start=q0, obstacles=obs)
    out["validate_arrays"] = (rep.verdict, tuple(rep.failed_checks))
    assert rep.start_from == "current state", rep.plan.get("start")
    path = os.path.join(tmp, f"{name}.csv")
    vc.write_csv(path, names, t, X, V, A)
    js = os.path.join(tmp, f"{name}.json")
    argv = [path, "--no-dynamic", "--start", ",".join(repr(float(x)) for x in q0), "--json", js, "-q"]
    for o in obs:
        argv += ["--obstacle", vc.obstacle_spec(o)]
    with contextlib.redirect_stdout(io.StringIO()):
        rc = cli.main(argv)
    with open(js, encoding="utf-8") as f:
        d = json.load(f)
    assert rc == {"PASS": 0, "FAIL": 1, "INVALID": 2}[d["verdict"]], (rc, d["verdict"])
    assert d["plan"]["start"]["from"] == "current state"
    out["cli"] = (d["verdict"], tuple(d["failed_checks"]))
    svc = ValidateService(ROBOT, current_positions=lambda: q0, options=Options(obstacles=list(obs)))
    passed, verdict, reasons, text = svc.validate(vc.to_msg(names, t, X, V, A), dynamic=False)
    assert passed == (verdict == "PASS")
    out["service"] = (verdict, tuple(json.loads(text)["failed_checks"]))
    result = plan.result if plan is not None else SimpleNamespace(reason="", violations={}, status="given")
    _, _, _, checks = judge_plan(ROBOT, result, None, t, X, V, A, obstacles=obs, start=q0)
    out["judge_plan"] = (checks["validator"], tuple(checks["failed_checks"]))
    if plan is not None:               # plan_reach's own answer, as it was planned
        out["plan_reach"] = (plan.checks["validator"], tuple(plan.checks["failed_checks"]))
    return out


def test_every_judge_gives_the_same_verdict_from_the_same_start(cases):
    assert len(cases) == 200
    seen = {}
    with tempfile.TemporaryDirectory() as tmp:
        for case in cases:
            v = verdicts(case, tmp)
            ref = v["validate_arrays"]
            assert all(x == ref for x in v.values()), (case[0], v)
            seen.setdefault(ref[0], []).append(case[0])
            seen.setdefault(ref[1], []).append(case[0])
    assert len(seen.get("PASS", [])) >= 40 and len(seen.get("FAIL", [])) >= 40, {k: len(x) for k, x in seen.items()}
    failed = {c for k in seen if isinstance(k, tuple) for c in k}
    assert {"acceleration", "position", "timing", "collision"} <= failed, failed


def test_aico_plans_pass_from_the_robots_start(cases):
    """The ramped plans start and end at rest with zero acceleration: PASS from q0 (issue 19's 2 / 20)."""
    aico = [c for c in cases if c[0].startswith("aico") and "perturbed" not in c[0]]
    assert aico
    for name, q0, t, X, V, A, obs, plan in aico:
        assert plan.final_ee_error <= 5e-3
        assert np.allclose(A[[0, -1]], 0.0) and np.allclose(V[[0, -1]], 0.0)
        assert plan.checks["validator"] == "PASS", (name, plan.message)


def test_the_start_decides_a_trapezoid_timed_plan():
    """The first landing's trapezoid timing (A[0] != 0) passes from its own first point and fails from the robot's
    start (the controller's quintic from rest overshoots): the start is part of the question, and a judge that
    drops it answers another one."""
    from verdict_cases import trapezoid_retime
    from agsim_aico.planner import plan_reach
    q0 = np.asarray(ROBOT.config.named_states["thesis_start"], float)
    p = plan_reach(ROBOT, ROBOT.config.goal_position, q0=q0)
    t, V, A = trapezoid_retime(ROBOT, p.positions, 0.1)
    own = validate_arrays(ROBOT.joint_names, t, p.positions, V, A, model=ROBOT, dynamic=False)
    real = validate_arrays(ROBOT.joint_names, t, p.positions, V, A, model=ROBOT, dynamic=False, start=q0)
    assert own.verdict == "PASS" and own.start_from == "first point"
    assert any("no current state given" in n for n in own.notes)
    assert real.verdict == "FAIL" and "acceleration" in real.failed_checks, real.summary()
    assert "(from the current state)" in real.summary()
