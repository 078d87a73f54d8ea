"""AICO (Toussaint 2009; thesis Appendix 0.1) with messages in canonical (information) form.

Messages (3.1.44-3.1.58), stored as precision and precision-times-mean so that V_T^-1 = 0 and a
singular R_t need no special case:

    forward   S_t = W_{t-1} + A_{t-1} (S_{t-1}^-1 + R_{t-1})^-1 A_{t-1}^T, s_t = a_{t-1} + A_{t-1} (..)^-1 (S^-1 s + r)
    backward  V_t = A_t^-1 [W_t + (V_{t+1}^-1 + R_{t+1})^-1] A_t^-T,     v_t = A_t^-1 [(..)^-1 (V^-1 v + r) - a_t]
    task      r_t = sum_i rho J^T (y* - phi + J x_hat),  R_t = sum_i rho J^T J
    belief    B_t = S_t^-1 + V_t^-1 + R_t,  b_t = B_t^-1 (S_t^-1 s_t + V_t^-1 v_t + r_t)

with W_t = Q + B_t H^-1 B_t^T (3.1.34). Both recursions are evaluated with the Woodbury identity
around W_t^-1 and one Cholesky factorisation per step, so A_t^-1 is never formed.

Sweeps follow Appendix 0.1: forward t = 1..T, backward t = T-1..1 (x_0 is pinned by S_0^-1 = 1e10),
each step setting x_hat_t <- (1 - alpha) x_hat_t + alpha b_t (x_hat_t <- s_t in the first, cold, sweep),
re-linearising the model and the tasks at x_hat_t, updating the messages and the belief, and repeating
the time slice while |x_hat_t - b_t|^2 > theta (at most ``max_repeats`` times). Messages that the thesis
recomputes but that cannot have changed (the forward message in a backward sweep; the backward
message in a forward sweep when A_t, a_t, B_t are constant) are reused. Task messages of all time
steps of a sweep are evaluated in one batch where the algorithm allows it. After a backward sweep the
forward message and belief at T are refreshed from the final x_hat_{T-1} (so the last step of the
returned trajectory is consistent), and with bounded controls x_hat_T follows b_T in the backward
sweep too (the active set of step T-1 reads it).

Stopping rules, checked after every sweep (after ``min_sweeps``): converged when the relative cost
change is below ``cost_tol`` and the largest change of the trajectory below ``x_tol``, or when the
relative cost change has stayed below ``cost_tol`` for ``flat_sweeps`` sweeps in a row (a flat cost:
the trajectory may still drift along a direction the cost does not see, e.g. the arm's redundancy,
but no sweep improves it); not converged when the sweep budget or the time budget runs out, or on a
numerical failure. A stationary trajectory that violates a hard constraint of the problem, or whose
belief lies more than ``bound_tol`` outside the state bounds (so the final clamp would move the plan),
is also reported as not converged, with the reason.

State bounds (joint limits) and clamping: x_hat is projected onto the bounds before the tasks are
evaluated, and the joint-limit task (task.JointLimits) is active on a component that is at or beyond
its bound, so at a clamped point it pulls b_t onto the bound with its precision kappa: the active-set
form of constrained AICO's prior (3.2.1-3.2.2) applied to states through the task message (3.1.53-
3.1.54). A component whose unconstrained optimum lies inside is pulled to just inside and released.
The belief then rides the bound to within (task force) / kappa, and the clamp of the result is a
projection by that much (reported as the violation ``raw_state_bounds``).
If the cost of a sweep rises above the best so far, alpha is halved (down to ``alpha_min``), and
with ``alpha_recovery`` > 1 it grows again by that factor after a sweep that lowers it; the
result is the best trajectory seen, so a warm start can never end with a higher cost than it began.
"""
import time
from dataclasses import dataclass

import numpy as np

from agsim_aico.linalg import spd_solve
from agsim_aico.result import Result


