"""Unicycle planning problems of Sec. 5.2 (state extension: X = [x, y, theta, v], u = omega).

Precisions as in 5.2.2: rho_1 = 1e-2 for t < T and 1e2 at T (reaching) or 1e2 at every t (tracking);
rho_2 = rho_3 = rho_4 = 1e5 (collision, speed equality, omega bound).
"""
import numpy as np

from agsim_aico.problem import Problem, reach_precision
from agsim_aico.unicycle_model import UnicycleModel
from agsim_aico.unicycle_tasks import CircleCollision, OmegaBound, position_task, speed_task


def _base(start, T, h, omega_bounds, mu, gamma, obstacles, eps, Q, rho_c, rho_speed=None):
    w_lo, w_hi = omega_bounds
    # the omega bound y_4 (cost rho_4 y_4^2, y_4 in rad/s) enters the transition as a bounded control prior
    model = UnicycleModel(h=h, mu=mu, gamma=gamma, Q=Q, u_bounds=([w_lo], [w_hi]), bound_precision=rho_c)
    x0 = np.asarray(start, float)
    prob = Problem(model, x0, T)
    prob.add(speed_task(), [x0[3]], rho_c if rho_speed is None else rho_speed)
    prob.add(OmegaBound(h, w_lo, w_hi), [0.0], rho_c)
    prob.constrain("omega_bound", lambda X: omega_violation(X, h, w_lo, w_hi), tol=1e-3 * max(abs(w_lo), abs(w_hi)))
    prob.constrain("speed", lambda X: float(np.max(np.abs(X[:, 3] - x0[3]))), tol=1e-2 * abs(x0[3]) + 1e-9)
    if obstacles is not None and len(obstacles):
        obs = np.asarray(obstacles, float).reshape(-1, 3)
        col = CircleCollision(obs[:, :2], obs[:, 2], eps)
        prob.add(col, [0.0], rho_c)
        # hard: no state may come closer than the safety distance eps to an obstacle (issue 11: 100 %;
        # solver.solve_hard raises the collision precision until it holds)
        prob.constrain("collision", lambda X: float(max(0.0, np.max(eps - col.distances(X)))), tol=1e-6 * eps)
        prob.collision = col
    return prob


def omega_violation(X, h, w_lo, w_hi):
    """max_t of how far (theta_{t+1} - theta_t) / h lies outside [w_lo, w_hi] (rad/s)."""
    w = np.diff(X[:, 2]) / h
    return float(max(0.0, np.max(w - w_hi), np.max(w_lo - w)))


def reach_problem(start, goal, T, h=0.01, omega_bounds=(-3.14, 3.14), mu=0.0, gamma=0.0, obstacles=None,
                  eps=1.0, Q=None, rho_path=1e-2, rho_final=1e2, rho_c=1e5, goal_tol=0.1, rho_speed=None):
    """Target reaching (experiments 7-10). ``obstacles``: rows (cx, cy, radius); ``eps``: safety distance.
    ``rho_speed``: precision of the speed equality y_3 (default rho_c; the thesis' public code: 1e13)."""
    prob = _base(start, T, h, omega_bounds, mu, gamma, obstacles, eps, Q, rho_c, rho_speed)
    goal = np.asarray(goal, float)
    prob.add(position_task(), goal, reach_precision(T, rho_path, rho_final))
    # soft (reported only): how far beyond goal_tol the end lies from the goal
    prob.constrain("goal_beyond_tol", lambda X: float(max(0.0, np.linalg.norm(X[-1, :2] - goal) - goal_tol)),
                   tol=0.0, hard=False)
    prob.goal = goal
    return prob


def tracking_problem(start, reference, h=0.01, omega_bounds=(-10, 10), mu=0.0, gamma=0.0, obstacles=None, eps=1.0,
                     Q=None, rho=1e2, rho_c=1e5):
    """Reference tracking (experiment 11): y*_t = reference[t] (T+1, 2), rho_1 = rho at every t."""
    ref = np.asarray(reference, float)
    T = len(ref) - 1
    prob = _base(start, T, h, omega_bounds, mu, gamma, obstacles, eps, Q, rho_c)
    prob.add(position_task(), ref, rho)
    return prob


def resample_path(P, N):
    """N points at uniform arc length along the polyline P (k, 2)."""
    P = np.asarray(P, float)
    s = np.r_[0, np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))]
    u = np.linspace(0, s[-1], N)
    return np.stack([np.interp(u, s, P[:, i]) for i in range(P.shape[1])], 1)
