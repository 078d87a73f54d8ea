"""The executor's batched run (sim.StepRecord, many steps a call in the compiled loop) against stepping one step
per call and recording after each, as the executor did before (the oracle below): the same records bit for bit,
for a plan that succeeds, one that violates its path tolerance, one that misses its goal tolerance, one that
touches the tank and one that saturates an effort. Also the compiled loop through pybullet's C API against
the same loop through pybullet's Python functions, and a pooled pybullet world against a new one."""
import numpy as np
import pytest

from agsim_description import load_model
from agsim_sim import sim as simmod
from agsim_motion import trajectory as tj
from agsim_sim.controller import Goal
from agsim_sim.execute import execute_trajectory, min_jerk, position_ik
from agsim_sim.tolerances import JointToleranceSpec
from agsim_sim.validate.dynamic import controller_tolerances

MODEL = load_model()
CFG = MODEL.config
NAMES = list(CFG.joint_names)
START = np.asarray(CFG.named_states["thesis_start"], dtype=float)
FIELDS = ("t", "q", "qd", "tau", "q_des", "qd_des", "torque_saturated")


def stepwise(sim, t, p, v, a, settle_time, record_every, path_tolerance=(), goal_tolerance=(), goal_time_tolerance=0.0):
    """The executor's loop before batching: one ``sim.step()`` per step, records appended after each."""
    traj = tj.JointTrajectory.from_arrays(NAMES, t, p, v, a, stamp=0.0)
    sim.reset(np.asarray(p[0], dtype=float))
    goal = Goal(list(path_tolerance), list(goal_tolerance), goal_time_tolerance)
    ctrl = sim.controller
    ctrl.command(traj, sim.t, sim.q, goal)
    t0 = sim.t
    stop_at = t0 + t[-1] + max(settle_time, ctrl.tol.goal_time) + 2.0 * sim.dt
    rec = {k: [] for k in FIELDS}
    contacts, sat, finished_at = [], np.zeros(sim.n, dtype=bool), float("nan")

    def record():
        for k, x in zip(FIELDS, (sim.t - t0, sim.q, sim.qd, sim.physics.tau, ctrl.q_des, ctrl.qd_des, sat)):
            rec[k].append(np.copy(x))
    record()
    k = 0
    while True:
        sim.step()
        k += 1
        sat |= sim.physics.saturated
        contacts += [(sim.t - t0, la, lb, depth) for la, lb, depth, _ in sim.contacts]
        done = goal.code is not None
        if done and np.isnan(finished_at):
            finished_at = sim.t - t0
        last = (done and (goal.code != tj.SUCCESSFUL or sim.t >= stop_at - 1e-9)) or sim.t >= stop_at - 1e-9
        if k % record_every == 0 or last:
            record()
            sat[:] = False
        if last:
            break
    out = {k: np.array(x) for k, x in rec.items()}
    out.update(contacts=contacts, contact_count=goal.contact_count, code=goal.code, message=goal.message,
               finished_at=finished_at, ee=np.array([MODEL.fk(x) for x in out["q"]]))
    return out


def batched(sim, t, p, v, a, settle_time, record_every, **kw):
    r = execute_trajectory(NAMES, t, p, v, a, settle_time=settle_time, record_every=record_every, simulator=sim, **kw)
    out = {k: getattr(r, k) for k in FIELDS}
    out.update(contacts=r.contacts, contact_count=r.contact_count, code=r.error_code, message=r.error_string,
               finished_at=r.finished_at, ee=r.ee)
    return out


def assert_same(a, b):
    assert a["code"] == b["code"] and a["message"] == b["message"]
    for k in FIELDS:
        assert a[k].shape == b[k].shape, k
        assert np.array_equal(a[k], b[k]), f"{k} differs by {np.max(np.abs(a[k].astype(float) - b[k])):.3g}"
    assert a["contacts"] == b["contacts"] and a["contact_count"] == b["contact_count"]
    assert a["finished_at"] == b["finished_at"] or (np.isnan(a["finished_at"]) and np.isnan(b["finished_at"]))
    # the end effector: the compiled chain's KDL FK against the model's (the same solver, a rebuilt chain)
    np.testing.assert_allclose(a["ee"], b["ee"], rtol=0, atol=1e-12)


def _goal():
    return position_ik(MODEL, CFG.named_states["thesis_goal_reached"], CFG.goal_position, weights=[0, 0] + [1] * 7)


def _plans():
    """name -> (arrays, executor kwargs, what the run must show)."""
    free = min_jerk(START, _goal(), 5.0, 26)
    tight = [JointToleranceSpec(name=j, position=2e-5) for j in NAMES]
    above = START.copy()
    above[1] = -0.967
    into = position_ik(MODEL, above, MODEL.fk(above) - [0, 0, 0.35], weights=[0, 0] + [1] * 7)
    fast_y = START.copy()
    fast_y[1] += 0.4        # the y axis: 0.4 m in 0.8 s, within its velocity limit, beyond its effort
    loose_y = [JointToleranceSpec(name=NAMES[1], position=-1.0)]     # its path tolerance removed
    return {
        "success": (free, {"settle_time": 0.3}, lambda r: r["code"] == tj.SUCCESSFUL),
        "path_violation": (free, {"settle_time": 0.3, "path_tolerance": tight},
                           lambda r: r["code"] == tj.PATH_TOLERANCE_VIOLATED and r["t"][-1] < 5.0),
        "goal_violation": (free, {"settle_time": 0.0, "goal_time_tolerance": 0.05,
                                  "goal_tolerance": [JointToleranceSpec(name=NAMES[3], position=1e-9)]},
                           lambda r: r["code"] == tj.GOAL_TOLERANCE_VIOLATED),
        "contact": (min_jerk(above, into, 3.0, 16), {"settle_time": 0.2}, lambda r: r["contact_count"] > 0),
        "saturation": (min_jerk(START, fast_y, 0.8, 9), {"settle_time": 0.3, "path_tolerance": loose_y},
                       lambda r: r["torque_saturated"][:, 1].sum() > 3 and r["t"][-1] > 1.0),
    }


