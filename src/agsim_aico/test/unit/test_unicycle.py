"""Unicycle experiments 7-11 (state extension) meet what the thesis reports."""
import numpy as np
import pytest

from agsim_aico import feedback_law, rollout
from agsim_aico.experiments import definitions as d

H = 0.01


def omega(X):
    return np.diff(X[:, 2]) / H


def test_exp7_exact_horizon(run):
    prob, res = run("exp7")
    X = res.trajectory
    assert res.converged, res.reason
    assert np.allclose(X[:, 3], 100.0, atol=1e-3)
    w = omega(X)
    assert np.all(np.abs(w) <= 3.14 * (1 + 1e-3))
    # with the thesis' rho_1 = 1e-2 for t < T the optimum ends 0.27 m past the goal (the path cost
    # pulls every state towards it); see the definitions module
    assert np.linalg.norm(X[-1, :2] - prob.goal) < 0.3
    law = feedback_law(prob, res)
    Xc, U = rollout(prob.model, prob.x0, law)
    assert np.all(np.abs(U) <= 3.14 + 1e-12)
    assert np.linalg.norm(Xc[-1, :2] - prob.goal) < 0.3


def test_exp7_terminal_cost_only_within_10cm():
    # terminal cost only, rho_T = 1e3 (with rho_T = 1e2 the omega cost leaves 0.107 m)
    prob, res = d.uni_reach((-10.0, 30.0), 91, rho_path=0.0, rho_final=1e3)
    X = res.trajectory
    assert res.converged, res.reason
    assert np.linalg.norm(X[-1, :2] - prob.goal) < 0.1
    assert np.allclose(X[:, 3], 100.0, atol=1e-3)
    assert np.all(np.abs(omega(X)) <= 3.14 * (1 + 1e-3))


def test_exp8_inexact_horizon_bends(run):
    prob, res = run("exp8")
    X = res.trajectory
    assert res.converged, res.reason
    assert np.linalg.norm(X[-1, :2] - prob.goal) < 0.4
    assert np.all(np.abs(omega(X)) <= 3.14 * (1 + 1e-3))
    # the path is longer than the straight line: it bends away from it
    line = prob.goal - prob.x0[:2]
    nrm = np.array([-line[1], line[0]]) / np.linalg.norm(line)
    assert np.max(np.abs((X[:, :2] - prob.x0[:2]) @ nrm)) > 3.0


@pytest.mark.parametrize("field", ["one", "three"])
def test_exp9_avoids_obstacles(run, field):
    prob, res = run("exp9", field)
    X = res.trajectory
    assert res.converged, res.reason
    dmin = prob.collision.distances(X).min(axis=0)
    assert np.all(dmin >= d.EPS * (1 - 1e-6)), dmin  # every obstacle kept at its safety distance (100 %)
    assert np.linalg.norm(X[-1, :2] - prob.goal) < 1.5


def test_exp9_over_constrained_not_converged(run):
    prob, res = run("exp9", "over_constrained")
    assert res.status == "not_converged"
    assert res.reason
    assert res.sweeps <= d.OVER_CONSTRAINED_SWEEPS


def test_exp10_disturbance_shifts_then_reaches(run):
    _, free = run("exp8")
    for mu, gamma in [(0.0, -5.0), (2.5, 2.5)]:
        prob, res = run("exp10", mu, gamma)
        X = res.trajectory
        assert res.converged, res.reason
        assert np.linalg.norm(X[-1, :2] - prob.goal) < 0.5
        k = prob.T // 5
        shift = X[k, :2] - free.trajectory[k, :2]
        assert np.dot(shift, [mu, gamma]) > 0  # first displaced in the disturbance's direction
        assert np.all(np.abs(omega(X)) <= 3.14 * (1 + 1e-3))


def test_exp11_tracking_under_disturbance(run):
    _, ref_res = run("fig42")
    prob, res, ref = d.exp11(ref_res.trajectory)
    X = res.trajectory
    assert res.converged, res.reason
    err = np.linalg.norm(X[:, :2] - ref, axis=1)
    assert err.max() < 1.0
    assert np.all(np.abs(omega(X)) <= 10 * (1 + 1e-3))
    # not accounting for the disturbance (open-loop replay of the reference's omega) drifts much further
    w_ref = omega(ref_res.trajectory)[: prob.T]
    Xd = [prob.x0]
    for t in range(prob.T):
        Xd.append(prob.model.step(Xd[-1], [w_ref[t]]))
    assert np.linalg.norm(np.array(Xd)[:, :2] - ref, axis=1).max() > 2 * err.max()


def test_exp7_both_weightings(run):
    """Thesis text (rho_1 1e-2 for t < T) vs its public code (1e-4, speed term 1e13): both converge with the
    speed held, end within one step's travel (1 m), and the public code's weighting ends closer to the goal."""
    errs = {}
    for w in d.WEIGHTINGS:
        prob, res = run("exp7_weighted", w)
        assert res.converged, (w, res.reason)
        assert np.allclose(res.trajectory[:, 3], 100.0, atol=1e-2)
        errs[w] = np.linalg.norm(res.trajectory[-1, :2] - prob.goal)
    assert errs["public code"] < errs["thesis text"] < 1.0
