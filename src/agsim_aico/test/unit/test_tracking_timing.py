"""Issue 11: tracking plans that pass the validator. AICO tracks on the reference's clock t = k h; sent with
forward-difference velocities a reference already moving at t = 0 asks for a velocity step (the
validator fails it: accelerations at t ~ 0.08 s, and the stop's effort at the end).
``timing.time_tracking`` times the same waypoints within every limit and keeps the reference's rate in
the cruise (one step per h, a constant lag). Cases: the node rostest's ellipse (51 points, h 0.1) and
the thesis' experiments 4 (sinusoid) and 5 (ellipse)."""
import numpy as np
import pytest

from agsim_aico import arm, timing
from agsim_aico.experiments import definitions as d
from agsim_aico.solver import AICO
from agsim_description import load_model
from agsim_sim.validate import validate_arrays

ROBOT = load_model()
P0 = ROBOT.fk(ROBOT.config.named_states["thesis_start"])


def node_ellipse():
    s = np.linspace(0, 1, 51)
    return np.array([P0 + [0.6 - 0.6 * np.cos(2 * np.pi * u), -0.25 * np.sin(2 * np.pi * u), 0.0] for u in s])


CASES = {"node ellipse": node_ellipse, "exp4 sinusoid": lambda: arm.sinusoid_reference(P0, d.ARM_T),
         "exp5 ellipse": lambda: arm.ellipse_reference(P0, d.ARM_T)}


@pytest.fixture(scope="module", params=sorted(CASES))
def plan(request):
    ref = CASES[request.param]()
    prob = arm.tracking_problem(ROBOT, ref, h=d.ARM_H)
    return request.param, ref, AICO(prob, **d.ARM_OPTIONS).solve().trajectory


def static(t, X, V, A=None):
    return validate_arrays(ROBOT.joint_names, t, X, V, A, model=ROBOT, dynamic=False)


def test_forward_differences_fail_and_the_timed_plan_passes(plan):
    name, ref, X = plan
    h = d.ARM_H
    t0 = np.arange(len(X)) * h
    V0 = np.vstack([np.diff(X, axis=0) / h, np.zeros((1, ROBOT.n))])
    base = static(t0, X, V0)
    assert base.verdict == "FAIL" and "acceleration" in base.failed_checks, base.summary()
    t, V, A = timing.time_tracking(ROBOT, X, h)
    rep = static(t, X, V, A)
    assert rep.verdict == "PASS", (name, rep.summary())
    assert len(t) == len(X) and np.all(np.diff(t) > 0)
    np.testing.assert_allclose(V[[0, -1]], 0.0)
    # exact spline peaks within the limits (what the controller draws)
    pmin, pmax, vpk, apk = timing.spline_extrema(t, X, V, A)
    assert np.all(vpk <= ROBOT.velocity_limit * (1 + 1e-9))
    assert np.all(apk <= np.asarray(ROBOT.config.max_acceleration()) * (1 + 1e-9))
    assert np.all(pmin >= ROBOT.lower - 1e-9) and np.all(pmax <= ROBOT.upper + 1e-9)


def test_the_reference_clock_is_kept_in_the_cruise(plan):
    """Between the ramps the plan advances one waypoint per h (the reference's rate), behind it by a
    constant lag: half the ramp time 1.5 / (h alpha)."""
    name, ref, X = plan
    h = d.ARM_H
    t, V, A = timing.time_tracking(ROBOT, X, h)
    steps = np.diff(t)
    on_clock = np.isclose(steps, h, rtol=1e-6)
    assert on_clock.mean() >= 0.5, (name, on_clock.mean())     # the C2 ramps cover 1.5x the trapezoid's steps
    lag = timing.reference_lag(t, h)
    cruise = lag[1:][on_clock]
    assert np.ptp(cruise) < 1e-6 and 0.0 < cruise[0] < 0.2 * t[-1], (name, cruise[0])
    # the total is the reference's duration plus twice the lag (both ramps)
    assert t[-1] == pytest.approx(h * (len(X) - 1) + 2 * cruise[0], rel=1e-6)


def test_timed_tracking_executes_within_the_controllers_tolerances(plan):
    """The dynamic check (the offline simulator, the controller's path and goal tolerances) agrees."""
    name, ref, X = plan
    if name != "node ellipse":
        pytest.skip("one execution is enough (the node's case)")
    t, V, A = timing.time_tracking(ROBOT, X, d.ARM_H)
    rep = validate_arrays(ROBOT.joint_names, t, X, V, A, model=ROBOT, dynamic=True)
    assert rep.verdict == "PASS", rep.summary()
    assert rep.dynamic["tracking"]["ee_max"] < 0.05   # EE vs the commanded reference (the PD lag)
