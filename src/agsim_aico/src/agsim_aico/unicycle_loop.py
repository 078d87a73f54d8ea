"""Unicycle experiments 10-11 closed loop: a plan made WITHOUT the disturbance, executed on the disturbed
unicycle (5.2.1 with the flow mu, gamma), three columns (issue 15):

- open loop: the plan's controls omega_t = (theta_{t+1} - theta_t) / h applied blind;
- feedback law: constrained AICO's u_t = o_t + O_t x_t (agsim_aico.control, 3.2.17) around the plan;
- receding horizon: every ``every`` steps, replan from the measured state over the remaining horizon
  (shrinking to T; warm start: the previous plan shifted) with the MODEL CORRECTED by the disturbance
  estimate: the one-step prediction error x_{t+1} - step(x_t, u_t) of the nominal model is h (mu, gamma),
  low-passed over the steps seen (the arm's receding horizon corrects the goal instead: there the
  disturbance is a force the kinematic model cannot hold; here it is a drift the model has terms for).

``compare_reach`` (experiment 10) and ``compare_tracking`` (experiment 11) return a ``LoopRun`` per column.
"""
import time
from dataclasses import dataclass, field

import numpy as np

from agsim_aico import unicycle
from agsim_aico.control import feedback_law, rollout
from agsim_aico.solver import AICO
from agsim_aico.unicycle_model import UnicycleModel


@dataclass
class LoopRun:
    name: str
    X: np.ndarray                 # (T+1, 4) executed states
    error: float                  # reach: final distance to the goal; tracking: max distance to the reference
    final_error: float
    min_clearance: float = float("nan")   # m to the nearest obstacle's surface (nan: no obstacles)
    cycles: dict = field(default_factory=dict)
    estimate: tuple = (0.0, 0.0)  # the receding horizon's last (mu, gamma) estimate


def _controls(X, h):
    return np.diff(np.asarray(X)[:, 2:3], axis=0) / h


def _clearance(X, obstacles):
    if obstacles is None or not len(obstacles):
        return float("nan")
    ob = np.asarray(obstacles, float)
    d = np.linalg.norm(X[:, None, :2] - ob[None, :, :2], axis=2) - ob[None, :, 2]
    return float(d.min())


def _run(name, X, target, obstacles, tracking, **kw):
    e = np.linalg.norm(X[:, :2] - target, axis=1) if tracking else np.linalg.norm(X[-1, :2] - target)
    err = float(np.max(e)) if tracking else float(e)
    fin = float(e[-1]) if tracking else float(e)
    return LoopRun(name, X, err, fin, _clearance(X, obstacles), **kw)


def compare(make_problem, x0, T, h, mu, gamma, target, obstacles=None, tracking=False, every=10, filter_steps=5,
            options=None):
    """Three columns on the plant with flow (mu, gamma); ``make_problem(start, t0, T_rem, mu, gamma)`` builds
    the problem from ``start`` at step ``t0`` over ``T_rem`` steps; ``target``: goal (2,) or reference
    (T+1, 2). Returns {name: LoopRun}."""
    opts = dict(options or {})
    plant = UnicycleModel(h=h, mu=mu, gamma=gamma)
    nominal = UnicycleModel(h=h)
    prob = make_problem(x0, 0, T, 0.0, 0.0)
    res = AICO(prob, **opts).solve()
    out = {}
    # open loop
    U = _controls(res.trajectory, h)
    X = [np.asarray(x0, float)]
    for t in range(T):
        X.append(plant.step(X[-1], U[t]))
    out["open"] = _run("open", np.array(X), target, obstacles, tracking)
    # feedback law
    Xl, _ = rollout(prob.model, x0, feedback_law(prob, res), step=plant.step)
    out["law"] = _run("law", Xl, target, obstacles, tracking)
    # receding horizon, model corrected by the estimated flow
    X = [np.asarray(x0, float)]
    est = np.zeros(2)
    seen = 0
    plan_t0, plan_X = 0, res.trajectory
    solve, sweeps = [], []
    for t in range(T):
        if t > 0 and t % every == 0 and T - t >= 2:
            t_rem = T - t
            p = make_problem(X[-1], t, t_rem, float(est[0]), float(est[1]))
            init = plan_X[t - plan_t0: t - plan_t0 + t_rem + 1].copy()
            if len(init) == t_rem + 1:
                init[0] = X[-1]
            else:
                init = None
            w = time.perf_counter()
            r = AICO(p, **opts).solve(init)
            solve.append(time.perf_counter() - w)
            sweeps.append(r.sweeps)
            plan_t0, plan_X = t, r.trajectory
        u = _controls(plan_X[t - plan_t0: t - plan_t0 + 2], h)[0]
        x1 = plant.step(X[-1], u)
        resid = (x1 - nominal.step(X[-1], u))[:2] / h      # = (mu, gamma) under this plant
        seen += 1
        est += (resid - est) / min(seen, filter_steps)
        X.append(x1)
    cyc = {"cycles": len(solve), "solve_median": float(np.median(solve)) if solve else 0.0,
           "solve_max": float(np.max(solve)) if solve else 0.0,
           "sweeps_median": float(np.median(sweeps)) if sweeps else 0.0}
    out["rh"] = _run("rh", np.array(X), target, obstacles, tracking, cycles=cyc,
                     estimate=(float(est[0]), float(est[1])))
    return out, prob, res


def compare_reach(goal, T, mu, gamma, start, eps, omega_bounds=(-3.14, 3.14), every=10, options=None, **kw):
    """Experiment 10 closed loop: reach ``goal`` at T (h 0.01) under (mu, gamma) unknown to the first plan."""
    def make(x, t0, t_rem, m, g):
        return unicycle.reach_problem(x, goal, t_rem, omega_bounds=omega_bounds, mu=m, gamma=g, eps=eps, **kw)
    return compare(make, start, T, 0.01, mu, gamma, np.asarray(goal, float), every=every, options=options)


def compare_tracking(reference, mu, gamma, start, obstacles, eps, omega_bounds=(-10.0, 10.0), every=10,
                     options=None):
    """Experiment 11 closed loop: track ``reference`` (T+1, 2) under (mu, gamma) unknown to the first plan."""
    ref = np.asarray(reference, float)

    def make(x, t0, t_rem, m, g):
        return unicycle.tracking_problem(x, ref[t0:t0 + t_rem + 1], omega_bounds=omega_bounds, mu=m, gamma=g,
                                         obstacles=obstacles, eps=eps)
    return compare(make, start, len(ref) - 1, 0.01, mu, gamma, ref, obstacles=obstacles, tracking=True, every=every,
                   options=options)
