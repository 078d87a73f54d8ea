"""Unicycle task variables (5.2.12-5.2.16): position, circle collision danger, speed, omega bound."""
import numpy as np

from agsim_aico.task import Task, state_select


def position_task():
    """y_1 = [x, y] (5.2.12)."""
    return state_select(4, [0, 1], name="position")


def speed_task():
    """y_3 = v (5.2.15): target = the equality-constrained speed."""
    return state_select(4, [3], name="speed")


class CircleCollision(Task):
    """y_2 = sum_i p_i, p_i = (d_i - eps)^2 if d_i < eps else 0 (5.2.13-5.2.14), target 0.

    d_i = |[x, y] - c_i| - radius_i: distance from the robot (a point) to circle i's boundary.
    """

    dim = 1
    name = "collision"

    def __init__(self, centers, radii, eps):
        self.c = np.atleast_2d(np.asarray(centers, float)).reshape(-1, 2)
        self.rad = np.broadcast_to(np.asarray(radii, float), (len(self.c),)).copy()
        self.eps = float(eps)

    def distances(self, X):
        """d_i for every state row: (N, n_obstacles)."""
        diff = np.asarray(X)[:, None, :2] - self.c[None]
        return np.linalg.norm(diff, axis=2) - self.rad

    def evaluate(self, X, ts):
        diff = X[ts][:, None, :2] - self.c[None]
        dist = np.maximum(np.linalg.norm(diff, axis=2), 1e-9)
        d = dist - self.rad
        act = d < self.eps
        phi = np.where(act, (d - self.eps) ** 2, 0.0).sum(1, keepdims=True)
        g = np.where(act, 2 * (d - self.eps), 0.0)[:, :, None] * diff / dist[:, :, None]
        J = np.zeros((len(ts), 1, X.shape[1]))
        J[:, 0, :2] = g.sum(1)
        return phi, J


class OmegaBound(Task):
    """y_4 (5.2.16) divided by h, in rad/s: w_min - w if w < w_min, w - w_max if w > w_max, else 0,
    w = (theta_{t+1} - theta_t) / h (t < T).

    (5.2.16 measures the excess of theta_{t+1} - theta_t in rad; with rho_4 = 1e5 that is a penalty of
    only rho_4 h^2 = 10 per (rad/s)^2 of excess at h = 0.01, too weak to hold the bound, so y_4 is
    taken in rad/s.) This is a pairwise term, a function of (x_t, x_{t+1}) and so of the control
    omega_t: ``pairwise = True`` keeps it out of the (unary) task messages, and the solver imposes it
    inside the transition factor as constrained AICO's bounded control prior (3.2.1-3.2.2) with
    H^U, H^L = rho_4 on the active steps: the same cost rho_4 y_4^2. Its Jacobian (theta_{t+1} held
    fixed) is given for inspection. Target 0.
    """

    dim = 1
    name = "omega_bound"
    pairwise = True

    def __init__(self, h, w_min, w_max):
        self.h, self.w_min, self.w_max = float(h), float(w_min), float(w_max)
        self.lo, self.hi = h * float(w_min), h * float(w_max)

    def evaluate(self, X, ts):
        ts = np.asarray(ts)
        T = len(X) - 1
        nxt = np.minimum(ts + 1, T)
        w = (X[nxt, 2] - X[ts, 2]) / self.h
        below, above = (w < self.w_min) & (ts < T), (w > self.w_max) & (ts < T)
        phi = np.where(below, self.w_min - w, 0.0) + np.where(above, w - self.w_max, 0.0)
        J = np.zeros((len(ts), 1, X.shape[1]))
        J[:, 0, 2] = (np.where(below, 1.0, 0.0) + np.where(above, -1.0, 0.0)) / self.h
        return phi[:, None], J
