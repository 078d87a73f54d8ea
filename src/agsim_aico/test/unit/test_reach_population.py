"""Reaching goals a user types (issue 11): joint limits that act, stopping rules that end.

Goals are FK of random in-limit collision-free configurations (agsim_aico.population, fixed seed);
the thesis start has joint_s on its upper limit, so many of these plans ride a limit.
"""
import numpy as np
import pytest

from agsim_aico import AICO, arm, population
from agsim_aico.experiments import definitions as d
from agsim_aico.task import JointLimits

SEED, COUNT = 1, 8


@pytest.fixture(scope="module")
def goals(robot):
    return population.goals(robot, SEED, COUNT)[0]


@pytest.fixture(scope="module")
def solved(robot, goals):
    out = []
    for g in goals:
        prob = arm.reach_problem(robot, g)
        out.append((prob, AICO(prob, **d.ARM_OPTIONS).solve()))
    return out


def at_bound(robot, q, tol=1e-9):
    return (np.abs(q - robot.lower) <= tol) | (np.abs(q - robot.upper) <= tol)


def test_population_goals_are_reachable_witnesses(robot, goals):
    assert goals.shape == (COUNT, 3)
    lo, hi = np.array(population.BOX_OVER).T
    assert np.all(goals >= lo) and np.all(goals <= hi)


def test_every_goal_reached_within_limits(robot, goals, solved):
    riding = 0
    for g, (prob, res) in zip(goals, solved):
        X = res.trajectory
        err = np.linalg.norm(robot.fk(X[-1]) - g)
        assert res.converged, res.reason
        assert err < 5e-3, (g, err)
        assert np.all(X >= robot.lower) and np.all(X <= robot.upper)
        # the final clamp is a projection by at most bound_tol: it cannot move the end effector off the goal
        assert res.violations["raw_state_bounds"] <= 1e-4
        riding += bool(at_bound(robot, X[-1]).any() or at_bound(robot, X[len(X) // 2]).any())
    assert riding >= 2  # limit-riding plans are part of the set (joint_s starts on its limit)


def test_joint_limit_task_acts_at_a_clamped_point(robot):
    """At x_hat on a bound (where the solver's projection puts it) the message is not zero:
    r_j = rho * bound, R_jj = rho (3.1.53-3.1.54), so b_t is held on the bound."""
    task = JointLimits(robot.lower, robot.upper)
    q = np.array(robot.config.named_states["thesis_start"])  # joint_s and the gantry x on a limit
    phi, J = task(q)
    on = at_bound(robot, q)
    assert on.sum() >= 2
    assert np.all(phi == 0.0)
    assert np.all(np.diag(J)[on] == 1.0) and np.all(np.diag(J)[~on] == 0.0)
    assert task.active(q[None], np.array([0]))


def test_flat_cost_converges_instead_of_burning_the_budget(robot, goals, solved):
    sweeps = [res.sweeps for _, res in solved]
    assert max(sweeps) < d.ARM_OPTIONS.get("max_sweeps", 50)
    flat = [k for k, (_, res) in enumerate(solved) if res.reason.startswith("cost flat")]
    assert flat, "no solve of the set ended by the flat-cost rule"
    # the same solve without the rule: the cost stays flat but it needs more sweeps (or the whole budget)
    prob, res = solved[flat[0]]
    slow = AICO(prob, **{**d.ARM_OPTIONS, "flat_sweeps": 10 ** 6}).solve()
    assert slow.sweeps > res.sweeps
    assert slow.cost >= res.cost * (1 - 1e-2)  # the extra sweeps buy (almost) nothing


def test_a_belief_beyond_the_bounds_is_not_converged(robot):
    """Without the joint-limit task the belief leaves the bounds and the clamp moves the plan: not converged."""
    prob = arm.reach_problem(robot, np.array([4.2, -2.11, 1.55]), joint_limit_precision=0.0)
    res = AICO(prob, **d.ARM_OPTIONS).solve()
    assert res.violations["raw_state_bounds"] > 1e-4
    assert res.status == "not_converged" and "state bounds" in res.reason


def test_retimed_plans_pass_the_validator(robot, solved):
    """Every retimed plan passes agsim_sim.validate's static checks (positions on the dense spline too)."""
    from agsim_sim.validate import validate_arrays
    from agsim_aico.timing import retime_for_robot
    for prob, res in solved:
        t, V, A = retime_for_robot(robot, res.trajectory, prob.model.h)
        rep = validate_arrays(robot.joint_names, t, res.trajectory, V, A, dynamic=False)
        assert rep.verdict == "PASS", rep.reasons