@dataclass
class Options:
    alpha: float = 1.0            #: damping of x_hat <- (1 - alpha) x_hat + alpha b_t (Appendix 0.1)
    theta: float = 0.1            #: repeat a time slice while |x_hat_t - b_t|^2 > theta
    max_repeats: int = 3          #: cap on repeats of one slice per visit
    max_sweeps: int = 50          #: sweep budget
    min_sweeps: int = 2
    cost_tol: float = 1e-5        #: relative cost change for convergence
    x_tol: float = 1e-4           #: max |b^k - b^(k-1)| for convergence
    time_budget: float = None     #: seconds; None = unlimited
    s0_precision: float = 1e10    #: S_0^-1 (Appendix 0.1 line 3)
    adaptive_damping: bool = True
    alpha_min: float = 1.0 / 128
    clamp: bool = True            #: clamp x_hat and the result to the model's state bounds
    flat_sweeps: int = 3          #: converged after this many sweeps in a row with relative cost change < cost_tol
    bound_tol: float = 1e-4       #: largest excess of the belief over the state bounds of a converged solve
    alpha_recovery: float = 1.0   #: after a sweep that lowers the best cost, alpha <- min(alpha0, alpha * this)
    backend: str = "auto"         #: "auto" (compiled core when the problem has one), "numpy", "compiled"


