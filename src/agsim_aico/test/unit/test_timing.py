"""agsim_aico.timing.retime against closed forms: a trapezoid in the path parameter, rest at both ends,
and the quintic splines between the points within the acceleration limits."""
import numpy as np

from agsim_aico.timing import retime, spline_peaks


def test_straight_line_is_the_trapezoid_closed_form():
    h, T = 0.1, 100
    X = np.linspace(0.0, 1.0, T + 1)[:, None] * np.array([[1.0, 0.5]])   # 1 m in 10 s: 0.1 m/s cruise
    a_max = np.array([1.0, 1.0])
    t, V, A = retime(X, h, a_max, margin=0.5)
    # ramp at alpha = 0.5 a_max / |dq/ds| (0.01 m per step): alpha = 50 steps/s^2, t_r = (1/h)/alpha = 0.2 s
    assert np.isclose(t[-1], T * h + 0.2, atol=1e-9)
    assert np.all(np.diff(t) > 0)
    assert np.allclose(V[0], 0) and np.allclose(V[-1], 0)
    mid = len(t) // 2
    assert np.allclose(V[mid], [0.1, 0.05]) and np.allclose(A[mid], 0.0, atol=1e-9)
    _, apk = spline_peaks(t, X, V, A)
    assert np.all(apk <= a_max + 1e-9)


def test_curved_plan_splines_within_limits():
    h, T = 0.1, 60
    s = np.linspace(0.0, 1.0, T + 1)
    X = np.stack([1.5 * s, 0.2 * np.sin(2 * np.pi * s)], axis=1)     # full speed at both ends
    a_max, v_max = np.array([1.0, 1.0]), np.array([1.0, 1.0])
    t, V, A = retime(X, h, a_max, v_max)
    vpk, apk = spline_peaks(t, X, V, A)
    assert np.all(apk <= a_max * (1 + 1e-9)) and np.all(vpk <= v_max * (1 + 1e-9))
    assert np.allclose(V[0], 0) and np.allclose(V[-1], 0)
    assert t[-1] < 1.2 * T * h        # the ramps cost little


def test_standing_still():
    X = np.zeros((5, 3))
    t, V, A = retime(X, 0.1, np.ones(3))
    assert np.allclose(t, np.arange(5) * 0.1) and not V.any() and not A.any()
