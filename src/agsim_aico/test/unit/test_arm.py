"""Arm-gantry experiments 1, 2, 4, 5 (T = 100, h = 0.1 s) meet what the thesis reports, plus warm starts,
joint limits and closed-loop execution."""
import numpy as np
import pytest

from agsim_aico import AICO, feedback_law, rollout
from agsim_aico import arm
from agsim_aico.experiments import definitions as d

GOAL = np.array([2.73, -2.11, 1.55])


def ee_error(robot, X):
    return float(np.linalg.norm(robot.fk(X[-1]) - GOAL))


def test_exp1_reaches_goal_with_decreasing_cost(robot, run):
    prob, res = run("exp1", robot)
    assert res.converged, res.reason
    assert ee_error(robot, res.trajectory) < 5e-3
    c = np.array(res.cost_history)
    assert np.all(np.diff(c) <= 1e-9 * c[:-1])  # non-increasing sweep by sweep
    assert res.violations["velocity_limit"] == 0.0
    assert res.violations["state_bounds"] == 0.0
    assert np.allclose(res.trajectory[0], prob.x0)


def test_exp2_moves_gantry_less(robot, run):
    _, r1 = run("exp1", robot)
    _, r2 = run("exp2", robot)
    assert r2.converged, r2.reason
    g1 = np.abs(r1.trajectory[-1, :2] - r1.trajectory[0, :2]).sum()
    g2 = np.abs(r2.trajectory[-1, :2] - r2.trajectory[0, :2]).sum()
    assert g2 < 0.8 * g1
    a1 = np.abs(r1.trajectory[-1, 2:] - r1.trajectory[0, 2:]).sum()
    a2 = np.abs(r2.trajectory[-1, 2:] - r2.trajectory[0, 2:]).sum()
    assert a2 > a1  # the arm moves more
    assert ee_error(robot, r2.trajectory) < 0.02


def test_exp4_exp5_tracking(robot):
    for shape in ("sinusoid", "ellipse"):
        prob, res, ref = d.arm_track(robot, shape)
        assert res.converged, (shape, res.reason)
        P = arm.EndEffectorPosition(robot).evaluate(res.trajectory, np.arange(len(ref)))[0]
        err = np.linalg.norm(P - ref, axis=1)
        assert err.max() < 0.01 and np.sqrt(np.mean(err ** 2)) < 4e-3, (shape, err.max(), np.sqrt(np.mean(err ** 2)))
        assert res.violations["velocity_limit"] == 0.0
        assert ref[:, 2].min() > arm.TANK_HI[2] + 0.1  # above the tank


def test_closed_loop_feedback_law_reaches_goal(robot, run):
    prob, res = run("exp1", robot)
    law = feedback_law(prob, res)
    X, U = rollout(prob.model, prob.x0, law)
    assert ee_error(robot, X) < 5e-3
    # perturbed start: the feedback law still brings the end effector to the goal
    X2, _ = rollout(prob.model, prob.x0 + np.r_[0.05, -0.03, 0, 0.02, 0, 0, 0, 0, 0], law)
    assert ee_error(robot, X2) < 0.01


def test_warm_start_does_not_blow_up(robot, run):
    prob, res = run("exp1", robot)
    # previous solution shifted by one step (receding horizon)
    shifted = np.vstack([res.trajectory[1:], res.trajectory[-1:]])
    prob2 = arm.reach_problem(robot, GOAL, T=prob.T, h=prob.model.h, q0=shifted[0])
    r2 = AICO(prob2, **d.ARM_OPTIONS).solve(shifted)
    assert r2.cost <= prob2.cost(shifted)[0] + 1e-9
    assert ee_error(robot, r2.trajectory) < 5e-3
    # an RRT-like straight joint-space path to a goal configuration
    q_goal = np.array(robot.config.named_states["thesis_goal_reached"])
    lin = np.linspace(prob.x0, q_goal, prob.T + 1)
    r3 = AICO(prob, **d.ARM_OPTIONS).solve(lin)
    assert r3.cost_history[0] == pytest.approx(prob.cost(lin)[0], rel=1e-12)  # compiled cost: same sum, other order
    assert r3.cost <= r3.cost_history[0]
    assert r3.converged and ee_error(robot, r3.trajectory) < 5e-3
    # a poor warm start (random joint noise) must still not end above its own cost
    noisy = lin + np.random.default_rng(0).normal(0, 0.05, lin.shape)
    noisy[0] = prob.x0
    r4 = AICO(prob, **d.ARM_OPTIONS).solve(noisy)
    assert r4.cost <= prob.cost(np.clip(noisy, robot.lower, robot.upper))[0]


def test_joint_limits_respected_and_reported(robot):
    # a goal beyond the gantry's travel (x upper limit 3.0 m): the plan must stop at the limit
    goal = np.array([4.2, -2.11, 1.55])
    prob = arm.reach_problem(robot, goal, joint_limit_precision=0.0, h=0.1)
    res = AICO(prob, **d.ARM_OPTIONS).solve()
    X = res.trajectory
    assert np.all(X >= robot.lower - 1e-12) and np.all(X <= robot.upper + 1e-12)
    assert res.violations["state_bounds"] == 0.0
    assert "raw_state_bounds" in res.violations
    assert X[:, 0].max() <= robot.upper[0] + 1e-12
