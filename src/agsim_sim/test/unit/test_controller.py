"""JTC semantics on a pure double integrator (no physics): tolerances, results, holding."""
import numpy as np
import pytest

from agsim_motion import trajectory as tj
from agsim_sim.controller import Goal, JointToleranceSpec, JointTrajectoryController
from agsim_motion.trajectory import JointTrajectory, TrajectoryPoint

NAMES = ["a", "b"]
CFG = {"gains": {"a": {"p": 400.0, "d": 40.0}, "b": {"p": 400.0, "d": 40.0}},
       "constraints": {"goal_time": 0.5, "stopped_velocity_tolerance": 0.05,
                       "a": {"trajectory": 0.1, "goal": 0.01}, "b": {"trajectory": 0.1, "goal": 0.01}}}


class Plant:
    """Unit-mass double integrators driven by the controller at 1 kHz."""

    def __init__(self, ctrl, q0=(0.0, 0.0)):
        self.c, self.q, self.qd, self.t = ctrl, np.array(q0, float), np.zeros(2), 0.0
        ctrl.start(0.0, self.q)
        self.blocked = False

    def run(self, seconds, dt=0.001):
        for _ in range(int(round(seconds / dt))):
            u = self.c.update(self.t, self.q, self.qd)
            if not self.blocked:
                self.qd = self.qd + dt * u
                self.q = self.q + dt * self.qd
            self.t += dt


def done_recorder():
    seen = []
    return seen, (lambda g, code, msg: seen.append((code, msg)))


def traj(*points, names=NAMES, stamp=0.0):
    return JointTrajectory(names, [TrajectoryPoint(*p) for p in points], stamp)


def test_goal_succeeds_after_settling():
    c = JointTrajectoryController(NAMES, CFG)
    plant = Plant(c)
    seen, cb = done_recorder()
    c.command(traj((1.0, [0.3, -0.2], [0, 0], [0, 0])), 0.0, plant.q, Goal(on_done=cb))
    plant.run(1.6)
    assert seen and seen[0][0] == tj.SUCCESSFUL
    np.testing.assert_allclose(plant.q, [0.3, -0.2], atol=0.01)
    assert c.goal is None


def test_path_violation_aborts_and_holds_when_asked():
    c = JointTrajectoryController(NAMES, CFG, stop_on_path_violation=True)
    plant = Plant(c)
    plant.blocked = True   # the robot cannot move: the error grows
    seen, cb = done_recorder()
    c.command(traj((1.0, [0.5, 0.0])), 0.0, plant.q, Goal(on_done=cb))
    plant.run(0.5)
    assert seen[0][0] == tj.PATH_TOLERANCE_VIOLATED
    assert "a position error" in seen[0][1] and "stopped" in seen[0][1]
    np.testing.assert_allclose(c.q_des, [0.0, 0.0])   # holds where it was


def test_path_violation_aborts_and_continues_by_default():
    c = JointTrajectoryController(NAMES, CFG)
    plant = Plant(c)
    plant.blocked = True
    seen, cb = done_recorder()
    c.command(traj((1.0, [0.5, 0.0])), 0.0, plant.q, Goal(on_done=cb))
    plant.run(0.9)
    assert seen[0][0] == tj.PATH_TOLERANCE_VIOLATED
    assert c.q_des[0] > 0.3   # still following the trajectory (reference behaviour)


def test_goal_time_violation_and_override():
    c = JointTrajectoryController(NAMES, CFG)
    plant = Plant(c)
    seen, cb = done_recorder()
    # too-tight goal tolerance from the goal, path tolerance removed (-1)
    g = Goal([JointToleranceSpec("a", -1.0), JointToleranceSpec("b", -1.0)],
             [JointToleranceSpec("a", 1e-9)], 0.2, cb)
    c.command(traj((0.2, [0.5, 0.0])), 0.0, plant.q, g)
    plant.run(1.0)
    assert seen[0][0] == tj.GOAL_TOLERANCE_VIOLATED and "a position error" in seen[0][1]


def test_invalid_goal_keeps_holding():
    c = JointTrajectoryController(NAMES, CFG)
    plant = Plant(c, (0.1, 0.1))
    for bad, code in ((traj((1.0, [float("nan"), 0.0])), tj.INVALID_GOAL),
                      (traj((1.0, [0.0, 0.0]), names=["a", "x"]), tj.INVALID_JOINTS)):
        try:
            c.command(bad, plant.t, plant.q, Goal())
            raise AssertionError("accepted")
        except tj.TrajectoryError as e:
            assert e.code == code
    try:
        c.command(traj((1.0, [0.0, 0.0])), plant.t, plant.q, Goal([JointToleranceSpec("zz", 1.0)]))
        raise AssertionError("accepted")
    except tj.TrajectoryError as e:
        assert e.code == tj.INVALID_JOINTS and "path_tolerance[0].name" in e.message
    plant.run(0.2)
    np.testing.assert_allclose(plant.q, [0.1, 0.1], atol=1e-9)


