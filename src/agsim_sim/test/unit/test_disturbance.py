"""Body wrenches (gazebo_msgs/ApplyBodyWrench semantics): timing, and the static deflection of the
PD-held arm against the closed form  q - q_hold = K_p^-1 J^T w  (gravity compensated exactly, so the
only static torques are the gains' and the wrench's)."""
import numpy as np
import pytest

from agsim_description import load_model
from agsim_sim.physics import make_wrench
from agsim_sim.sim import Simulator

MODEL = load_model()
CFG = MODEL.config
# the thesis start lies on the x and joint_s limits (where the limit stops would hold the arm): held
# away from them here
START = CFG.named_states["thesis_start"] + np.array([0.75, 0, -0.3, 0, 0, 0, 0, 0, 0])
KP = np.array([CFG.controller["gains"][j]["p"] for j in CFG.joint_names])

MS = 1_000_000


@pytest.fixture(scope="module")
def sim():
    s = Simulator(model=MODEL)
    yield s
    s.close()


def held_deflection(sim, force, torque=(0, 0, 0), point=(0, 0, 0), frame=None, seconds=6.0):
    sim.physics.clear_wrenches()
    sim.reset(START)
    tip = sim.physics.link_index["xystagelink_t"]
    sim.physics.add_wrench(make_wrench(tip, force, torque, point, sim.t_ns, sim.dt_ns, frame=frame))
    sim.step(int(seconds / sim.dt))
    q = sim.q.copy()
    sim.step(200)
    assert np.max(np.abs(sim.q - q)) < 1e-6, "not static yet"
    sim.physics.clear_wrenches()
    return q - START


def closed_form(force, torque=(0, 0, 0), point=(0, 0, 0)):
    f = np.asarray(force, float)
    w = np.concatenate([f, np.asarray(torque, float) + np.cross(point, f)])
    return MODEL.jacobian_full(START).T @ w / KP


def test_constant_push_static_deflection(sim):
    F = [-2.0, 1.5, 1.0]
    d = held_deflection(sim, F)
    ref = closed_form(F)
    # gantry axes: prismatic along x, y, so J^T F = (Fx, Fy) exactly at any arm configuration
    np.testing.assert_allclose(d[:2], [-2.0 / KP[0], 1.5 / KP[1]], rtol=0.01)
    # arm joints: linear to the first order (0.02 rad deflections)
    assert np.linalg.norm(d - ref) < 0.05 * np.linalg.norm(ref), (d, ref)


def test_reference_point_adds_torque(sim):
    """A force at reference point r acts as the force at the origin plus r x F (and a pure torque
    applied through WORLD_FRAME turns the joints the closed form says: no centre-of-mass frame mix-up)."""
    F, r = [0.0, 1.0, 0.0], [0.05, 0.0, 0.0]
    d = held_deflection(sim, F, point=r)
    ref, plain = closed_form(F, point=r), closed_form(F)
    assert np.linalg.norm(ref - plain) > 0.2 * np.linalg.norm(ref)        # r matters here
    assert np.linalg.norm(d - ref) < 0.05 * np.linalg.norm(ref), (d, ref)
    tq = [0.0, 0.0, 0.02]
    d = held_deflection(sim, [0, 0, 0], torque=tq)
    ref = closed_form([0, 0, 0], torque=tq)
    assert np.linalg.norm(d - ref) < 0.05 * np.linalg.norm(ref), (d, ref)


def test_wrench_in_link_frame(sim):
    """reference_frame = the tool link: the wrench is rotated by the link's URDF frame orientation."""
    tip = sim.physics.link_index["xystagelink_t"]
    sim.reset(START)
    R = sim.physics.link_pose(tip)[1]
    F_local = R.T @ [-1.0, 0.75, 0.5]
    d = held_deflection(sim, F_local, frame=tip)
    ref = closed_form(R @ F_local)
    assert np.linalg.norm(d - ref) < 0.05 * np.linalg.norm(ref), (d, ref)


def count_steps(sim, w, steps):
    sim.physics.clear_wrenches()
    sim.physics.add_wrench(w)
    n = 0
    for _ in range(steps):
        sim.step()
        n += bool(sim.physics.applied_wrenches)
    return n


def test_timing_semantics(sim):
    sim.reset(START)
    dt = sim.dt_ns
    assert make_wrench(0, [1, 0, 0], [0, 0, 0], [0, 0, 0], sim.t_ns, dt, duration_ns=0) is None   # 0: nothing
    # a start in the past: as soon as possible, for the duration
    w = make_wrench(9, [1, 0, 0], [0, 0, 0], [0, 0, 0], sim.t_ns, dt, start_ns=sim.t_ns - 500 * MS, duration_ns=5 * MS)
    assert w.start_ns == sim.t_ns
    assert count_steps(sim, w, 20) == 5
    # shorter than a step: one step
    w = make_wrench(9, [1, 0, 0], [0, 0, 0], [0, 0, 0], sim.t_ns, dt, duration_ns=dt // 10)
    assert count_steps(sim, w, 20) == 1
    # a future start: waits for it
    w = make_wrench(9, [1, 0, 0], [0, 0, 0], [0, 0, 0], sim.t_ns, dt, start_ns=sim.t_ns + 10 * MS, duration_ns=3 * MS)
    assert count_steps(sim, w, 9) == 0
    assert count_steps(sim, w, 20) == 3
    assert sim.physics.wrenches == []          # expired ones are dropped
    # duration < 0: until cleared
    w = make_wrench(9, [1, 0, 0], [0, 0, 0], [0, 0, 0], sim.t_ns, dt, duration_ns=-1)
    assert count_steps(sim, w, 50) == 50
    assert sim.physics.clear_wrenches(link=9) == 1
    sim.step()
    assert not sim.physics.applied_wrenches


@pytest.mark.parametrize("bad", [[np.nan, 0, 0], [0, np.inf, 0]])
def test_non_finite_refused(bad):
    with pytest.raises(ValueError, match="finite"):
        make_wrench(0, bad, [0, 0, 0], [0, 0, 0], 0, MS)
