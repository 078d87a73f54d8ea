"""Physics: gravity-compensated hold, torque clamp, contacts, offline executor."""
import numpy as np
import pybullet as pb
import pytest

from agsim_description import load_model
from agsim_motion import trajectory as tj
from agsim_sim.execute import execute_trajectory, min_jerk, position_ik
from agsim_sim.sim import Simulator

MODEL = load_model()
CFG = MODEL.config
START = CFG.named_states["thesis_start"]


@pytest.fixture
def sim():
    s = Simulator(model=MODEL)
    yield s
    s.close()


def test_gravity_compensated_hold(sim):
    sim.reset(START)
    sim.step(2000)
    assert np.max(np.abs(sim.q - START)) < 1e-4


def test_without_compensation_the_arm_sags(sim):
    sim.gravity_comp_enabled = False
    sim.reset(START)
    sim.step(2000)
    assert np.max(np.abs(sim.q - START)) > 0.02


def test_gravity_off_holds_without_compensation(sim):
    sim.gravity_comp_enabled = False
    sim.set_gravity(False)
    sim.reset(START)
    sim.step(1000)
    assert np.max(np.abs(sim.q - START)) < 1e-6


def test_torque_clamp(sim):
    sim.reset(START)
    tau = np.array([1e5] * 9)
    applied = sim.physics.apply(tau)
    np.testing.assert_allclose(applied, sim.physics.effort_limit)
    assert sim.physics.saturated.all()
    np.testing.assert_allclose(sim.physics.effort_limit, MODEL.effort_limit)


def test_no_contacts_at_start_and_contact_in_tank_wall(sim):
    sim.reset(START)
    pb.performCollisionDetection(physicsClientId=sim.physics.client)
    assert sim.physics.contacts() == []
    q_above = START.copy()
    q_above[1] = -0.967    # end effector above the tank's y_min wall
    q_in = position_ik(MODEL, q_above, MODEL.fk(q_above) - [0, 0, 0.35], weights=[0, 0] + [1] * 7)
    sim.physics.reset(q_in)
    pb.performCollisionDetection(physicsClientId=sim.physics.client)
    cs = sim.physics.contacts()
    assert cs and all(b == "tank" for _, b, _, _ in cs)


def test_self_contact_detected_and_allowed_pairs_filtered(sim):
    # the wrist folded back onto the arm's base (a pair that collision.yaml does not allow)
    sim.physics.reset([0.25, -0.25, 0.58, -1.554, 0.101, 2.327, 0.939, -1.434, -0.078])
    pb.performCollisionDetection(physicsClientId=sim.physics.client)
    pairs = {frozenset((a, b)) for a, b, _, _ in sim.physics.contacts()}
    assert frozenset(("xystagesia10dbase_link", "xystagelink_r")) in pairs
    assert not any(CFG.is_allowed(*tuple(p)) for p in pairs)


@pytest.mark.parametrize("gravity", [True, False])
def test_execute_thesis_trajectory(gravity):
    goal_q = position_ik(MODEL, CFG.named_states["thesis_goal_reached"], CFG.goal_position,
                         weights=[0, 0] + [1] * 7)
    t, p, v, a = min_jerk(START, goal_q, 5.0, 26)
    r = execute_trajectory(CFG.joint_names, t, p, v, a, gravity=gravity, settle_time=1.0)
    assert r.success, r.error_string
    assert np.linalg.norm(r.ee[-1] - CFG.goal_position) < 0.005
    assert r.contact_count == 0 and not r.torque_saturated.any()
    assert r.t.shape[0] == r.q.shape[0] == r.ee.shape[0]


def test_execute_reports_tank_contact():
    above = START.copy()
    above[1] = -0.967
    into = position_ik(MODEL, above, MODEL.fk(above) - [0, 0, 0.35], weights=[0, 0] + [1] * 7)
    t, p, v, a = min_jerk(above, into, 3.0, 16)
    r = execute_trajectory(CFG.joint_names, t, p, v, a, settle_time=0.5)
    assert r.contact_count > 0 and r.contacts
    assert {b for _, _, b, _ in r.contacts} == {"tank"}
    assert {a for _, a, _, _ in r.contacts} <= {"xystagelink_r", "xystagelink_b", "xystagelink_t"}
    assert not r.success


def test_execute_refuses_bad_input():
    r = execute_trajectory(CFG.joint_names, [0.0, 1.0], [START, START + 10.0])
    assert r.error_code == tj.INVALID_GOAL and "outside its limits" in r.error_string
    assert r.q.shape == (0, 9)
