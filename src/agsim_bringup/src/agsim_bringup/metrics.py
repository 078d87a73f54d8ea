"""Figures of merit of planned and executed arm trajectories (ROS-free, numpy only).

Every function takes plain arrays: times ``t`` (N,), joint positions ``q`` (N, 9) in the project's joint
order, end-effector positions ``p`` (N, 3) in world (m).
"""
import numpy as np

GANTRY = (0, 1)          # xgantry_baselink, ytrackplate_xgantry
ARM = tuple(range(2, 9))  # joint_s .. joint_t


def path_length(p):
    """Length (m) of the polyline through the points p (N, 3)."""
    p = np.asarray(p, float)
    if len(p) < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def travel(q, joints):
    """Total distance travelled by the given joints: sum over joints of sum |dq| (m or rad)."""
    q = np.asarray(q, float)
    if len(q) < 2:
        return 0.0
    return float(np.sum(np.abs(np.diff(q[:, list(joints)], axis=0))))


def joint_travel(q):
    """Per-joint travel sum |dq| (9,)."""
    q = np.asarray(q, float)
    return np.sum(np.abs(np.diff(q, axis=0)), axis=0) if len(q) > 1 else np.zeros(q.shape[1])


def resample(t, x, dt):
    """x (N, k) at t (N,) linearly resampled on a uniform grid of step dt; returns (t_u, x_u)."""
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    if len(t) < 2 or t[-1] <= t[0]:
        return t.copy(), x.copy()
    order = np.argsort(t, kind="stable")
    t, x = t[order], x[order]
    keep = np.concatenate([[True], np.diff(t) > 1e-9])
    t, x = t[keep], x[keep]
    tu = np.arange(t[0], t[-1] + 1e-9, dt)
    return tu, np.stack([np.interp(tu, t, x[:, k]) for k in range(x.shape[1])], axis=1)


def jerk(t, p, dt=0.02, smooth=5):
    """Smoothness of a path: (RMS |jerk|, integral of |jerk|^2 dt) of p(t), units m/s^3 and m^2/s^5.

    p is resampled at dt and (for measured data) smoothed with a moving average of ``smooth`` samples
    before the third finite difference.
    """
    tu, pu = resample(t, p, dt)
    if len(tu) < 4 + smooth:
        return float("nan"), float("nan")
    if smooth > 1:
        k = np.ones(smooth) / smooth
        pu = np.stack([np.convolve(pu[:, i], k, mode="valid") for i in range(pu.shape[1])], axis=1)
    j = np.diff(pu, n=3, axis=0) / dt ** 3
    mag2 = np.sum(j * j, axis=1)
    return float(np.sqrt(np.mean(mag2))), float(np.sum(mag2) * dt)


def interp_at(t_src, x_src, t):
    """x_src (N, k) at times t by linear interpolation (held at the ends)."""
    t_src = np.asarray(t_src, float)
    x_src = np.asarray(x_src, float)
    return np.stack([np.interp(t, t_src, x_src[:, k]) for k in range(x_src.shape[1])], axis=1)


def tracking_error(p, ref):
    """Per-axis errors of p against the reference ref (same length): dict of rms (3,), max (3,), mean norm."""
    e = np.asarray(p, float) - np.asarray(ref, float)
    return {"rms": np.sqrt(np.mean(e * e, axis=0)), "max": np.max(np.abs(e), axis=0),
            "mean_norm": float(np.mean(np.linalg.norm(e, axis=1))), "err": e}


def nearest_path_error(p, ref):
    """Per-axis error of every point of p to its nearest reference point (timing-free tracking error)."""
    p = np.asarray(p, float)
    ref = np.asarray(ref, float)
    d = np.linalg.norm(p[:, None, :] - ref[None, :, :], axis=2)
    k = np.argmin(d, axis=1)
    return tracking_error(p, ref[k])


def deviation(t_a, p_a, t_b, p_b):
    """Max and RMS distance (m) between two timed paths, b sampled at a's times inside b's span."""
    t_a = np.asarray(t_a, float)
    inside = (t_a >= t_b[0]) & (t_a <= t_b[-1])
    if not np.any(inside):
        return float("nan"), float("nan")
    d = np.linalg.norm(np.asarray(p_a)[inside] - interp_at(t_b, p_b, t_a[inside]), axis=1)
    return float(np.max(d)), float(np.sqrt(np.mean(d * d)))


def max_speed(t, q):
    """Max |dq/dt| per joint (9,) by finite differences."""
    t = np.asarray(t, float)
    q = np.asarray(q, float)
    if len(t) < 2:
        return np.zeros(q.shape[1])
    dt = np.diff(t)
    ok = dt > 1e-9
    v = np.diff(q, axis=0)[ok] / dt[ok, None]
    return np.max(np.abs(v), axis=0) if len(v) else np.zeros(q.shape[1])
