"""Time an AICO state trajectory for execution: start and end at rest within acceleration limits.

AICO's kinematic plans (q_{t+1} = q_t + h u_t) move at full speed from the first step to the last:
a controller cannot follow a velocity step. ``retime`` keeps every waypoint and the cruise timing
(one step per h) and adds a ramp of the path speed at both ends: s(t) accelerates from 0 to 1/h
steps per second at the largest rate that keeps every joint within its acceleration limit, and
decelerates the same way at the end. The plan gets longer by the ramp time 1/(h alpha).
"""
import numpy as np


def _ds(X):
    """dq/ds and d2q/ds2 along the step index s (central differences, one-sided at the ends)."""
    return np.gradient(X, axis=0), np.gradient(np.gradient(X, axis=0), axis=0)


def spline_peaks(t, X, V, A, samples=16):
    """Largest |velocity| and |acceleration| per joint of the quintic splines through (t, X, V, A), the
    interpolation a trajectory controller uses when positions, velocities and accelerations are given."""
    T = np.diff(t)[:, None]
    p0, p1, v0, v1, a0, a1 = X[:-1], X[1:], V[:-1], V[1:], A[:-1], A[1:]
    d = p1 - p0
    c3 = (20 * d - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T ** 2) / (2 * T ** 3)
    c4 = (-30 * d + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T ** 2) / (2 * T ** 4)
    c5 = (12 * d - 6 * (v1 + v0) * T - (a0 - a1) * T ** 2) / (2 * T ** 5)
    vpk = np.zeros(X.shape[1])
    apk = np.zeros(X.shape[1])
    for f in np.linspace(0.0, 1.0, samples + 1):
        x = f * T
        v = v0 + a0 * x + 3 * c3 * x ** 2 + 4 * c4 * x ** 3 + 5 * c5 * x ** 4
        a = a0 + 6 * c3 * x + 12 * c4 * x ** 2 + 20 * c5 * x ** 3
        vpk = np.maximum(vpk, np.abs(v).max(axis=0))
        apk = np.maximum(apk, np.abs(a).max(axis=0))
    return vpk, apk


def retime(X, h, acceleration_limit, velocity_limit=None, margin=0.9):
    """Times, velocities and accelerations for the waypoints X (T+1, n) of step h.

    The ramp rate alpha (steps/s^2) keeps |dq/ds| alpha <= margin * a_max for every joint; the cruise
    speed 1/h is lowered if |dq/ds| / h would exceed margin * v_max. The margin shrinks until the
    quintic splines between the points (what the controller executes) are within the limits too.
    Returns (t, V, A).
    """
    a_lim = np.asarray(acceleration_limit, float)
    v_lim = None if velocity_limit is None else np.asarray(velocity_limit, float)
    for _ in range(20):
        t, V, A = _retime(X, h, a_lim, v_lim, margin)
        vpk, apk = spline_peaks(t, np.asarray(X, float), V, A)
        ratio = float(np.max(apk / a_lim))
        if v_lim is not None:
            ratio = max(ratio, float(np.max(vpk / v_lim)))
        if ratio <= 1.0 or len(t) < 2:
            break
        margin /= ratio * 1.01
    return t, V, A


def _retime(X, h, acceleration_limit, velocity_limit, margin):
    X = np.asarray(X, float)
    T = len(X) - 1
    if T < 1:
        return np.zeros(1), np.zeros_like(X), np.zeros_like(X)
    a_max = margin * np.asarray(acceleration_limit, float)
    dq, ddq = _ds(X)
    peak = np.abs(dq).max(axis=0)
    speed = 1.0 / h
    if velocity_limit is not None:
        vmax = margin * np.asarray(velocity_limit, float)
        with np.errstate(divide="ignore"):
            speed = min(speed, float(np.min(np.where(peak > 0, vmax / np.maximum(peak, 1e-300), np.inf))))
    with np.errstate(divide="ignore"):
        alpha = float(np.min(np.where(peak > 0, a_max / np.maximum(peak, 1e-300), np.inf)))
    if not np.isfinite(alpha):          # nothing moves
        return np.arange(T + 1) * h, np.zeros_like(X), np.zeros_like(X)
    # trapezoidal (or triangular) profile of s over [0, T]
    t_r = speed / alpha
    s_r = 0.5 * alpha * t_r ** 2
    if 2 * s_r > T:                     # triangular: never reaches cruise speed
        s_r = 0.5 * T
        t_r = np.sqrt(2 * s_r / alpha)
        speed = alpha * t_r
    t_c = (T - 2 * s_r) / speed
    s = np.arange(T + 1, dtype=float)
    t = np.empty(T + 1)
    sd = np.empty(T + 1)
    sdd = np.zeros(T + 1)
    up, down = s <= s_r, s >= T - s_r
    t[up] = np.sqrt(2 * s[up] / alpha)
    sd[up] = alpha * t[up]
    sdd[up] = alpha
    mid = ~up & ~down
    t[mid] = t_r + (s[mid] - s_r) / speed
    sd[mid] = speed
    rem = T - s[down]
    t[down] = 2 * t_r + t_c - np.sqrt(2 * rem / alpha)
    sd[down] = np.sqrt(2 * alpha * rem)
    sdd[down] = -alpha
    sdd[0], sdd[-1] = alpha, -alpha
    V = dq * sd[:, None]
    A = ddq * (sd ** 2)[:, None] + dq * sdd[:, None]
    V[0] = V[-1] = 0.0
    return t, V, A
