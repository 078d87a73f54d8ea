"""Dynamics models: the linearisation A_t, a_t, B_t and the noise/control terms Q_t, H_t.

Every model discretises x_{t+1} = x_t + h f(x_t, u_t) + xi (3.1.2) and linearises it at a point
(x_bar, u_bar = 0, the zero-mean control prior of AICO) as x_{t+1} = A_t x_t + a_t + B_t u_t
(3.1.12) with

    A_t = I + h df/dx            (3.1.13)
    B_t = h df/du                (3.1.14; the h makes u a rate, as in 5.2.9)
    a_t = h (f - df/dx x_bar)    (3.1.15, u_bar = 0)

Batched: ``linearize(X)`` takes X of shape (N, n) and returns A (N, n, n), a (N, n), B (N, n, m).
"""
import numpy as np


class Model:
    """Base class. Subclasses set n, m, h, Q (n x n), H (m x m) and implement ``f`` and ``jacobians``."""

    #: True when A_t, a_t, B_t do not depend on the linearisation point (lets the solver skip work).
    linear = False
    lower = None  # optional state bounds (n,), clamped in x_hat and in the result
    upper = None
    u_lower = None  # optional control bounds (m,): constrained AICO's prior (3.2.1-3.2.2), see control_prior
    u_upper = None
    bound_hysteresis = 0.0

    def __init__(self, n, m, h, Q=None, H=None):
        self.n, self.m, self.h = int(n), int(m), float(h)
        self.Q = np.zeros((n, n)) if Q is None else np.atleast_2d(np.asarray(Q, float))
        self.H = np.eye(m) if H is None else np.atleast_2d(np.asarray(H, float))
        if self.Q.shape != (n, n) or self.H.shape != (m, m):
            raise ValueError(f"Q must be {n}x{n} and H {m}x{m}")
        if not np.all(np.linalg.eigvalsh(self.H) > 0):
            raise ValueError("H must be positive definite")
        self.Hinv = np.linalg.inv(self.H)

    # -- to implement -------------------------------------------------------------------------
    def f(self, X, U):
        """Continuous dynamics f(x, u), batched: X (N, n), U (N, m) -> (N, n)."""
        raise NotImplementedError

    def jacobians(self, X, U):
        """(df/dx (N, n, n), df/du (N, n, m)) at (X, U)."""
        raise NotImplementedError

    # -- provided ------------------------------------------------------------------------------
    def step(self, X, U):
        """Noise-free Euler step x + h f(x, u) (3.1.2); X (N, n) or (n,)."""
        X = np.asarray(X, float)
        one = X.ndim == 1
        X2, U2 = np.atleast_2d(X), np.atleast_2d(np.asarray(U, float)).reshape(len(np.atleast_2d(X)), self.m)
        out = X2 + self.h * self.f(X2, U2)
        return out[0] if one else out

    def linearize(self, X):
        """A_t, a_t, B_t (3.1.13-3.1.15) at the rows of X (N, n), with u_bar = 0."""
        X = np.atleast_2d(np.asarray(X, float))
        U = np.zeros((len(X), self.m))
        fx, fu = self.jacobians(X, U)
        eye = np.eye(self.n)
        A = eye + self.h * fx
        B = self.h * fu
        a = self.h * (self.f(X, U) - np.einsum("tij,tj->ti", fx, X))
        return A, a, B

    def W(self, B):
        """Transition covariance Q + B H^-1 B^T of the control-marginalised prior (3.1.34)."""
        return self.Q + np.einsum("...ik,kl,...jl->...ij", B, self.Hinv, B)

    def set_control_bounds(self, u_lower, u_upper, precision):
        """Bound the controls by constrained AICO's prior N[h_t, H_hat_t] (3.2.1-3.2.2), penalty ``precision``."""
        self.u_lower, self.u_upper = np.asarray(u_lower, float), np.asarray(u_upper, float)
        self.bound_precision = float(precision)

    def control_prior(self, U):
        """(h_t (N, m), H_hat_t (N, m, m)) for estimated controls U (N, m) (3.2.1-3.2.2).

        H^U (H^L) is ``bound_precision`` on the components of U above u_max (below u_min), else 0 (an
        optional band of ``bound_hysteresis`` times the range inside the bound also counts as active; 0 by
        default: an active step settles just outside its bound, so it stays active, and a step whose
        unconstrained optimum lies inside is pulled to just inside, so it is released):
        h_t = H^U u_max + H^L u_min, H_hat_t = H + H^U + H^L.
        """
        N = len(U)
        kap = self.bound_precision
        band = self.bound_hysteresis * (self.u_upper - self.u_lower)
        up, lo = (U > self.u_upper - band) * kap, (U < self.u_lower + band) * kap
        Hh = np.broadcast_to(self.H, (N, self.m, self.m)).copy()
        idx = np.arange(self.m)
        Hh[:, idx, idx] += up + lo
        return up * self.u_upper + lo * self.u_lower, Hh

    def bounded_transition(self, A, a, B, U):
        """Transition mean offset and covariance with the bounded prior: a + B H_hat^-1 h, Q + B H_hat^-1 B^T."""
        h, Hh = self.control_prior(U)
        Hhinv = np.linalg.inv(Hh)
        return a + np.einsum("tik,tkl,tl->ti", B, Hhinv, h), self.Q + np.einsum("tik,tkl,tjl->tij", B, Hhinv, B)

    def controls(self, X):
        """Controls that explain a state sequence: least-squares u_t from x_{t+1} - A_t x_t - a_t = B_t u_t."""
        X = np.asarray(X, float)
        A, a, B = self.linearize(X[:-1])
        d = X[1:] - np.einsum("tij,tj->ti", A, X[:-1]) - a
        return np.stack([np.linalg.lstsq(B[t], d[t], rcond=None)[0] for t in range(len(d))])

    def clamp(self, X):
        """Clip states to the model's bounds (if any)."""
        if self.lower is None:
            return X
        return np.clip(X, self.lower, self.upper)


