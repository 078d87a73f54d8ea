"""A planning problem: model, start x_0, horizon T, task terms (task, y*_{0:T}, rho_{0:T}) and constraints.

The trajectory cost that AICO minimises (twice the negative log posterior of 3.1.40):

    C(x_{0:T}) = sum_t sum_i rho_{i,t} |y*_{i,t} - phi_i(x_t)|^2 + sum_{t<T} d_t^T (Q + B_t H^-1 B_t^T)^-1 d_t,

d_t = x_{t+1} - (x_t + h f(x_t, 0)). With Q = 0 and an invertible B the second sum is the control cost
sum_t u_t^T H u_t of 3.1.19.
"""
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Term:
    """One task variable with its targets y*_{0:T} (T+1, p) and precisions rho_{0:T} (T+1,)."""

    task: object
    target: np.ndarray
    precision: np.ndarray


@dataclass
class Constraint:
    """A named check ``fn(X) -> violation >= 0`` (0 when satisfied); ``hard`` ones decide convergence."""

    name: str
    fn: object
    tol: float = 1e-6
    hard: bool = True


def reach_precision(T, rho_path, rho_final):
    """rho_t = rho_path for t < T and rho_final at T (5.1.2 text, 5.2.2 text)."""
    rho = np.full(T + 1, float(rho_path))
    rho[T] = rho_final
    return rho


@dataclass
class Problem:
    model: object
    x0: np.ndarray
    T: int
    terms: list = field(default_factory=list)
    constraints: list = field(default_factory=list)

    def __post_init__(self):
        self.x0 = np.asarray(self.x0, float).ravel()
        if self.x0.shape != (self.model.n,) or not np.all(np.isfinite(self.x0)):
            raise ValueError(f"x0 must be {self.model.n} finite numbers")
        if int(self.T) < 1:
            raise ValueError(f"T must be >= 1, got {self.T}")
        self.T = int(self.T)

    def add(self, task, target, precision):
        """Add a task term; ``target`` (p,) or (T+1, p), ``precision`` scalar or (T+1,)."""
        y = np.broadcast_to(np.asarray(target, float), (self.T + 1, task.dim)).copy()
        rho = np.broadcast_to(np.asarray(precision, float), (self.T + 1,)).copy()
        if not (np.all(np.isfinite(y)) and np.all(np.isfinite(rho)) and np.all(rho >= 0)):
            raise ValueError(f"task '{task.name}': targets must be finite and precisions finite and >= 0")
        self.terms.append(Term(task, y, rho))
        return self

    def constrain(self, name, fn, tol=1e-6, hard=True):
        self.constraints.append(Constraint(name, fn, tol, hard))
        return self

    def task_messages(self, X, ts):
        """r_t, R_t (3.1.53-3.1.54) at x_hat = X[ts]: (k, n), (k, n, n)."""
        n = self.model.n
        if len(ts) == 1:  # one time step (first sweep, repeated slices): plain matrix products
            return self._task_message_one(X, ts)
        r = np.zeros((len(ts), n))
        R = np.zeros((len(ts), n, n))
        Xt = X[ts]
        for term in self.terms:
            if getattr(term.task, "pairwise", False):  # enters through the transition (see OmegaBound)
                continue
            rho = term.precision[ts]
            if not np.any(rho) or not term.task.active(X, ts):
                continue
            phi, J = term.task.evaluate(X, ts)
            e = term.target[ts] - phi + np.einsum("kpn,kn->kp", J, Xt)
            r += rho[:, None] * np.einsum("kpn,kp->kn", J, e)
            R += rho[:, None, None] * np.einsum("kpn,kpm->knm", J, J)
        return r, R

    def _task_message_one(self, X, ts):
        t = int(ts[0])
        n = self.model.n
        r, R = np.zeros(n), np.zeros((n, n))
        x = X[t]
        for term in self.terms:
            rho = float(term.precision[t])
            if rho == 0.0 or getattr(term.task, "pairwise", False) or not term.task.active(X, ts):
                continue
            phi, J = term.task.evaluate(X, ts)
            J = J[0]
            r += rho * (J.T @ (term.target[t] - phi[0] + J @ x))
            R += rho * (J.T @ J)
        return r[None], R[None]

    def cost(self, X):
        """(total, {'control': ..., task name: ...}) of trajectory X (T+1, n)."""
        X = np.asarray(X, float)
        ts = np.arange(self.T + 1)
        parts = {}
        for term in self.terms:
            phi, _ = term.task.evaluate(X, ts)
            c = float(np.sum(term.precision * np.sum((term.target - phi) ** 2, axis=1)))
            parts[term.task.name] = parts.get(term.task.name, 0.0) + c
        parts["control"] = self.transition_cost(X)
        return float(sum(parts.values())), parts

    def transition_cost(self, X):
        """sum_t d_t^T W_t^-1 d_t, d_t = x_{t+1} - A_t x_t - a_t (the control cost u^T H u when Q = 0)."""
        m = self.model
        A, a, B = m.linearize(X[:-1])
        d = X[1:] - (np.einsum("tij,tj->ti", A, X[:-1]) + a)
        if getattr(m, "linear", False):
            if getattr(self, "_Winv_lin", None) is None:
                self._Winv_lin = np.linalg.inv(m.W(B[0]))
            return float(np.einsum("ti,ij,tj->", d, self._Winv_lin, d))
        Winv = np.linalg.inv(m.W(B))
        return float(np.einsum("ti,tij,tj->", d, Winv, d))

    def violations(self, X):
        """{name: violation} of every constraint at X."""
        return {c.name: float(c.fn(X)) for c in self.constraints}
