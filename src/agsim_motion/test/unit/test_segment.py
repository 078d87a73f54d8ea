"""The compiled segment (quintic_segment.hpp, segment_extrema.hpp) against independent truth: the boundary-value
systems the segments solve, finite differences, closed forms and dense sampling."""
import numpy as np
import pytest

from agsim_motion import _trajectory as core
from agsim_motion import trajectory as tj


def boundary_solve(T, p0, v0, a0, p1, v1, a1):
    """Independent truth: the quintic through (p, v, a) at both ends, from its 6x6 linear system."""
    M = np.array([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 2, 0, 0, 0],
                  [1, T, T**2, T**3, T**4, T**5], [0, 1, 2 * T, 3 * T**2, 4 * T**3, 5 * T**4],
                  [0, 0, 2, 6 * T, 12 * T**2, 20 * T**3]], float)
    return np.linalg.solve(M, [p0, v0, a0, p1, v1, a1])


def test_coefficients_solve_the_boundary_value_problems():
    rng = np.random.default_rng(0)
    K, n = 30, 4
    T = rng.uniform(0.01, 3.0, K)
    p0, p1, v0, v1, a0, a1 = (rng.normal(size=(K, n)) for _ in range(6))
    Q = core.coefficients(T, p0, p1, v0, v1, a0, a1)
    Cu = core.coefficients(T, p0, p1, v0, v1)
    L = core.coefficients(T, p0, p1)
    for k in range(K):
        for j in range(n):
            np.testing.assert_allclose(Q[k, j], boundary_solve(T[k], p0[k, j], v0[k, j], a0[k, j], p1[k, j], v1[k, j],
                                                               a1[k, j]), rtol=1e-9, atol=1e-9)
            # cubic: Hermite, matching p and v at both ends
            c = Cu[k, j]
            assert np.polyval(c[::-1], T[k]) == pytest.approx(p1[k, j], abs=1e-9)
            assert np.polyval(np.polyder(c[::-1]), T[k]) == pytest.approx(v1[k, j], abs=1e-9)
            assert c[0] == p0[k, j] and c[1] == v0[k, j] and not c[4:].any()
            np.testing.assert_allclose(L[k, j], [p0[k, j], (p1[k, j] - p0[k, j]) / T[k], 0, 0, 0, 0], atol=1e-12)
    # a segment of no duration is its end state
    Z = core.coefficients(np.array([0.0, -1.0]), p0[:2], p1[:2], v0[:2], v1[:2], a0[:2], a1[:2])
    np.testing.assert_array_equal(Z[..., 0], p1[:2])
    assert not Z[..., 1:].any()