class LinearModel(Model):
    """Time-invariant x_{t+1} = A x_t + a + B u_t (used for the exact-optimum tests)."""

    linear = True

    def __init__(self, A, a, B, Q=None, H=None, h=1.0):
        A, B = np.atleast_2d(np.asarray(A, float)), np.atleast_2d(np.asarray(B, float))
        super().__init__(A.shape[0], B.shape[1], h, Q, H)
        self.A, self.a, self.B = A, np.asarray(a, float).ravel(), B

    def linearize(self, X):
        N = len(np.atleast_2d(X))
        return (np.broadcast_to(self.A, (N, self.n, self.n)), np.broadcast_to(self.a, (N, self.n)),
                np.broadcast_to(self.B, (N, self.n, self.m)))

    def step(self, X, U):
        return np.asarray(X) @ self.A.T + self.a + np.asarray(U) @ self.B.T

    def f(self, X, U):
        return (self.step(X, U) - X) / self.h

    def jacobians(self, X, U):
        N = len(X)
        return (np.broadcast_to((self.A - np.eye(self.n)) / self.h, (N, self.n, self.n)),
                np.broadcast_to(self.B / self.h, (N, self.n, self.m)))


class GenericModel(Model):
    """A user's f(x, u) with its Jacobians (or central finite differences when none are given).

    ``f(x, u)``, ``dfdx(x, u)``, ``dfdu(x, u)`` take single vectors; batching is a loop.
    """

    def __init__(self, f, n, m, h, dfdx=None, dfdu=None, Q=None, H=None, fd_step=1e-6):
        super().__init__(n, m, h, Q, H)
        self._f, self._fx, self._fu, self.eps = f, dfdx, dfdu, fd_step

    def f(self, X, U):
        return np.array([np.asarray(self._f(x, u), float) for x, u in zip(X, U)])

    def _fd(self, x, u, wrt):
        z = (x, u)[wrt]
        cols = []
        for i in range(len(z)):
            dz = np.zeros(len(z))
            dz[i] = self.eps
            args_p = (x + dz, u) if wrt == 0 else (x, u + dz)
            args_m = (x - dz, u) if wrt == 0 else (x, u - dz)
            cols.append((np.asarray(self._f(*args_p)) - np.asarray(self._f(*args_m))) / (2 * self.eps))
        return np.stack(cols, axis=1)

    def jacobians(self, X, U):
        fx = np.array([self._fx(x, u) if self._fx else self._fd(x, u, 0) for x, u in zip(X, U)], float)
        fu = np.array([self._fu(x, u) if self._fu else self._fd(x, u, 1) for x, u in zip(X, U)], float)
        return fx.reshape(len(X), self.n, self.n), fu.reshape(len(X), self.n, self.m)