def test_empty_trajectory_stops_and_preempts():
    c = JointTrajectoryController(NAMES, CFG)
    plant = Plant(c)
    seen, cb = done_recorder()
    g = Goal(on_done=cb)
    c.command(traj((2.0, [0.5, 0.5])), 0.0, plant.q, g)
    plant.run(1.0)
    c.command(traj(), plant.t, plant.q)
    assert g.preempted and seen
    q_stop = plant.q.copy()
    plant.run(0.5)
    np.testing.assert_allclose(c.q_des, q_stop)


def test_goal_time_zero_aborts_at_the_end():
    cfg = {**CFG, "constraints": {**CFG["constraints"], "goal_time": 0.0}}
    c = JointTrajectoryController(NAMES, cfg)
    plant = Plant(c)
    plant.blocked = True
    seen, cb = done_recorder()
    g = Goal([JointToleranceSpec("a", -1.0), JointToleranceSpec("b", -1.0)], [], 0.0, cb)
    c.command(traj((0.1, [0.5, 0.0])), 0.0, plant.q, g)
    plant.run(0.1)
    assert not seen
    plant.run(0.002)
    assert seen and seen[0][0] == tj.GOAL_TOLERANCE_VIOLATED and c.goal is None   # no goal stays active


def _goal_end(goal_time_tolerance, config_goal_time=0.5):
    """Time after the last point at which a blocked robot's goal aborts."""
    cfg = {**CFG, "constraints": {**CFG["constraints"], "goal_time": config_goal_time}}
    c = JointTrajectoryController(NAMES, cfg)
    plant = Plant(c)
    plant.blocked = True
    seen, cb = done_recorder()
    c.command(traj((0.1, [0.5, 0.0])), 0.0, plant.q,
              Goal([JointToleranceSpec("a", -1.0), JointToleranceSpec("b", -1.0)], [], goal_time_tolerance, cb))
    while not seen:
        plant.run(0.001)
    assert seen[0][0] == tj.GOAL_TOLERANCE_VIOLATED
    return plant.t - 0.1


def test_goal_time_tolerance_as_the_peer_reads_it():
    assert _goal_end(0.0) == pytest.approx(0.5, abs=0.0015)     # 0 keeps constraints/goal_time
    assert _goal_end(0.2) == pytest.approx(0.2, abs=0.0015)     # > 0 replaces it
    assert _goal_end(-1.0) == pytest.approx(0.0, abs=0.0015)    # < 0 means 0


def test_empty_goal_with_the_right_joints_stops_and_succeeds():
    c = JointTrajectoryController(NAMES, CFG)
    plant = Plant(c)
    g1seen, cb1 = done_recorder()
    g1 = Goal(on_done=cb1)
    c.command(traj((2.0, [0.5, 0.5])), 0.0, plant.q, g1)
    plant.run(1.0)
    seen, cb = done_recorder()
    c.command(traj(names=["b", "a"]), plant.t, plant.q, Goal(on_done=cb))
    assert g1.preempted and g1seen
    plant.run(0.002)
    assert seen and seen[0][0] == tj.SUCCESSFUL
    for names in (["a"], [], ["a", "x"]):
        with pytest.raises(tj.TrajectoryError) as e:
            c.command(traj(names=names), plant.t, plant.q, Goal())
        assert e.value.code == tj.INVALID_JOINTS


def test_partial_goal_only_when_allowed():
    partial = traj((0.5, [0.3]), names=["b"])
    c = JointTrajectoryController(NAMES, CFG)
    plant = Plant(c, (0.1, 0.0))
    with pytest.raises(tj.TrajectoryError) as e:
        c.command(partial, 0.0, plant.q, Goal())
    assert e.value.code == tj.INVALID_JOINTS and "missing joint(s) a" in e.value.message
    c = JointTrajectoryController(NAMES, {**CFG, "allow_partial_joints_goal": True})
    plant = Plant(c, (0.1, 0.0))
    seen, cb = done_recorder()
    c.command(partial, 0.0, plant.q, Goal(on_done=cb))
    plant.run(1.5)
    assert seen and seen[0][0] == tj.SUCCESSFUL
    np.testing.assert_allclose(plant.q, [0.1, 0.3], atol=0.01)


