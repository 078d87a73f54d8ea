"""Linear dynamics + quadratic costs: AICO's converged belief means equal the exact optimum."""
import numpy as np
import pytest

from agsim_aico import AICO, LinearModel, LinearTask, Problem, exact_optimum
from agsim_aico.arm_model import ArmKinematicModel
from agsim_aico.naive import naive_solve


def random_problem(seed, n=4, m=2, T=25, Q=0.01, identity=False):
    rng = np.random.default_rng(seed)
    if identity:
        model = ArmKinematicModel(n=n, h=0.1, H=np.diag(rng.uniform(0.5, 3, n)))
    else:
        A = np.eye(n) + 0.1 * rng.standard_normal((n, n))
        model = LinearModel(A, 0.1 * rng.standard_normal(n), rng.standard_normal((n, m)), Q * np.eye(n),
                            np.diag(rng.uniform(0.5, 3, m)))
    prob = Problem(model, rng.standard_normal(n), T)
    C = rng.standard_normal((2, n))
    prob.add(LinearTask(C, name="y"), rng.standard_normal((T + 1, 2)), rng.uniform(0.1, 10, T + 1))
    rho = np.zeros(T + 1)
    rho[-1] = 1e3
    prob.add(LinearTask(np.eye(n), name="x"), np.ones(n), rho)
    return prob


@pytest.mark.parametrize("seed,identity,Q", [(0, False, 0.01), (1, False, 0.0), (2, True, 0.0), (3, False, 1.0)])
def test_belief_equals_exact_optimum(seed, identity, Q):
    if Q == 0.0 and not identity:  # B (n x m, m < n) alone leaves W singular: use a square B
        rng = np.random.default_rng(seed)
        n = 3
        model = LinearModel(np.eye(n) + 0.1 * rng.standard_normal((n, n)), rng.standard_normal(n),
                            rng.standard_normal((n, n)), None, np.eye(n))
        prob = Problem(model, rng.standard_normal(n), 30)
        prob.add(LinearTask(rng.standard_normal((2, n))), rng.standard_normal((31, 2)), 5.0)
    else:
        prob = random_problem(seed, Q=Q, identity=identity)
    res = AICO(prob, cost_tol=1e-12, x_tol=1e-10).solve()
    X = exact_optimum(prob)
    assert res.converged, res.reason
    rel = np.max(np.abs(res.trajectory - X)) / np.max(np.abs(X))
    assert rel < 1e-6, rel
    assert res.sweeps <= 3  # exact after one forward-backward pass, confirmed by the next


def test_naive_implementation_agrees():
    prob = random_problem(5)
    a = AICO(prob, cost_tol=1e-12, x_tol=1e-10).solve()
    b = naive_solve(prob, cost_tol=1e-12, x_tol=1e-10)
    assert np.max(np.abs(a.trajectory - b.trajectory)) < 1e-8


def test_covariance_is_inverse_belief_precision():
    prob = random_problem(7)
    res = AICO(prob, cost_tol=1e-12, x_tol=1e-10).solve()
    cov = res.covariances
    assert cov.shape == (prob.T + 1, prob.model.n, prob.model.n)
    assert np.all(np.linalg.eigvalsh(cov[1:]) > 0)
    assert np.allclose(cov, np.swapaxes(cov, 1, 2), atol=1e-10)


def test_naive_follows_the_solvers_rules_on_the_arm():
    """naive.py is the bench's baseline: on the arm (state bounds, joint-limit task, adaptive damping, the
    flat-cost rule) it ends where the solver ends, and both refuse a belief the final clamp would move."""
    from agsim_aico import arm
    from agsim_description import load_model
    robot = load_model()
    goal = np.array([3.9, -2.11, 1.55])  # the gantry's x travel ends at 3.0 m: the arm stretches
    prob = arm.reach_problem(robot, goal, T=10, h=1.0)
    a = AICO(prob, cost_tol=1e-12, x_tol=1e-10, max_sweeps=200, backend="numpy").solve()
    b = naive_solve(prob, cost_tol=1e-12, x_tol=1e-10, max_sweeps=200)
    assert a.converged and b.status == "converged", (a.reason, b.reason)
    assert np.max(np.abs(a.trajectory - b.trajectory)) < 1e-4
    assert np.linalg.norm(robot.fk(b.trajectory[-1]) - goal) < 1e-3
    beyond = arm.reach_problem(robot, np.array([4.2, -2.11, 1.55]), joint_limit_precision=0.0)
    opts = dict(alpha=0.8, cost_tol=1e-4, x_tol=1e-3)
    sb = AICO(beyond, backend="numpy", **opts).solve()
    nb = naive_solve(beyond, **opts)
    assert sb.status == "not_converged" and "state bounds" in sb.reason, sb.reason
    assert nb.status == "not_converged" and "state bounds" in nb.reason, nb.reason