PLANS = _plans()


def _kw_stepwise(kw):
    return {k: tuple(v) if isinstance(v, list) else v for k, v in kw.items()}


@pytest.mark.parametrize("fast", [True, False] if simmod.compiled_available() else [False])
@pytest.mark.parametrize("name", sorted(PLANS))
def test_batched_records_equal_stepping_one_at_a_time(name, fast):
    (t, p, v, a), kw, shows = PLANS[name]
    every = 7       # rows at multiples of 7 steps, the last step and a failure's step
    sims = [simmod.Simulator(model=MODEL, fast=fast) for _ in range(2)]
    try:
        ref = stepwise(sims[0], t, p, v, a, record_every=every, **_kw_stepwise(kw))
        got = batched(sims[1], t, p, v, a, record_every=every, **kw)
    finally:
        for s in sims:
            s.close()
    assert shows(ref), (name, ref["code"], ref["message"])
    assert_same(got, ref)


def test_the_dynamic_checks_counts_are_the_same():
    """The validator's dynamic check reads the batched records: its counts of saturated records, contact steps
    and tracking samples over the path tolerance equal those of the step-by-step records."""
    path_tol = controller_tolerances(MODEL).path[0]
    for name in ("contact", "saturation"):
        (t, p, v, a), kw, _ = PLANS[name]
        sims = [simmod.Simulator(model=MODEL) for _ in range(2)]
        try:
            ref = stepwise(sims[0], t, p, v, a, record_every=10, **_kw_stepwise(kw))
            got = batched(sims[1], t, p, v, a, record_every=10, **kw)
        finally:
            for s in sims:
                s.close()
        bound = np.where(path_tol > 0, path_tol, np.inf)
        for r in (ref, got):
            r["counts"] = (r["torque_saturated"].sum(axis=0).tolist(), len(r["contacts"]),
                           (np.abs(r["q"] - r["q_des"]) > bound).sum(axis=0).tolist())
        assert got["counts"] == ref["counts"]
        assert sum(ref["counts"][0]) + ref["counts"][1] > 0


@pytest.mark.skipif(not simmod.compiled_available(), reason="agsim_sim._loop not built")
def test_c_api_and_python_functions_step_alike():
    """pybullet's C API (the GIL released) against its Python functions: the same commands, the same records."""
    (t, p, v, a), kw, _ = PLANS["contact"]
    out = []
    for capi in (True, False):
        sim = simmod.Simulator(model=MODEL, pybullet_capi=capi)
        try:
            assert sim.capi is capi
            out.append(batched(sim, t, p, v, a, record_every=1, **kw))
        finally:
            sim.close()
    assert_same(out[0], out[1])


def test_pooled_world_steps_as_a_new_one():
    """A pooled pybullet world, after a run that touched the tank, gives the records of a new world."""
    (t, p, v, a), kw, _ = PLANS["contact"]
    (tf, pf, vf, af), kwf, _ = PLANS["success"]
    new = simmod.Simulator(model=MODEL)
    try:
        ref = batched(new, tf, pf, vf, af, record_every=1, **kwf)
    finally:
        new.close()
    first = simmod.Simulator(model=MODEL, pooled=True)
    client = first.physics.client
    batched(first, t, p, v, a, record_every=1, **kw)
    first.close()
    with pytest.raises(RuntimeError, match="closed"):
        first.step()
    again = simmod.Simulator(model=MODEL, pooled=True)
    try:
        assert again.physics.client == client     # the same world, restored
        assert_same(batched(again, tf, pf, vf, af, record_every=1, **kwf), ref)
    finally:
        again.close()


def test_segment_arrays_across_the_blocks():
    """Trajectory.segment_arrays over the head, the tail and across their border equals the slices of the whole."""
    t, p, v, a = min_jerk(START, _goal(), 4.0, 40)
    sim = simmod.Simulator(model=MODEL, fast=False)
    try:
        sim.reset(START)
        sim.controller.command(tj.JointTrajectory.from_arrays(NAMES, t, p, v, a), sim.t, sim.q)
        sim.step(1500)
        t2, p2, v2, a2 = min_jerk(sim.q, START, 3.0, 30)
        sim.controller.command(tj.JointTrajectory.from_arrays(NAMES, t2, p2, v2, a2, stamp=sim.t + 0.25), sim.t, sim.q)
        traj = sim.controller.traj
    finally:
        sim.close()
    m, whole = len(traj), traj.coefs
    assert whole.shape[0] == m
    for i0, i1 in ((0, 3), (m - 5, m), (0, m), (1, m - 1)):
        st, en, c, p1 = traj.segment_arrays(i0, i1)
        np.testing.assert_array_equal(st, traj.starts[i0:i1])
        np.testing.assert_array_equal(en, traj.ends[i0:i1])
        np.testing.assert_array_equal(c, whole[i0:i1])
        T = np.maximum(en - st, 0.0)[:, None, None] ** np.arange(6)     # the polynomial at each segment's end
        np.testing.assert_allclose(p1, (c * T).sum(axis=2), rtol=0, atol=1e-9)
    with pytest.raises(ValueError, match="empty"):
        traj.segment_arrays(4, 4)
