"""The trajectory's compiled core beside the numpy code it replaced (kept here only, as the baseline):
exact extrema of a 10 s, 9-joint, 2000-segment spline; sample_many of 2000 points; agsim_aico's
retime_for_robot on experiment 1's plan (its spline extrema were numpy's companion matrices)."""
import time

import numpy as np

from agsim_motion import trajectory as tj


# ---- the baseline: the numpy code of agsim_sim/trajectory.py before the compiled core (issue 19) ----
def numpy_coefs(T, p0, p1, v0=None, v1=None, a0=None, a1=None):
    T = np.asarray(T, dtype=float)
    m, n = p0.shape
    c = np.zeros((m, n, 6))
    ok = T > 0.0
    Ts = np.where(ok, T, 1.0)[:, None]
    c[:, :, 0] = np.where(ok[:, None], p0, p1)
    T2, T3 = Ts * Ts, Ts * Ts * Ts
    if v0 is not None and v1 is not None and a0 is not None and a1 is not None:
        c[:, :, 1] = v0
        c[:, :, 2] = 0.5 * a0
        c[:, :, 3] = (20.0 * (p1 - p0) - (8.0 * v1 + 12.0 * v0) * Ts - (3.0 * a0 - a1) * T2) / (2.0 * T3)
        c[:, :, 4] = (30.0 * (p0 - p1) + (14.0 * v1 + 16.0 * v0) * Ts + (3.0 * a0 - 2.0 * a1) * T2) / (2.0 * T3 * Ts)
        c[:, :, 5] = (12.0 * (p1 - p0) - 6.0 * (v1 + v0) * Ts - (a0 - a1) * T2) / (2.0 * T3 * T2)
    elif v0 is not None and v1 is not None:
        c[:, :, 1] = v0
        c[:, :, 2] = (3.0 * (p1 - p0) - (2.0 * v0 + v1) * Ts) / T2
        c[:, :, 3] = (2.0 * (p0 - p1) + (v0 + v1) * Ts) / T3
    else:
        c[:, :, 1] = (p1 - p0) / Ts
    c[~ok, :, 1:] = 0.0
    return c


def numpy_spline_coefficients(T, p0, p1, v0=None, v1=None, a0=None, a1=None):
    def row(x):
        return None if x is None else np.asarray(x, dtype=float)[None, :]
    return numpy_coefs(np.array([float(T)]), row(p0), row(p1), row(v0), row(v1), row(a0), row(a1))[0]


def numpy_eval(c, s):
    s = s[:, None]
    p = c[..., 0] + s * (c[..., 1] + s * (c[..., 2] + s * (c[..., 3] + s * (c[..., 4] + s * c[..., 5]))))
    v = c[..., 1] + s * (2.0 * c[..., 2] + s * (3.0 * c[..., 3] + s * (4.0 * c[..., 4] + s * 5.0 * c[..., 5])))
    a = 2.0 * c[..., 2] + s * (6.0 * c[..., 3] + s * (12.0 * c[..., 4] + s * 20.0 * c[..., 5]))
    return p, v, a


def numpy_sample_many(traj, ts):
    ts = np.asarray(ts, dtype=float)
    k = np.maximum(np.searchsorted(traj.starts, ts, side="right") - 1, 0)
    t0, t1 = traj.starts[k], traj.ends[k]
    inside = (t1 > t0) & (ts >= t0) & (ts < t1)
    c, p0, p1 = traj.take(k)
    p, v, a = numpy_eval(c, np.where(inside, ts - t0, 0.0))
    after = ~inside & (ts >= t1) & (t1 > t0)
    p[after] = p1[after]
    p[~inside & ~after] = p0[~inside & ~after]
    v[~inside] = 0.0
    a[~inside] = 0.0
    return p, v, a


def numpy_segment_extrema(coefs, durations, derivative=0):
    C = np.asarray(coefs, float)
    T = np.asarray(durations, float).reshape(-1, 1, 1)
    K, n, _ = C.shape
    c = C * T ** np.arange(6)
    for _ in range(derivative):
        c = c[..., 1:] * np.arange(1, c.shape[-1])
    scale = T[..., 0] ** -derivative
    d = c[..., 1:] * np.arange(1, c.shape[-1])
    cand = [np.zeros((K, n)), np.ones((K, n))]
    deg = d.shape[-1] - 1
    if deg >= 1:
        big = np.max(np.abs(d), axis=-1)
        lead = d[..., -1].copy()
        tiny = np.abs(lead) < 1e-12 * big
        lead[tiny] = np.where(lead[tiny] < 0, -1.0, 1.0) * 1e-12 * np.maximum(big[tiny], 1e-300)
        comp = np.zeros((K, n, deg, deg))
        comp[..., 1:, :-1] = np.eye(deg - 1) if deg > 1 else 0.0
        live = big > 0
        comp[..., :, -1] = -d[..., :deg] / np.where(live, lead, 1.0)[..., None]
        roots = np.zeros((K, n, deg), complex)
        if live.any():
            roots[live] = np.linalg.eigvals(comp[live])
        ok = live[..., None] & (np.abs(roots.imag) < 1e-9) & (roots.real > 0.0) & (roots.real < 1.0)
        for i in range(deg):
            cand.append(np.where(ok[..., i], roots[..., i].real, 0.0))
    S = np.stack(cand, -1)
    vals = np.zeros(S.shape)
    for k in range(c.shape[-1] - 1, -1, -1):
        vals = vals * S + c[..., k:k + 1]
    vals = vals * scale[..., None]
    return vals.min(-1), vals.max(-1)