def test_evaluation_is_consistent_with_finite_differences():
    rng = np.random.default_rng(1)
    c = rng.normal(size=(1, 3, 6))
    h = 1e-5
    for s in (0.0, 0.3, 1.7):
        p, v, a = core.evaluate(np.repeat(c, 3, 0), np.array([s - h, s, s + h]))
        np.testing.assert_allclose(v[1], (p[2] - p[0]) / (2 * h), rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(a[1], (v[2] - v[0]) / (2 * h), rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(p[1], [np.polyval(c[0, j][::-1], s) for j in range(3)], rtol=1e-12)


def test_rest_to_rest_extrema_closed_form():
    """Min-jerk 10-15-6 blend over D in T: peak velocity 15 D / (8 T), peak acceleration 10 D / (sqrt(3) T^2),
    peak jerk 60 D / T^3 (at the ends), position within [0, D]."""
    D, T = 1.3, 2.5
    C = tj.spline_coefficients(T, [0.0], [D], [0.0], [0.0], [0.0], [0.0])[None]
    assert tj.segment_extrema(C, [T], 0)[1][0, 0] == pytest.approx(D, abs=1e-14)
    assert tj.segment_extrema(C, [T], 0)[0][0, 0] == pytest.approx(0.0, abs=1e-14)
    assert tj.segment_extrema(C, [T], 1)[1][0, 0] == pytest.approx(15 * D / (8 * T), rel=1e-13)
    lo, hi = tj.segment_extrema(C, [T], 2)
    assert hi[0, 0] == pytest.approx(10 * D / (np.sqrt(3) * T**2), rel=1e-12)
    assert lo[0, 0] == pytest.approx(-10 * D / (np.sqrt(3) * T**2), rel=1e-12)
    assert tj.segment_extrema(C, [T], 3)[1][0, 0] == pytest.approx(60 * D / T**3, rel=1e-12)


def test_extrema_exact_against_dense_sampling_with_degree_drops():
    rng = np.random.default_rng(3)
    K, n = 60, 3
    dur = rng.uniform(0.05, 2.0, K)
    C = np.array([tj.spline_coefficients(dur[k], *[rng.normal(size=n) for _ in range(6)]) for k in range(K)])
    C[0, 1, 3:] = 0.0          # a cubic, a constant and a tiny leading term among the quintics (degree drops)
    C[1, 2, 1:] = 0.0
    C[2, 0, 5] = 1e-14
    C[3, 0, 4:] = 0.0
    for der in range(4):
        lo, hi = tj.segment_extrema(C, dur, der)
        for k in range(K):
            s = np.linspace(0.0, dur[k], 20001)
            P = np.array([np.polyval(np.polyder(C[k, j][::-1], der), s) for j in range(n)])
            scale = 1.0 + np.abs(P).max()
            assert np.all(P.max(1) <= hi[k] + 1e-10 * scale) and np.all(P.min(1) >= lo[k] - 1e-10 * scale)
            assert np.all(hi[k] - P.max(1) < 1e-7 * scale) and np.all(P.min(1) - lo[k] < 1e-7 * scale)


def test_extrema_find_a_peak_between_sixteen_samples():
    """A sharp interior acceleration peak that 16 samples a segment miss: the exact extremum is above them."""
    T = 1.0
    c = np.zeros((1, 1, 6))
    c[0, 0, 2:6] = [0.0, 1.3, -1.0, 0.0]        # a(t) = 7.8 t - 12 t^2: peak 1.2675 at t = 0.325, not a sample
    a = 6 * c[0, 0, 3] * np.linspace(0, T, 17) + 12 * c[0, 0, 4] * np.linspace(0, T, 17) ** 2
    hi = tj.segment_extrema(c, [T], 2)[1][0, 0]
    assert hi == pytest.approx(7.8**2 / 48.0, rel=1e-14)
    assert hi > a.max() + 1e-3


def test_sample_many_reads_both_blocks_like_sample():
    rng = np.random.default_rng(4)
    m, n = 12, 2
    times = np.cumsum(rng.uniform(0.1, 0.5, m + 1))
    P, V, A = (rng.normal(size=(m + 1, n)) for _ in range(3))
    prep = tj.prepared(times, P, V, A)
    traj, _, _, _ = tj.build(tj.Trajectory.hold(0.0, P[0] + 0.1), 0.0, prep)
    assert len(traj.blocks()) == 2 and traj.head_size == 1
    ts = np.concatenate([[-1.0], np.linspace(0.0, times[-1] + 1.0, 777), times])
    Ps, Vs, As = traj.sample_many(ts)
    for i, t in enumerate(ts):
        p, v, a = traj.sample(t)
        np.testing.assert_array_equal(Ps[i], p)
        np.testing.assert_array_equal(Vs[i], v)
        np.testing.assert_array_equal(As[i], a)
    np.testing.assert_array_equal(Ps[-1], P[-1])          # held after the last point, at rest
    assert not Vs[-1].any() and not As[-1].any()
    np.testing.assert_allclose(traj.sample(times[5])[0], P[5], atol=1e-12)


@pytest.mark.parametrize("call, words", [
    (lambda: core.coefficients(np.ones(2), np.zeros((3, 2)), np.zeros((3, 2))), "one duration per segment"),
    (lambda: core.coefficients(np.ones(3), np.zeros((3, 2)), np.zeros((3, 2)), np.zeros((3, 1)), np.zeros((3, 1))),
     "v0, v1, a0, a1 must be (K, n)"),
    (lambda: core.extrema(np.zeros((2, 1, 6)), np.ones(2), 4), "derivative must be"),
    (lambda: core.extrema(np.zeros((2, 1, 5)), np.ones(2), 0), "coefs must be (K, n, 6)"),
])
def test_bad_shapes_are_refused_naming_the_argument(call, words):
    with pytest.raises(ValueError) as e:
        call()
    assert words in str(e.value)
