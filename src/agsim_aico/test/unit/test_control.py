"""Constrained AICO's feedback law u_t = o_t + O_t x_t (agsim_aico.control) against independent truth: on a
linear-quadratic problem the law is the exact optimal feedback, so its gain O_0 equals the finite-difference
sensitivity of the exact optimum's first control to the start (exact_optimum: the normal equations solved
directly, no message passing), and its closed-loop rollout from a perturbed start IS the exact optimum from
that start (Bellman: the optimal policy re-plans implicitly)."""
import numpy as np
import pytest

from agsim_aico import AICO, LinearModel, LinearTask, Problem, exact_optimum, feedback_law, rollout
from agsim_aico.arm_model import ArmKinematicModel

N, T = 3, 30


def lq_problem(identity, x0=None, seed=0):
    rng = np.random.default_rng(seed)
    if identity:   # the arm's form: x_{t+1} = x_t + h u_t
        model = ArmKinematicModel(n=N, h=0.1, H=np.diag(rng.uniform(0.5, 3, N)))
    else:
        model = LinearModel(np.eye(N) + 0.1 * rng.standard_normal((N, N)), rng.standard_normal(N),
                            rng.standard_normal((N, N)), None, np.eye(N))
    start = rng.standard_normal(N)
    prob = Problem(model, start if x0 is None else np.asarray(x0, float), T)
    prob.add(LinearTask(rng.standard_normal((2, N))), rng.standard_normal((T + 1, 2)), 5.0)
    rho = np.zeros(T + 1)
    rho[-1] = 1e3
    prob.add(LinearTask(np.eye(N), name="x"), np.ones(N), rho)
    return prob


@pytest.fixture(params=[True, False], ids=["identity", "linear"])
def law(request):
    prob = lq_problem(request.param)
    res = AICO(prob, cost_tol=1e-12, x_tol=1e-10).solve()
    return request.param, prob, feedback_law(prob, res)


def test_gain_is_the_finite_difference_of_the_optimum(law):
    identity, prob, fl = law
    eps = 1e-3
    fd = np.zeros((N, N))
    for j in range(N):
        e = eps * np.eye(N)[j]
        up = prob.model.controls(exact_optimum(lq_problem(identity, prob.x0 + e)))[0]
        um = prob.model.controls(exact_optimum(lq_problem(identity, prob.x0 - e)))[0]
        fd[:, j] = (up - um) / (2 * eps)
    assert np.abs(fl.O[0]).max() > 0.1          # a real gain, not zero
    np.testing.assert_allclose(fl.O[0], fd, atol=1e-8 * np.abs(fd).max())


def test_rollout_from_a_perturbed_start_is_the_optimum_from_there(law):
    identity, prob, fl = law
    x0 = prob.x0 + np.array([0.3, -0.2, 0.1])
    X, _ = rollout(prob.model, x0, fl)
    truth = exact_optimum(lq_problem(identity, x0))
    assert np.abs(truth - exact_optimum(prob)).max() > 0.05     # the perturbation changes the optimum
    np.testing.assert_allclose(X, truth, atol=1e-9)