def test_partially_old_goal_is_accepted_with_old_points_dropped():
    c = JointTrajectoryController(NAMES, CFG)
    plant = Plant(c)
    plant.run(1.0)
    seen, cb = done_recorder()
    # past by a negative time_from_start
    dropped = c.command(traj((-0.1, [0.4, 0.4]), (0.5, [0.2, 0.2])), plant.t, plant.q, Goal(on_done=cb))
    assert dropped == 1 and "dropped the first 1 of 2" in c.last_warning
    # past by the stamp
    dropped = c.command(traj((0.2, [0.4, 0.4]), (0.9, [0.1, 0.1]), stamp=plant.t - 0.5), plant.t, plant.q,
                        Goal(on_done=cb))
    assert dropped == 1
    plant.run(1.5)
    assert seen[-1][0] == tj.SUCCESSFUL
    np.testing.assert_allclose(plant.q, [0.1, 0.1], atol=0.01)


def test_stop_trajectory_duration_ramps_to_rest_from_the_desired_state():
    c = JointTrajectoryController(NAMES, {**CFG, "stop_trajectory_duration": 0.2})
    plant = Plant(c)
    c.command(traj((2.0, [0.5, 0.5], [0, 0], [0, 0])), 0.0, plant.q)
    plant.run(1.0)
    p, v = c.q_des.copy(), c.qd_des.copy()
    assert (v > 0.1).all()
    c.command(traj(), plant.t, plant.q)
    q1, v1, _ = c.desired(plant.t)
    np.testing.assert_allclose(q1, p, atol=1e-3)                 # continuous position and velocity
    np.testing.assert_allclose(v1, v, atol=1e-2)
    q2, v2, _ = c.desired(plant.t + 0.2)
    np.testing.assert_allclose(v2, 0.0)
    np.testing.assert_allclose(q2, q1 + 5.0 * v1 * 0.2 / 8.0, atol=1e-9)
    # 0 (the default) holds the measured position at once
    c = JointTrajectoryController(NAMES, CFG)
    plant = Plant(c)
    c.command(traj((2.0, [0.5, 0.5], [0, 0], [0, 0])), 0.0, plant.q)
    plant.run(1.0)
    c.command(traj(), plant.t, plant.q)
    q, v, _ = c.desired(plant.t + 0.1)
    np.testing.assert_allclose(q, plant.q)
    np.testing.assert_allclose(v, 0.0)


def test_query_state_samples_the_trajectory():
    c = JointTrajectoryController(NAMES, CFG)
    plant = Plant(c)
    c.command(traj((1.0, [0.5, 0.5])), 0.0, plant.q)
    p, v, a = c.query(0.5)
    np.testing.assert_allclose(p[0], [0.25, 0.25])
    np.testing.assert_allclose(v[0], [0.5, 0.5])
    with pytest.raises(ValueError):
        c.query(-1.0)


def test_future_stamp_waits_then_runs():
    c = JointTrajectoryController(NAMES, CFG)
    plant = Plant(c)
    seen, cb = done_recorder()
    c.command(traj((0.5, [0.2, 0.2], [0, 0], [0, 0]), stamp=1.0), 0.0, plant.q, Goal(on_done=cb))
    plant.run(0.9)
    np.testing.assert_allclose(plant.q, [0.0, 0.0], atol=1e-9)
    plant.run(1.5)
    assert seen and seen[0][0] == tj.SUCCESSFUL
    np.testing.assert_allclose(plant.q, [0.2, 0.2], atol=0.01)


def test_new_goal_preempts_and_bridges():
    c = JointTrajectoryController(NAMES, CFG)
    plant = Plant(c)
    seen1, cb1 = done_recorder()
    seen2, cb2 = done_recorder()
    g1 = Goal(on_done=cb1)
    c.command(traj((2.0, [0.5, 0.5], [0, 0], [0, 0])), 0.0, plant.q, g1)
    plant.run(1.0)
    before = c.q_des.copy()
    c.command(traj((1.0, [0.0, 0.0], [0, 0], [0, 0]), names=["b", "a"]), plant.t, plant.q, Goal(on_done=cb2))
    assert g1.preempted and seen1
    q_des, _, _ = c.traj.sample(plant.t)
    np.testing.assert_allclose(q_des, before, atol=1e-3)    # continuous: the bridge starts at the desired state
    plant.run(2.0)
    assert seen2 and seen2[0][0] == tj.SUCCESSFUL


def test_partial_goal_in_the_future():
    """peer (partial test): executeParitalActionTrajInFuture: the named joint waits for the stamp, the other
    keeps its trajectory."""
    c = JointTrajectoryController(NAMES, {**CFG, "allow_partial_joints_goal": True})
    plant = Plant(c, (0.1, 0.0))
    seen, cb = done_recorder()
    c.command(traj((0.5, [0.3], [0.0]), names=["b"], stamp=1.0), 0.0, plant.q, Goal(on_done=cb))
    plant.run(0.9)
    np.testing.assert_allclose(plant.q, [0.1, 0.0], atol=1e-6)
    plant.run(2.0)
    assert seen and seen[0][0] == tj.SUCCESSFUL
    np.testing.assert_allclose(plant.q, [0.1, 0.3], atol=0.01)