class AICO:
    """AICO solver for a ``Problem``. ``solve(init=None)``: cold start, or warm start from a trajectory."""

    def __init__(self, problem, options=None, **kw):
        self.problem = problem
        self.opt = options or Options()
        for k, v in kw.items():
            if not hasattr(self.opt, k):
                raise TypeError(f"unknown option {k}")
            setattr(self.opt, k, v)

    # ------------------------------------------------------------------------------------------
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
        m = self.problem.model
        if self.opt.clamp and m.lower is not None:
            return np.minimum(np.maximum(x, m.lower), m.upper)
        return x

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
            raise _TimeUp()

    # ------------------------------------------------------------------------------------------
    def _start(self, init):
        """The arrays of a solve, x_0, the start (cold, or the warm ``init``) and its linearisation; True if warm."""
        P, opt = self.problem, self.opt
        m, T, n = P.model, P.T, P.model.n
        self.T, self.n = T, n
        self.t0 = time.perf_counter()
        self.deadline = None if opt.time_budget is None else self.t0 + opt.time_budget
        self.linear = bool(getattr(m, "linear", False)) and m.u_lower is None
        Z3, Z2 = (lambda: np.zeros((T + 1, n, n))), (lambda: np.zeros((T + 1, n)))
        self.Sinv, self.Vinv, self.R, self.A, self.Winv, self.E, self.ET, self.AtE = (Z3() for _ in range(8))
        self.B = np.zeros((T + 1, n, m.m))
        self.sinv, self.vinv, self.r, self.a, self.b, self.xhat = (Z2() for _ in range(6))
        self.rhs = np.zeros((n, n + 1))
        self.repeats, self.alpha = 0, float(opt.alpha)
        self.Sinv[0] = opt.s0_precision * np.eye(n)
        self.sinv[0] = opt.s0_precision * P.x0
        self.b[0] = self.xhat[0] = P.x0
        warm = init is not None
        if warm:
            X0 = np.asarray(init, float)
            if X0.shape != (T + 1, n) or not np.all(np.isfinite(X0)):
                raise ValueError(f"init must be a finite ({T + 1}, {n}) trajectory")
            self.xhat[1:] = self.b[1:] = self._clamp(X0[1:])
        else:
            self.xhat[1:] = P.x0
        self._linearize(np.arange(T + 1))
        self.identity_A = self.linear and np.allclose(self.A[0], np.eye(n)) and not np.any(self.a)
        return warm

    def solve(self, init=None):
        # -- compiled-core dispatch (agsim_aico.compiled; the numpy path below is its oracle) --------
        if type(self) is AICO and self.opt.backend != "numpy":
            from agsim_aico.compiled import for_solver
            fast = for_solver(self)
            if fast is not None:
                return fast.solve(init)
        # -- end of dispatch ----------------------------------------------------------------------
        P, opt = self.problem, self.opt
        T = P.T
        warm = self._start(init)

        hist, times, alphas = [], [], []
        best = None
        status, reason = "not_converged", ""
        if warm:  # backward messages from the warm start's linearisation, so sweep 1 starts from it
            self._tasks(np.arange(T + 1))
            for t in range(T - 1, 0, -1):
                self._bwd(t, self.R, self.r)
            c0, _ = P.cost(self.b)
            hist.append(c0)
            times.append(time.perf_counter() - self.t0)
            alphas.append(self.alpha)
            best = self._snapshot(c0)
        prev_b = self.b.copy()
        sweeps = flat = 0
        try:
            while True:
                self._forward_sweep(cold=(sweeps == 0 and not warm))
                self._backward_sweep()
                sweeps += 1
                X = self._clamp(self.b)
                if not np.all(np.isfinite(X)):
                    reason = f"numerical failure in sweep {sweeps} (non-finite belief)"
                    break
                c, _ = P.cost(X)
                hist.append(c)
                times.append(time.perf_counter() - self.t0)
                alphas.append(self.alpha)
                dx = float(np.max(np.abs(self.b - prev_b)))
                prev_b = self.b.copy()
                rel = abs(hist[-1] - hist[-2]) / max(abs(hist[-1]), 1e-300) if len(hist) > 1 else np.inf
                if best is None or c <= best["cost"]:
                    best = self._snapshot(c)
                    best["sweep"] = sweeps
                    self.alpha = min(float(opt.alpha), self.alpha * opt.alpha_recovery)
                elif opt.adaptive_damping and c > best["cost"] * (1 + 1e-9):
                    self.alpha = max(self.alpha * 0.5, opt.alpha_min)
                flat = flat + 1 if rel < opt.cost_tol else 0
                if sweeps >= opt.min_sweeps and rel < opt.cost_tol and dx < opt.x_tol:
                    status = "converged"
                    reason = f"relative cost change {rel:.2g} < {opt.cost_tol:g} and trajectory change {dx:.2g}"
                    break
                if sweeps >= opt.min_sweeps and flat >= opt.flat_sweeps:
                    status = "converged"
                    reason = (f"cost flat: relative cost change < {opt.cost_tol:g} for {flat} sweeps "
                              f"(last {rel:.2g}; trajectory change {dx:.2g})")
                    break
                if sweeps >= opt.max_sweeps:
                    reason = (f"sweep budget {opt.max_sweeps} exhausted: relative cost change {rel:.2g}, "
                              f"trajectory change {dx:.2g}")
                    break
                if opt.time_budget is not None and time.perf_counter() - self.t0 > opt.time_budget:
                    reason = f"time budget {opt.time_budget:g} s exhausted after {sweeps} sweeps"
                    break
        except _TimeUp:
            reason = f"time budget {opt.time_budget:g} s exhausted during sweep {sweeps + 1}"
        except np.linalg.LinAlgError as e:
            reason = f"numerical failure in sweep {sweeps + 1}: {e}"
        if best is None:  # failed inside the first sweep
            best = self._snapshot(np.inf)
        if hist and best["cost"] < hist[-1] * (1 - 1e-9):
            reason += f"; returned the best sweep ({best.get('sweep', 0)}, cost {best['cost']:.6g}), not the last"
        return self._result(best, hist, times, alphas, sweeps, status, reason)

    def _snapshot(self, c):
        return {"cost": c, "b": self.b.copy(), "Sinv": self.Sinv.copy(), "sinv": self.sinv.copy(),
                "Vinv": self.Vinv.copy(), "vinv": self.vinv.copy(), "R": self.R.copy(), "r": self.r.copy(),
                "xhat": self.xhat.copy()}

    def _covariances(self, Bprec):
        """B_t^-1 of the belief precisions (NaN where one is not positive definite)."""
        eye = np.eye(self.n)
        cov = np.full_like(Bprec, np.nan)
        for t in range(len(Bprec)):
            try:
                cov[t] = spd_solve(Bprec[t], eye)
            except np.linalg.LinAlgError:
                pass
        return cov

    def _result(self, best, hist, times, alphas, sweeps, status, reason):
        P = self.problem
        raw = best["b"]
        X = self._clamp(raw)
        viol = {}
        m = P.model
        if m.lower is not None:
            viol["raw_state_bounds"] = float(max(0.0, np.max(raw - m.upper), np.max(m.lower - raw)))
            viol["state_bounds"] = float(max(0.0, np.max(X - m.upper), np.max(m.lower - X)))
        viol.update(P.violations(X))
        if status == "converged":
            bad = [f"{c.name} ({viol[c.name]:.3g} > {c.tol:g})" for c in P.constraints
                   if c.hard and viol[c.name] > c.tol]
            if viol.get("raw_state_bounds", 0.0) > self.opt.bound_tol:
                bad.append(f"state bounds (the belief exceeds them by {viol['raw_state_bounds']:.3g} > "
                           f"{self.opt.bound_tol:g}; the clamp moves the plan)")
            if bad:
                status = "not_converged"
                reason = "stationary but violates " + ", ".join(bad)
        cov = self._covariances(best["Sinv"] + best["Vinv"] + best["R"])
        cost, parts = P.cost(X) if np.all(np.isfinite(X)) else (np.inf, {})
        msgs = {k: best[k] for k in ("Sinv", "sinv", "Vinv", "vinv", "R", "r", "xhat")}
        return Result(trajectory=X, covariances=cov, controls=m.controls(X), cost=cost, cost_parts=parts,
                      cost_history=hist, sweep_times=times, sweeps=sweeps, repeats=self.repeats, status=status,
                      reason=reason, solve_time=time.perf_counter() - self.t0, violations=viol, messages=msgs,
                      alpha_history=alphas)


