"""The compiled Simulator loop (agsim_sim._loop) against the Python reference loop (``fast=False``)."""
import numpy as np
import pytest

from agsim_description import load_model
from agsim_sim import sim as simmod
from agsim_motion import trajectory as tj
from agsim_sim.execute import execute_trajectory, min_jerk, position_ik
from agsim_sim.hardware_adapter import GravityCompensation
from agsim_sim.tolerances import JointToleranceSpec

MODEL = load_model()
CFG = MODEL.config
START = np.asarray(CFG.named_states["thesis_start"], dtype=float)
pytestmark = pytest.mark.skipif(not simmod.compiled_available(), reason="agsim_sim._loop not built")
TIGHT = 1e-9   # m or rad: the loops differ only in the order of float sums (BLAS matmul vs the C++ Horner-free sum)


def _goal():
    return position_ik(MODEL, CFG.named_states["thesis_goal_reached"], CFG.goal_position, weights=[0, 0] + [1] * 7)


def _both(t, p, v, a, **kw):
    return [execute_trajectory(CFG.joint_names, t, p, v, a, record_every=1, fast=fast, model=MODEL, **kw)
            for fast in (False, True)]


def _same(ref, fast, tol=TIGHT):
    assert fast.error_code == ref.error_code, (ref.error_string, fast.error_string)
    assert fast.q.shape == ref.q.shape
    np.testing.assert_allclose(fast.t, ref.t, rtol=0, atol=1e-12)
    for name in ("q", "qd", "q_des", "qd_des", "ee"):
        d = np.max(np.abs(getattr(fast, name) - getattr(ref, name)))
        assert d <= tol * (1e3 if name == "qd" else 1.0), f"{name} differs by {d:.2e}"
    np.testing.assert_allclose(fast.tau, ref.tau, rtol=0, atol=1e-6)
    assert fast.contact_count == ref.contact_count
    assert [c[:3] for c in fast.contacts] == [c[:3] for c in ref.contacts]
    assert fast.finished_at == pytest.approx(ref.finished_at, abs=1e-12) or np.isnan(ref.finished_at)


def test_compiled_gravity_equals_pykdl():
    """G(q) of the C++ chain (masses, centres of mass), by KDL and by the closed form, against PyKDL's
    ChainDynParam, random seeded q."""
    g_c, g_py = simmod.compiled_gravity(MODEL), GravityCompensation(MODEL)
    rng = np.random.default_rng(3)
    lo, hi = MODEL.lower, MODEL.upper
    for q in rng.uniform(np.maximum(lo, -3), np.minimum(hi, 3), (50, MODEL.n)):
        ref = g_py(q)
        assert np.abs(ref).max() > 1.0          # a real load, not zeros
        np.testing.assert_allclose(g_c(q, kdl=True), ref, rtol=0, atol=1e-12)   # the same KDL solver
        np.testing.assert_allclose(g_c(q), ref, rtol=0, atol=1e-9)    # the closed form the loop runs


@pytest.mark.parametrize("gravity", [True, False])
def test_thesis_trajectory_matches_reference(gravity):
    t, p, v, a = min_jerk(START, _goal(), 5.0, 26)
    ref, fast = _both(t, p, v, a, gravity=gravity, settle_time=1.0)
    assert ref.success and np.linalg.norm(ref.ee[-1] - CFG.goal_position) < 0.005
    _same(ref, fast)


def test_population_matches_reference():
    """Seeded random goals within the limits, with and without gravity compensation every k steps."""
    rng = np.random.default_rng(11)
    lo, hi = np.asarray(MODEL.lower), np.asarray(MODEL.upper)
    for k in range(4):
        goal = START + rng.uniform(-0.3, 0.3, MODEL.n) * np.minimum(hi - lo, 2.0)
        goal = np.clip(goal, lo + 0.05, hi - 0.05)
        t, p, v, a = min_jerk(START, goal, 2.0 + k, 8 + 2 * k)
        ref, fast = _both(t, p, v, a, settle_time=0.3, gravity_comp_every=1 + 4 * (k % 2))
        _same(ref, fast)


def test_path_violation_and_contacts_match_reference():
    """The steps handed back to Python (a path tolerance violated, contacts with the tank) end alike."""
    t, p, v, a = min_jerk(START, _goal(), 5.0, 26)
    tight = [JointToleranceSpec(name=j, position=1e-5) for j in CFG.joint_names]  # tighter than it tracks
    ref, fast = _both(t, p, v, a, settle_time=0.2, path_tolerance=tight)
    assert ref.error_code == tj.PATH_TOLERANCE_VIOLATED
    _same(ref, fast)
    above = START.copy()
    above[1] = -0.967
    into = position_ik(MODEL, above, MODEL.fk(above) - [0, 0, 0.35], weights=[0, 0] + [1] * 7)
    t, p, v, a = min_jerk(above, into, 3.0, 16)
    ref, fast = _both(t, p, v, a, settle_time=0.5)
    assert ref.contact_count > 0
    # up to the first contact the same to TIGHT; in the contact a 1e-16 difference (numpy's BLAS sums the
    # spline terms in another order) grows chaotically, as between any two BLAS builds: outcomes compared
    first = ref.contacts[0][0]
    assert fast.contacts[0][:3] == ref.contacts[0][:3]
    assert fast.contacts[0][3] == pytest.approx(ref.contacts[0][3], abs=1e-9)
    k = int(np.searchsorted(ref.t, first))
    assert k > 1000 and np.abs(fast.q[:k] - ref.q[:k]).max() <= TIGHT
    assert fast.contact_count == ref.contact_count and fast.error_code == ref.error_code
    assert {c[1:3] for c in fast.contacts} == {c[1:3] for c in ref.contacts}
    np.testing.assert_allclose(fast.ee[-1], ref.ee[-1], rtol=0, atol=0.02)


def test_fast_true_requires_the_module(monkeypatch):
    monkeypatch.setattr(simmod, "_loop", None)
    with pytest.raises(RuntimeError, match="_loop"):
        simmod.Simulator(model=MODEL, fast=True)


def test_replacement_onto_a_long_trajectory_matches_reference():
    """A 2000-point trajectory replaced mid-motion (the join keeps the running segments and references the
    new ones as a second block): the compiled loop reads windows of both blocks, never a concatenation,
    and samples as the Python loop does across the join and the block border."""
    goal = _goal()
    t, p, v, a = min_jerk(START, goal, 4.0, 2000)
    t2, p2, v2, a2 = min_jerk(goal, START, 6.0, 1500)
    out = []
    for fast in (False, True):
        sim = simmod.Simulator(model=MODEL, fast=fast)
        try:
            sim.reset(START)
            sim.controller.command(tj.JointTrajectory.from_arrays(CFG.joint_names, t, p, v, a), sim.t, sim.q)
            rec = []
            for k in range(4000):
                if k == 1500:   # replaced 0.25 s ahead: the running segments stay until then
                    new = tj.JointTrajectory.from_arrays(CFG.joint_names, t2, p2, v2, a2, stamp=sim.t + 0.25)
                    sim.controller.command(new, sim.t, sim.q)
                sim.step(1 if k % 7 else 13)
                rec.append(np.r_[sim.q, sim.controller.q_des])
            out.append(np.array(rec))
        finally:
            sim.close()
    assert np.max(np.abs(out[0][:, 9:] - START)) > 0.1   # it moved
    assert np.max(np.abs(out[1] - out[0])) <= TIGHT
