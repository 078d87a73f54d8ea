"""Dense re-sampling of a plan the way a ros_control JointTrajectoryController interpolates it.

Between two points: linear when the plan has positions only, cubic Hermite with velocities,
quintic with velocities and accelerations (joint_trajectory_controller's QuinticSplineSegment).
"""
import numpy as np


def segment_positions(t0, t1, q0, q1, v0=None, v1=None, a0=None, a1=None, ts=None):
    """Positions (len(ts), n) of one segment at absolute times ts in [t0, t1]."""
    T = t1 - t0
    s = (np.asarray(ts) - t0)[:, None]
    if v0 is None:
        return q0 + (q1 - q0) * (s / T)
    if a0 is None:
        c0, c1 = q0, v0
        c2 = (3 * (q1 - q0) - (2 * v0 + v1) * T) / T ** 2
        c3 = (2 * (q0 - q1) + (v0 + v1) * T) / T ** 3
        return c0 + s * (c1 + s * (c2 + s * c3))
    T2, T3, T4, T5 = T ** 2, T ** 3, T ** 4, T ** 5
    c0, c1, c2 = q0, v0, 0.5 * a0
    c3 = (-20 * q0 + 20 * q1 - 3 * a0 * T2 + a1 * T2 - 12 * v0 * T - 8 * v1 * T) / (2 * T3)
    c4 = (30 * q0 - 30 * q1 + 3 * a0 * T2 - 2 * a1 * T2 + 16 * v0 * T + 14 * v1 * T) / (2 * T4)
    c5 = (-12 * q0 + 12 * q1 - a0 * T2 + a1 * T2 - 6 * v0 * T - 6 * v1 * T) / (2 * T5)
    return c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))))


def interpolate(times, P, V, A, ts):
    """Positions (len(ts), n) of the whole plan at times ts (held before the first and after the last point)."""
    ts = np.asarray(ts, dtype=float)
    out = np.empty((ts.size, P.shape[1]))
    seg = np.clip(np.searchsorted(times, ts, side="right") - 1, 0, max(len(times) - 2, 0))
    out[ts <= times[0]] = P[0]
    out[ts >= times[-1]] = P[-1]
    inside = (ts > times[0]) & (ts < times[-1])
    for k in np.unique(seg[inside]):
        m = inside & (seg == k)
        out[m] = segment_positions(times[k], times[k + 1], P[k], P[k + 1],
                                   None if V is None else V[k], None if V is None else V[k + 1],
                                   None if A is None else A[k], None if A is None else A[k + 1], ts[m])
    return out


def dense_grid(times, dt=0.005, max_samples=20000):
    """Time grid through every point of increasing ``times``, each segment split evenly into steps <= dt
    (fewer when that would exceed max_samples)."""
    times = np.asarray(times, dtype=float)
    if times.size < 2:
        return times.copy()
    seg = np.diff(times)
    n = np.maximum(1, np.ceil(seg / dt - 1e-9)).astype(np.int64)
    budget = max_samples - 1
    if n.sum() > budget:
        n = np.maximum(1, np.floor(n * (budget / n.sum()))).astype(np.int64)
    parts = [times[k] + seg[k] * np.arange(n[k]) / n[k] for k in range(seg.size)]
    return np.concatenate(parts + [times[-1:]])


def finite_differences(ts, q):
    """Velocity and acceleration (second-order central differences) of samples q(ts)."""
    if ts.size < 3:
        z = np.zeros_like(q)
        return z, z.copy()
    qd = np.gradient(q, ts, axis=0, edge_order=2)
    qdd = np.gradient(qd, ts, axis=0, edge_order=2)
    return qd, qdd


def waypoint_differences(times, P):
    """Segment velocities (N-1, n) and waypoint accelerations (N, n) of a linear plan, from rest to rest."""
    dt = np.diff(times)[:, None]
    vseg = np.diff(P, axis=0) / dt
    n = P.shape[1]
    vpad = np.vstack([np.zeros((1, n)), vseg, np.zeros((1, n))])
    half = np.concatenate([[dt[0, 0]], dt[:, 0], [dt[-1, 0]]])
    span = 0.5 * (half[:-1] + half[1:])[:, None]
    acc = np.diff(vpad, axis=0) / span
    return vseg, acc
