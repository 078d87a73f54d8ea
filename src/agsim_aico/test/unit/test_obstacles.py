"""Arm obstacles (SolidPrimitive box / sphere / cylinder): distances against closed forms, plans around them,
clearance as a hard requirement."""
import numpy as np
import pytest

from agsim_aico import AICO, arm
from agsim_aico.experiments import definitions as d
from agsim_aico.obstacles import BOX, CYLINDER, SPHERE, Obstacle, from_msg, signed_distance
from agsim_aico.planner import plan_reach


def test_primitive_distances_closed_forms():
    s = Obstacle(SPHERE, (0.5,), (1.0, 0.0, 0.0))
    d0, g = signed_distance(s, np.array([[3.0, 0.0, 0.0], [1.0, 0.2, 0.0]]))
    assert np.allclose(d0, [1.5, -0.3]) and np.allclose(g[0], [1, 0, 0])
    # a box 2 x 1 x 1 rotated 90 degrees about z: its long side now along y
    b = Obstacle(BOX, (2.0, 1.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)))
    d1, _ = signed_distance(b, np.array([[0.0, 1.5, 0.0], [1.5, 0.0, 0.0], [1.5, 2.0, 0.0]]))
    assert np.allclose(d1, [0.5, 1.0, np.hypot(1.0, 1.0)])
    c = Obstacle(CYLINDER, (1.0, 0.1), (0.0, 0.0, 1.0))   # SolidPrimitive: [height, radius]
    d2, g2 = signed_distance(c, np.array([[0.5, 0.0, 1.0], [0.0, 0.0, 2.0], [0.4, 0.0, 1.8], [0.05, 0.0, 1.0]]))
    assert np.allclose(d2, [0.4, 0.5, np.hypot(0.3, 0.3), -0.05])
    assert np.allclose(g2[0], [1, 0, 0]) and np.allclose(g2[1], [0, 0, 1])
    P = np.random.default_rng(0).normal(size=(20, 3))
    for ob in (s, b, c):  # gradients by central differences
        dd, gg = signed_distance(ob, P)
        for k in range(3):
            e = np.zeros(3)
            e[k] = 1e-6
            fd = (signed_distance(ob, P + e)[0] - signed_distance(ob, P - e)[0]) / 2e-6
            assert np.allclose(fd, gg[:, k], atol=1e-5)
    with pytest.raises(ValueError, match="dimensions"):
        Obstacle(CYLINDER, (1.0,), (0, 0, 0))
    with pytest.raises(ValueError, match="type"):
        Obstacle(4, (1.0,), (0, 0, 0))


def test_from_solid_primitive_message():
    class NS:
        def __init__(self, **kw):
            self.__dict__.update(kw)
    prim = NS(type=3, dimensions=[0.8, 0.05])
    pose = NS(position=NS(x=1.9, y=-2.05, z=1.6), orientation=NS(x=0.0, y=0.0, z=0.0, w=0.0))
    ob = from_msg(prim, pose, "wave_probe")
    assert ob.kind == "cylinder" and ob.orientation == (0.0, 0.0, 0.0, 1.0)
    assert ob.dimensions == (0.8, 0.05) and ob.type == CYLINDER    # SolidPrimitive's [height, radius], kept


def test_collision_task_jacobian_by_finite_differences(robot):
    ob = Obstacle(SPHERE, (0.15,), (1.3, -2.0, 1.7))
    task = arm.add_obstacles(arm.reach(robot, robot.config.goal_position), robot, [ob]).arm_collision
    task.eps = 1.0                                         # every sphere active
    q = np.array(robot.config.named_states["thesis_start"]) + 0.1
    phi, J = task(q)
    for k in range(robot.n):
        e = np.zeros(robot.n)
        e[k] = 1e-6
        fd = (task(q + e)[0] - task(q - e)[0]) / 2e-6
        assert np.allclose(fd, J[:, k], atol=1e-5)


@pytest.mark.parametrize("ob", [Obstacle(CYLINDER, (0.8, 0.05), (1.9, -2.05, 1.6), name="wave_probe"),
                                Obstacle(BOX, (0.1, 0.1, 0.8), (1.9, -2.05, 1.6), name="probe_box"),
                                Obstacle(SPHERE, (0.15,), (1.9, -2.11, 1.55), name="ball")])
def test_plan_around_an_obstacle_keeps_the_clearance(robot, ob):
    g = robot.config.goal_position
    plain = AICO(arm.reach(robot, g), **d.ARM_OPTIONS).solve()
    col = arm.reach(robot, g, obstacles=[ob]).arm_collision
    assert col.distances(plain.trajectory).min() < 0.0      # the plain plan runs through it
    plan = plan_reach(robot, g, obstacles=[ob])
    assert plan.success and plan.status == "converged", plan.message
    assert plan.checks["clearance"] >= arm.CLEARANCE and plan.checks["validator"] == "PASS"
    assert plan.final_ee_error < 5e-3


def test_goal_inside_an_obstacle_is_not_converged_collision(robot):
    g = robot.config.goal_position
    plan = plan_reach(robot, g, obstacles=[Obstacle(SPHERE, (0.1,), tuple(g))], restarts=1)
    assert not plan.success
    assert plan.status in ("not_converged", "not_reached")
    if plan.status == "not_converged":
        assert plan.message.startswith("collision")