class _TimeUp(Exception):
    pass


def solve(problem, init=None, **options):
    """Convenience: ``AICO(problem, **options).solve(init)``."""
    return AICO(problem, **options).solve(init)


def solve_hard(problem, constraint, tighten, rounds=4, init=None, warm=True, **options):
    """Solve, and while the hard ``constraint`` (a problem constraint name) is violated tighten the penalty
    that stands for it and solve again warm-started from the last plan (at most ``rounds`` times): an
    outer loop that makes a penalty (collision danger, 5.2.13) a hard requirement.

    ``tighten(problem, violation)`` changes the problem (e.g. inflates the task's safety distance by the
    shortfall); a task name instead multiplies that term's precision by 10. The result's reason says
    how often it was tightened; ``result.tighten_rounds``. ``warm``: each round starts from the last plan
    (else from ``init``, a cold start by default)."""
    if isinstance(tighten, str):
        name = tighten

        def tighten(prob, _viol):
            for term in prob.terms:
                if term.task.name == name:
                    term.precision = term.precision * 10.0
    con = next(c for c in problem.constraints if c.name == constraint)
    res = AICO(problem, **options).solve(init)
    k = 0
    # only a stationary plan (converged but for the constraint) is worth tightening: a solve that ran out of
    # its budget (an over-constrained problem) would only run out again
    while res.violations.get(constraint, 0.0) > con.tol and k < rounds and res.reason.startswith("stationary"):
        tighten(problem, res.violations[constraint])
        k += 1
        res = AICO(problem, **options).solve(res.trajectory if warm else init)
    res.tighten_rounds = k
    if k:
        res.reason += f"; {constraint} penalty tightened {k}x"
    return res
