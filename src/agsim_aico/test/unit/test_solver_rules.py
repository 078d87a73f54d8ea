"""Stopping rules, budgets and bad input."""
import numpy as np
import pytest

from agsim_aico import AICO, Problem
from agsim_aico import arm
from agsim_aico.experiments import definitions as d


def test_sweep_budget_reports_not_converged(robot):
    prob = arm.reach_problem(robot, robot.config.goal_position, h=0.1)
    res = AICO(prob, max_sweeps=2, cost_tol=1e-15, x_tol=1e-15).solve()
    assert res.status == "not_converged" and "sweep budget 2" in res.reason
    assert res.sweeps == 2 and len(res.cost_history) == 2 and len(res.sweep_times) == 2


def test_time_budget_never_hangs():
    prob, _ = d.uni_reach((-10.0, 30.0), 100, obstacles=d.FIELDS["over_constrained"], max_sweeps=2)
    # never stationary (cost_tol 0): only the budget can stop it, however fast the sweeps are
    res = AICO(prob, max_sweeps=10 ** 6, time_budget=0.3, cost_tol=0.0, flat_sweeps=10 ** 6).solve()
    assert res.status == "not_converged" and "time budget" in res.reason
    assert res.solve_time < 3.0


def test_bad_inputs(robot):
    m = arm.ArmKinematicModel.from_robot(robot)
    with pytest.raises(ValueError):
        Problem(m, np.full(9, np.nan), 10)
    with pytest.raises(ValueError):
        Problem(m, np.zeros(9), 0)
    prob = arm.reach_problem(robot, robot.config.goal_position, T=5)
    with pytest.raises(ValueError):
        prob.add(arm.EndEffectorPosition(robot), [np.nan, 0, 0], 1.0)
    with pytest.raises(ValueError):
        AICO(prob).solve(np.zeros((3, 9)))
    with pytest.raises(ValueError):
        arm.tracking_problem(robot, np.zeros((1, 3)))


def test_generic_model_pendulum_reaches_target():
    """A user's f(x, u) (damped pendulum, Jacobians by finite differences) solved by AICO."""
    from agsim_aico import GenericModel, state_select

    def f(x, u):
        return np.array([x[1], -9.81 * np.sin(x[0]) - 0.1 * x[1] + u[0]])

    model = GenericModel(f, 2, 1, 0.05, Q=1e-6 * np.eye(2), H=np.eye(1) * 0.01)
    T = 60
    prob = Problem(model, [0.0, 0.0], T)
    rho = np.zeros(T + 1)
    rho[-1] = 1e4
    prob.add(state_select(2, [0, 1]), [np.pi / 2, 0.0], rho)
    res = AICO(prob, alpha=0.8, max_sweeps=100).solve()
    assert res.converged, res.reason
    assert abs(res.trajectory[-1, 0] - np.pi / 2) < 0.02 and abs(res.trajectory[-1, 1]) < 0.05
    # the inferred controls explain the trajectory through the true dynamics
    from agsim_aico import feedback_law, rollout
    X, _ = rollout(model, prob.x0, feedback_law(prob, res))
    assert abs(X[-1, 0] - np.pi / 2) < 0.05


def test_request_checks(robot):
    from agsim_aico.requests import finite_vector, joint_start_error, workspace_distance
    assert workspace_distance(robot, np.array([2.73, -2.11, 1.55])) == 0.0
    assert workspace_distance(robot, np.array([30.0, 10.0, 1.0])) > 20.0
    assert "H_diag" in finite_vector("H_diag", [1, 0, 1], 3, positive=True)
    assert finite_vector("goal", [1.0, 2.0, 3.0]) is None
    assert "limits" in joint_start_error(robot, np.r_[5.0, np.zeros(8)])
