"""The numpy backend of AICO (the oracle of the compiled one): the per-time-step kernels of the messages in
canonical form (agsim_aico.solver's docstring, 3.1.44-3.1.58), run by the loop of the contract
(agsim_aico.loop.run_loop, under the C++ loop rule). Works on the arrays of a ``loop.Data``."""
import time

import numpy as np

from agsim_aico import loop
from agsim_aico.linalg import spd_solve
from agsim_aico.loop import TimeUp


class NumpyBackend:
    """AICO's kernels in numpy; ``start(d)``, ``run(d, warm)``, ``cost``, ``covariances`` (agsim_aico.loop)."""

    name = "numpy"

    def __init__(self, problem, opt):
        self.problem, self.opt = problem, opt
        self.alpha, self.repeats = float(opt.alpha), 0

    @classmethod
    def make(cls, problem, opt):
        return cls(problem, opt), ""

    # -- the contract -----------------------------------------------------------------------------
    def start(self, d):
        """Bind d's arrays (shared, worked on in place) and linearise every step at the start."""
        self.d = d
        for k in loop.ARRAYS + ("rhs",):
            setattr(self, k, getattr(d, k))
        self.T, self.n, self.linear, self.deadline = d.T, d.n, d.linear, d.deadline
        self._linearize(np.arange(d.T + 1))
        d.linearised()
        self.identity_A = d.identity_A

    def run(self, d, warm):
        return loop.run_loop(self, d, warm, self.opt)

    def cost(self, X):
        return self.problem.cost(X)

    def warm_messages(self):
        self._tasks(np.arange(self.T + 1))
        for t in range(self.T - 1, 0, -1):
            self._bwd(t, self.R, self.r)

    def forward_sweep(self, cold, alpha):
        self.alpha, self.repeats = alpha, 0
        self._forward_sweep(cold)
        return self.repeats

    def backward_sweep(self, alpha):
        self.alpha, self.repeats = alpha, 0
        self._backward_sweep()
        return self.repeats

    def covariances(self, Bprec):
        """B_t^-1 of the belief precisions (NaN where one is not positive definite)."""
        eye = np.eye(self.n)
        cov = np.full_like(Bprec, np.nan)
        for t in range(len(Bprec)):
            try:
                cov[t] = spd_solve(Bprec[t], eye)
            except np.linalg.LinAlgError:
                pass
        return cov

    # -- the kernels -------------------------------------------------------------------------------
    def _linearize(self, ts):
        m = self.problem.model
        ts = np.asarray(ts)
        A, a, B = m.linearize(self.xhat[ts])
        W = m.W(B)
        if m.u_lower is not None:  # bounded control prior on the steps whose estimated control is outside
            nxt = np.minimum(ts + 1, self.T)
            d = self.xhat[nxt] - np.einsum("tij,tj->ti", A, self.xhat[ts]) - a
            U = np.linalg.solve(np.swapaxes(B, 1, 2) @ B, np.einsum("tij,ti->tj", B, d)[..., None])[..., 0]
            U[ts == self.T] = 0.0
            a, W = m.bounded_transition(A, a, B, U)
        self.A[ts], self.a[ts], self.B[ts] = A, a, B
        if self.linear:  # time-invariant: one inverse for all t
            Winv = np.broadcast_to(np.linalg.inv(W[0]), W.shape)
        else:
            Winv = np.linalg.inv(W)
        self.Winv[ts] = Winv
        self.E[ts] = Winv @ A
        self.ET[ts] = np.swapaxes(self.E[ts], 1, 2)
        self.AtE[ts] = np.swapaxes(A, 1, 2) @ self.E[ts]

    def _tasks(self, ts):
        self.r[ts], self.R[ts] = self.problem.task_messages(self.xhat, ts)

    def _clamp(self, x):
        return self.d.clamp(x)

    def _fwd(self, t):
        n = self.n
        rhs = self.rhs
        rhs[:, :n] = self.ET[t - 1]
        rhs[:, n] = self.sinv[t - 1] + self.r[t - 1]
        Y = spd_solve(self.Sinv[t - 1] + self.R[t - 1] + self.AtE[t - 1], rhs)
        E = self.E[t - 1]
        EY = E @ Y
        S = self.Winv[t - 1] - EY[:, :n]
        self.Sinv[t] = S
        self.sinv[t] = EY[:, n] if self.identity_A else S @ self.a[t - 1] + EY[:, n]

    def _bwd(self, t, R, r):
        n = self.n
        if t == self.T:
            self.Vinv[t] = 0.0
            self.vinv[t] = 0.0
            return
        Winv = self.Winv[t]
        rhs = self.rhs
        rhs[:, :n] = Winv
        rhs[:, n] = self.vinv[t + 1] + r[t + 1]
        Y = spd_solve(self.Vinv[t + 1] + R[t + 1] + Winv, rhs)
        WY = Winv @ Y
        G = Winv - WY[:, :n]
        if self.identity_A:
            self.Vinv[t], self.vinv[t] = G, WY[:, n]
            return
        g = WY[:, n] - G @ self.a[t]
        A = self.A[t]
        self.Vinv[t] = A.T @ G @ A
        self.vinv[t] = A.T @ g

    def _belief(self, t):
        self.b[t] = spd_solve(self.Sinv[t] + self.Vinv[t] + self.R[t], self.sinv[t] + self.vinv[t] + self.r[t])

    def _slice(self, t, forward, Rb, rb):
        """Belief at t, then the repeat-this-time-slice rule."""
        lin = not self.linear
        if lin and forward:
            self._bwd(t, Rb, rb)
        self._belief(t)
        self._repeat(t, forward, Rb, rb)

    def _repeat(self, t, forward, Rb, rb):
        """Repeat this time slice while |x_hat_t - b_t|^2 > theta (Appendix 0.1, lines 16-18)."""
        lin = not self.linear
        opt = self.opt
        for _ in range(opt.max_repeats):
            dx = self.xhat[t] - self.b[t]
            if dx @ dx <= opt.theta:
                break
            self.repeats += 1
            self.xhat[t] = self._clamp((1 - self.alpha) * self.xhat[t] + self.alpha * self.b[t])
            ts = [t]
            self._tasks(ts)
            if lin:
                self._linearize(ts)
                self._bwd(t, Rb if forward else self.R, rb if forward else self.r)
            self._belief(t)

    def _forward_sweep(self, cold):
        Rb, rb = self.R.copy(), self.r.copy()  # values seen by backward messages ahead of the sweep
        if not cold:
            self._pre_update_range(np.arange(1, self.T + 1))
        if self.identity_A and not cold:
            return self._forward_sweep_identity()
        for t in range(1, self.T + 1):
            self._fwd(t)
            if cold:
                self.xhat[t] = self._clamp(spd_solve(self.Sinv[t], self.sinv[t]))
                self._tasks([t])
                if not self.linear:
                    self._linearize([t])
            self._slice(t, True, Rb, rb)
            self._check_time()

    def _forward_sweep_identity(self):
        """The forward sweep for A = I, a = 0, constant W (the arm): _fwd, _belief and the repeat
        rule inlined with local names (the same arithmetic; Python overhead dominates at n = 9)."""
        n, theta = self.n, self.opt.theta
        Sinv, sinv, R, r = self.Sinv, self.sinv, self.R, self.r
        Vinv, vinv, b, xhat = self.Vinv, self.vinv, self.b, self.xhat
        Winv = self.Winv[0]
        rhs = self.rhs
        rhs[:, :n] = Winv
        for t in range(1, self.T + 1):
            rhs[:, n] = sinv[t - 1] + r[t - 1]
            WY = Winv @ spd_solve(Sinv[t - 1] + R[t - 1] + Winv, rhs)
            S = Winv - WY[:, :n]
            Sinv[t] = S
            sinv[t] = WY[:, n]
            bt = spd_solve(S + Vinv[t] + R[t], WY[:, n] + vinv[t] + r[t])
            b[t] = bt
            dx = xhat[t] - bt
            if dx @ dx > theta:
                self._repeat(t, True, None, None)
            self._check_time()

    def _backward_sweep(self):
        # with bounded controls the active set of step T-1 reads x_hat_T: let it follow b_T as well
        bounded = self.problem.model.u_lower is not None
        self._pre_update_range(np.arange(1, self.T + 1 if bounded else self.T))
        if self.identity_A:
            return self._backward_sweep_identity()
        for t in range(self.T - 1, 0, -1):
            self._bwd(t, self.R, self.r)
            self._slice(t, False, None, None)
            self._check_time()
        # b_T was set in the forward sweep; refresh it from the final x_hat_{T-1} so that the returned
        # trajectory's last step is consistent with the rest
        self._fwd(self.T)
        self._belief(self.T)

    def _backward_sweep_identity(self):
        """The backward sweep for A = I, a = 0, constant W, inlined as _forward_sweep_identity."""
        n, theta = self.n, self.opt.theta
        Sinv, sinv, R, r = self.Sinv, self.sinv, self.R, self.r
        Vinv, vinv, b, xhat = self.Vinv, self.vinv, self.b, self.xhat
        Winv = self.Winv[0]
        rhs = self.rhs
        rhs[:, :n] = Winv
        for t in range(self.T - 1, 0, -1):
            rhs[:, n] = vinv[t + 1] + r[t + 1]
            WY = Winv @ spd_solve(Vinv[t + 1] + R[t + 1] + Winv, rhs)
            G = Winv - WY[:, :n]
            Vinv[t] = G
            vinv[t] = WY[:, n]
            bt = spd_solve(Sinv[t] + G + R[t], sinv[t] + WY[:, n] + r[t])
            b[t] = bt
            dx = xhat[t] - bt
            if dx @ dx > theta:
                self._repeat(t, False, None, None)
            self._check_time()
        self._fwd(self.T)
        self._belief(self.T)

    def _pre_update_range(self, ts):
        """Batch x_hat <- (1 - alpha) x_hat + alpha b at ts, and re-linearise model and tasks there."""
        self.xhat[ts] = self._clamp((1 - self.alpha) * self.xhat[ts] + self.alpha * self.b[ts])
        self._tasks(ts)
        if not self.linear:  # step 0 too: its bounded control prior depends on x_hat_1
            self._linearize(np.r_[0, ts])

    def _check_time(self):
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise TimeUp()


loop.register("numpy", NumpyBackend.make)
