"""Unicycle with state extension (5.2.1-5.2.11): X = [x, y, theta, v], u = [omega].

Continuous f(X, omega) = [v cos(theta) + mu, v sin(theta) + gamma, omega, 0] (5.2.1 with v_dot = 0,
the equality-constrained speed moved into the state, Sec. 3.3). Linearised as in 5.2.6-5.2.9:
A_t = I + h df/dX, a_t = h (f(X_t) - df/dX X_t), B_t = h [0, 0, 1, 0]^T, H_t = 1 (5.2.11).
(5.2.6 prints J_x with a factor h and 5.2.7 multiplies by h again; the Euler linearisation has one h.)

Q (5.2.10) must keep Q + B H^-1 B^T invertible: the default diag(1e-6, 1e-6, 0, 1e-6) is a small
Brownian noise on x, y (as in 5.2.1) and on the extended state v; none on theta, so that omega alone
turns the unicycle and its bounds hold.
``u_bounds`` = (omega_min, omega_max) adds constrained AICO's bounded control prior (see Model).
mu, gamma are constants or callables mu(x, y), gamma(x, y) (their gradients are ignored in A_t).
"""
import numpy as np

from agsim_aico.model import Model


class UnicycleModel(Model):
    def __init__(self, h=0.01, mu=0.0, gamma=0.0, Q=None, H=None, u_bounds=None, bound_precision=1e3):
        super().__init__(4, 1, h, np.diag([1e-6, 1e-6, 0.0, 1e-6]) if Q is None else Q, H)
        self.mu, self.gamma = mu, gamma
        if u_bounds is not None:
            self.set_control_bounds(*u_bounds, bound_precision)

    def _dist(self, X):
        mu = self.mu(X[:, 0], X[:, 1]) if callable(self.mu) else np.full(len(X), float(self.mu))
        ga = self.gamma(X[:, 0], X[:, 1]) if callable(self.gamma) else np.full(len(X), float(self.gamma))
        return mu, ga

    def f(self, X, U):
        X = np.atleast_2d(X)
        mu, ga = self._dist(X)
        th, v = X[:, 2], X[:, 3]
        return np.stack([v * np.cos(th) + mu, v * np.sin(th) + ga, np.asarray(U)[:, 0], np.zeros(len(X))], axis=1)

    def jacobians(self, X, U):
        X = np.atleast_2d(X)
        th, v = X[:, 2], X[:, 3]
        fx = np.zeros((len(X), 4, 4))
        fx[:, 0, 2], fx[:, 0, 3] = -v * np.sin(th), np.cos(th)
        fx[:, 1, 2], fx[:, 1, 3] = v * np.cos(th), np.sin(th)
        fu = np.zeros((len(X), 4, 1))
        fu[:, 2, 0] = 1.0
        return fx, fu

    def controls(self, X):
        """omega_t = (theta_{t+1} - theta_t) / h."""
        return np.diff(np.asarray(X, float)[:, 2:3], axis=0) / self.h
