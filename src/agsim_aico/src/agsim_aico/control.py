"""Constrained AICO's control inference (3.2.1-3.2.20): the feedback law u_t = o_t + O_t x_t.

From the converged backward messages and task messages, with v_bar_{t+1} = V_{t+1}^-1 v_{t+1} + r_{t+1}
(3.2.13) and V_bar_{t+1} = V_{t+1}^-1 + R_{t+1} (3.2.14), the control posterior (3.2.15-3.2.16) is

    p(u_t | x_t) = N(u_t | M_t^-1 [h_t + B_t^T G_t (V_bar^-1 v_bar - A_t x_t - a_t)], M_t^-1),
    G_t = (Q_t + V_bar_{t+1}^-1)^-1,   M_t = H_hat_t + B_t^T G_t B_t,

with constrained AICO's prior N[h_t, H_hat_t] (3.2.1-3.2.2: h_t = H^U u_max + H^L u_min,
H_hat_t = H + H^U + H^L, H^U and H^L active where the nominal control leaves its bounds). Its mean
is u_t = o_t + O_t x_t (3.2.17) with

    o_t = M_t^-1 [h_t + B_t^T G_t (V_bar^-1 v_bar - a_t)]   (3.2.18),   O_t = -M_t^-1 B_t^T G_t A_t   (3.2.19).

(3.2.20 prints M_t without the prior term H_hat_t; the marginal needs it, and without it M_t is
singular whenever B_t^T G_t B_t is.) G_t and G_t V_bar^-1 are evaluated as (I + V_bar Q)^-1 V_bar and
(I + V_bar Q)^-1, which also hold when V_bar is singular (e.g. Q = 0 and a rank-3 R_T).
"""
from dataclasses import dataclass

import numpy as np


@dataclass
class FeedbackLaw:
    """u_t = clip(o_t + O_t x_t, u_lower, u_upper) for t = 0..T-1."""

    o: np.ndarray        # (T, m)
    O: np.ndarray        # (T, m, n)  # noqa: E741
    u_lower: np.ndarray = None
    u_upper: np.ndarray = None

    def __call__(self, t, x):
        u = self.o[t] + self.O[t] @ x
        if self.u_lower is not None:
            u = np.clip(u, self.u_lower, self.u_upper)
        return u


def feedback_law(problem, result, u_lower=None, u_upper=None):
    """The feedback law (3.2.17-3.2.19) around ``result``'s trajectory; bounds default to the model's."""
    m = problem.model
    X, msg = result.trajectory, result.messages
    T, n = problem.T, m.n
    A, a, B = m.linearize(X[:-1])
    lo = m.u_lower if u_lower is None else np.asarray(u_lower, float)
    hi = m.u_upper if u_upper is None else np.asarray(u_upper, float)
    U0 = m.controls(X)
    if lo is not None and m.u_lower is not None:
        h, Hh = m.control_prior(U0)
    else:
        h, Hh = np.zeros((T, m.m)), np.broadcast_to(m.H, (T, m.m, m.m))
    Vb = msg["Vinv"][1:] + msg["R"][1:]
    vb = msg["vinv"][1:] + msg["r"][1:]
    K = np.eye(n) + Vb @ m.Q                      # I + V_bar Q
    G = np.linalg.solve(K, Vb)                    # (Q + V_bar^-1)^-1
    Gv = np.linalg.solve(K, vb[..., None])[..., 0]  # (Q + V_bar^-1)^-1 V_bar^-1 v_bar
    Bt = np.swapaxes(B, 1, 2)
    M = Hh + Bt @ G @ B
    rhs_o = h + np.einsum("tmn,tn->tm", Bt, Gv - np.einsum("tij,tj->ti", G, a))
    o = np.linalg.solve(M, rhs_o[..., None])[..., 0]
    O = -np.linalg.solve(M, Bt @ G @ A)  # noqa: E741
    return FeedbackLaw(o, O, lo, hi)


def rollout(model, x0, law, T=None, step=None):
    """Closed-loop execution x_{t+1} = step(x_t, law(t, x_t)); returns states (T+1, n) and controls (T, m).

    ``step`` defaults to the model's noise-free Euler step; pass another (e.g. a disturbed model's) to
    test the law against a different plant.
    """
    T = len(law.o) if T is None else T
    step = step or (lambda x, u: model.step(x, u))
    X = [np.asarray(x0, float)]
    U = []
    for t in range(T):
        u = law(t, X[-1])
        U.append(u)
        X.append(step(X[-1], u))
    return np.array(X), np.array(U)
