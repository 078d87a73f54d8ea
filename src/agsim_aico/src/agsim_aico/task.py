"""Task variables y_i = phi_i(x) with Jacobians J_i (3.1.52-3.1.54).

A task is evaluated on the current estimate trajectory X_hat (T+1, n) at time indices ``ts`` and
returns phi (k, p) and J (k, p, n). Most tasks only read X_hat[ts]; pairwise ones (the omega bound)
also read a neighbour, held fixed at its current estimate.
"""
import numpy as np


class Task:
    """Base class: ``dim`` (p) and ``evaluate(X, ts) -> (phi, J)``."""

    dim = 1
    name = "task"

    def evaluate(self, X, ts):
        raise NotImplementedError

    def active(self, X, ts):
        """False when the task certainly contributes nothing at X[ts] (lets the solver skip it)."""
        return True

    def __call__(self, x):
        """phi and J at one state (convenience for notebooks and tests)."""
        X = np.atleast_2d(np.asarray(x, float))
        phi, J = self.evaluate(X, np.array([0]))
        return phi[0], J[0]


class LinearTask(Task):
    """phi(x) = C x (+ d): joint-state targets, the unicycle's position (5.2.12) and speed (5.2.15)."""

    def __init__(self, C, d=None, name="linear"):
        self.C = np.atleast_2d(np.asarray(C, float))
        self.d = np.zeros(self.C.shape[0]) if d is None else np.asarray(d, float)
        self.dim, self.name = self.C.shape[0], name

    def evaluate(self, X, ts):
        Xt = X[ts]
        return Xt @ self.C.T + self.d, np.broadcast_to(self.C, (len(ts),) + self.C.shape)


def state_select(n, indices, name="state"):
    """phi(x) = x[indices] (e.g. the joint vector, or [x, y] of the unicycle)."""
    C = np.zeros((len(indices), n))
    C[np.arange(len(indices)), list(indices)] = 1.0
    return LinearTask(C, name=name)


class JointLimits(Task):
    """Joint limits as a task cost: phi_j = q_j - (upper_j - m) at or above, q_j - (lower_j + m) at or below, else 0.

    Target 0; ``margin`` m starts the penalty inside the limits. The solver projects x_hat onto the
    limits, so a component that the belief pushes beyond its limit sits exactly on it: the task is
    active there too (>=, not >), and its message r = rho * bound, R = rho e_j e_j^T (3.1.53-3.1.54)
    holds b_t on the bound instead of vanishing. (Counting only strict excess, the message at a
    clamped point is zero: the limit never acts, and the clamp of the result moves the plan.)
    """

    name = "joint_limits"

    def __init__(self, lower, upper, margin=0.0):
        self.lo = np.asarray(lower, float) + margin
        self.hi = np.asarray(upper, float) - margin
        self.dim = len(self.lo)

    def active(self, X, ts):
        Xt = X[ts]
        return bool((Xt >= self.hi).any() or (Xt <= self.lo).any())

    def evaluate(self, X, ts):
        Xt = X[ts]
        over, under = Xt >= self.hi, Xt <= self.lo
        phi = np.where(over, Xt - self.hi, 0.0) + np.where(under, Xt - self.lo, 0.0)
        J = np.zeros((len(ts), self.dim, X.shape[1]))
        idx = np.arange(self.dim)
        J[:, idx, idx] = (over | under).astype(float)
        return phi, J