# ---- end of the baseline ---------------------------------------------------------------------------------


def best_of(fn, repeat=5, number=1):
    """Best wall time of ``number`` calls, over ``repeat`` tries (s per call)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def random_spline(K=2000, n=9, duration=10.0, seed=0):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, duration, K + 1)
    X = np.cumsum(rng.normal(scale=0.01, size=(K + 1, n)), axis=0)
    V, A = rng.normal(scale=0.1, size=(K + 1, n)), rng.normal(scale=1.0, size=(K + 1, n))
    return t, X, V, A


def row(label, new, old, unit="ms", scale=1e3):
    print(f"  {label:<58} {scale * new:9.3f} {unit}   numpy {scale * old:9.3f} {unit}   x{old / new:6.1f}")


def bench_extrema():
    t, X, V, A = random_spline()
    dt = np.diff(t)
    C = tj.spline_coefficients(dt, X[:-1], X[1:], V[:-1], V[1:], A[:-1], A[1:])
    Cn = numpy_coefs(dt, X[:-1], X[1:], V[:-1], V[1:], A[:-1], A[1:])
    print(f"exact extrema, 10 s, 9 joints, {dt.size} segments (position, velocity, acceleration):")
    ends = (X[:-1], X[1:], V[:-1], V[1:], A[:-1], A[1:])
    row("coefficients of all segments", best_of(lambda: tj.spline_coefficients(dt, *ends), number=5),
        best_of(lambda: numpy_coefs(dt, *ends), number=5))
    worst = 0.0
    for d, name in enumerate(("position", "velocity", "acceleration")):
        new = best_of(lambda: tj.segment_extrema(C, dt, d), number=3)
        old = best_of(lambda: numpy_segment_extrema(Cn, dt, d), repeat=3)
        row(f"segment_extrema, {name}", new, old)
        lo, hi = tj.segment_extrema(C, dt, d)
        lo0, hi0 = numpy_segment_extrema(Cn, dt, d)
        worst = max(worst, float(np.max(np.abs(lo - lo0) / (1 + np.abs(lo0)))),
                    float(np.max(np.abs(hi - hi0) / (1 + np.abs(hi0)))))
    print(f"  largest relative difference compiled vs numpy: {worst:.2e}")


def bench_sampling():
    t, X, V, A = random_spline()
    prep = tj.prepared(t, X, V, A)
    traj, _, _, _ = tj.build(tj.Trajectory.hold(0.0, X[0]), 0.0, prep)
    ts = np.linspace(-0.1, 10.1, 2000)
    print("sample_many, 2000 points of the same spline (the validator's dense re-sampling):")
    row("Trajectory.sample_many", best_of(lambda: traj.sample_many(ts), number=20),
        best_of(lambda: numpy_sample_many(traj, ts), number=20), unit="us", scale=1e6)
    d = max(float(np.max(np.abs(a - b))) for a, b in zip(traj.sample_many(ts), numpy_sample_many(traj, ts)))
    print(f"  largest difference compiled vs numpy: {d:.2e}")


def bench_retime():
    try:
        from agsim_aico import timing
        from agsim_aico.experiments import definitions
        from agsim_description import load_model
    except ImportError as e:   # agsim_aico is above this package: the row needs the workspace
        print(f"retime_for_robot: skipped ({e})")
        return
    robot = load_model()
    prob, res = definitions.exp1(robot)
    X, h = res.trajectory, prob.model.h

    def run():
        return timing.retime_for_robot(robot, X, h)
    new = best_of(run)
    saved = timing.segment_extrema, timing.spline_coefficients
    try:
        timing.segment_extrema, timing.spline_coefficients = numpy_segment_extrema, numpy_spline_coefficients
        old = best_of(run)
        t0, V0, A0 = run()
    finally:
        timing.segment_extrema, timing.spline_coefficients = saved
    t1, V1, A1 = run()
    saved = timing.spline_coefficient_array
    try:   # what one vectorised coefficients call (a one-line change in timing.py) would give
        timing.spline_coefficient_array = lambda t, X, V, A: (tj.spline_coefficients(
            np.diff(t), X[:-1], X[1:], V[:-1], V[1:], A[:-1], A[1:]), np.diff(t))
        vec = best_of(run)
        t2, _, _ = run()
    finally:
        timing.spline_coefficient_array = saved
    print(f"agsim_aico.timing.retime_for_robot, experiment 1's plan ({len(X)} points):")
    row("retime_for_robot (compiled extrema | numpy extrema)", new, old)
    row("  the same, coefficients in one call (not timing.py's loop)", vec, old)
    assert abs(t2[-1] - t1[-1]) < 1e-9
    print(f"  same timing: duration {t1[-1]:.4f} s vs {t0[-1]:.4f} s, "
          f"largest |dV| {float(np.max(np.abs(V1 - V0))):.1e}, |dA| {float(np.max(np.abs(A1 - A0))):.1e}")


def main():
    bench_extrema()
    bench_sampling()
    bench_retime()
    return 0


if __name__ == "__main__":
    main()
