"""Unicycle experiments 10-11 planned without the disturbance, run on the disturbed unicycle (issue 15):
open loop drifts off by the flow times the duration; the receding horizon, whose model is corrected by
the flow it estimates from the one-step prediction error, ends where the plan that knows the flow ends."""
import numpy as np
import pytest

from agsim_aico.experiments import definitions as d


@pytest.mark.parametrize("mu, gamma", [(0.0, -5.0), (2.5, 2.5)])
def test_exp10_three_columns(mu, gamma):
    runs, prob, res = d.exp10_loop(mu, gamma)
    drift = np.hypot(mu, gamma) * 1.1            # m: the flow over the 1.1 s horizon, uncorrected
    assert runs["open"].error > 0.5 * drift
    _, known = d.exp10(mu, gamma)
    e_known = np.linalg.norm(known.trajectory[-1, :2] - prob.goal)
    assert runs["rh"].error <= e_known + 0.05, (runs["rh"].error, e_known)
    assert runs["rh"].error < runs["law"].error < runs["open"].error
    # Euler plant: the one-step residual is exactly h (mu, gamma)
    np.testing.assert_allclose(runs["rh"].estimate, [mu, gamma], atol=1e-6)
    assert runs["rh"].cycles["cycles"] == 10   # every 10 steps of 0.01 s over T = 110
    # without the disturbance the columns agree with the plan
    calm, _, r0 = d.exp10_loop(0.0, 0.0)
    e0 = np.linalg.norm(r0.trajectory[-1, :2] - prob.goal)
    # (the plan's states satisfy the dynamics softly: its controls replayed end within a few mm of it)
    assert abs(calm["open"].error - e0) < 0.01 and abs(calm["rh"].error - e0) < 0.05


def test_exp11_three_columns():
    _, ref_res = d.fig42()
    _, _, ref = d.exp11(ref_res.trajectory)
    runs, _, _ = d.exp11_loop(ref)
    assert min(runs["law"].error, runs["rh"].error) < runs["open"].error
    assert all(r.min_clearance > d.EPS for r in runs.values())
    assert runs["rh"].X.shape == (len(ref), 4)
