"""The compiled AICO core (agsim_aico._core: C++17, Eigen, orocos KDL, pybind11) behind the numpy solver's API.

``AICO(problem).solve()`` dispatches here (solver.py's hook) when every part of the problem has a
compiled form: the model is a ``LinearModel``, an ``ArmKinematicModel`` or a ``UnicycleModel`` with
constant disturbances (with or without bounded controls), and every task is a ``LinearTask``
(state_select, the unicycle's position and speed), ``JointLimits``, ``EndEffectorPosition`` (KDL FK
and Jacobian), ``TankCollision`` or ``CircleCollision`` (pairwise tasks such as ``OmegaBound`` enter
through the model's bounded control prior on both paths). Anything else (a ``GenericModel``, a
user's Python task, callable disturbances, n > 12) runs on the numpy path unchanged.

``CompiledAICO`` is the numpy ``AICO`` with its per-time-step kernels (``_linearize``, ``_tasks``,
``_bwd``, the forward and backward sweeps with the repeat rule) replaced by C++ that works in place on
the solver's own arrays, and with the whole sweep loop of ``solve`` (warm-start messages, sweeps, the
cost of each sweep, the stopping rules, adaptive damping, the best-sweep snapshot into buffers bound
once per solve, the time budget) in one ``_core.Sweeper.solve_loop`` call that mirrors solver.AICO.solve
line by line; the set-up, the reasons' wording and the result are Python. A problem with a cost term
that only numpy evaluates (a pairwise task) keeps the numpy outer loop around the compiled sweeps. The
numpy path and ``naive.py`` are the test oracles.
"""

import numpy as np

from agsim_aico import solver as _solver
from agsim_aico.arm_model import ArmKinematicModel
from agsim_aico.model import LinearModel
from agsim_aico.task import JointLimits, LinearTask
from agsim_aico.unicycle_model import UnicycleModel
from agsim_aico.unicycle_tasks import CircleCollision

try:
    from agsim_aico import _core
except ImportError as e:  # not built (a source checkout without catkin_make): numpy only
    _core, IMPORT_ERROR = None, str(e)
else:
    IMPORT_ERROR = None

_BEST = ("b", "Sinv", "sinv", "Vinv", "vinv", "R", "r", "xhat")  # the best-sweep snapshot (solver._snapshot)
_ARRAYS = ("Sinv", "sinv", "Vinv", "vinv", "R", "r", "A", "a", "B", "Winv", "E", "ET", "AtE", "b", "xhat")


def available():
    """True when the extension module is built and importable."""
    return _core is not None


def _chain(kdl_chain, cache={}):
    """The C++ KDL chain rebuilt from a PyKDL chain's segments (cached per chain object)."""
    key = id(kdl_chain)
    hit = cache.get(key)
    if hit is not None and hit[0] is kdl_chain:
        return hit[1]
    from agsim_description.model import frame_to_matrix
    c = _core.Chain()
    for i in range(kdl_chain.getNrOfSegments()):
        seg = kdl_chain.getSegment(i)
        j = seg.getJoint()
        c.add_segment(int(j.getType()), [j.JointOrigin()[k] for k in range(3)], [j.JointAxis()[k] for k in range(3)],
                      frame_to_matrix(seg.getFrameToTip()))
    c.finish()
    cache[key] = (kdl_chain, c)
    return c


def _chain_from_kin(kin, cache={}):
    """The C++ KDL chain from an agsim_aico.kinematics.ChainKinematics (the segments it read from KDL)."""
    hit = cache.get(id(kin))
    if hit is not None and hit[0] is kin:
        return hit[1]
    c = _core.Chain()
    types = {"revolute": 0, "prismatic": 4, "fixed": 8}  # KDL::Joint::RotAxis, TransAxis, Fixed
    for kind, w, p, F0, *_ in kin.segments:
        c.add_segment(types[kind], p, w, F0)
    c.finish()
    cache[id(kin)] = (kin, c)
    return c


def _model(core, m):
    """Configure the model; False when it has no compiled form."""
    if type(m) is UnicycleModel:
        if callable(m.mu) or callable(m.gamma):
            return False
        core.set_unicycle(m.h, float(m.mu), float(m.gamma))
    elif type(m) in (LinearModel, ArmKinematicModel):
        A, a, B = m.linearize(np.zeros((1, m.n)))
        core.set_constant_model(np.array(A[0]), np.array(a[0]), np.array(B[0]))
    else:
        return False
    core.set_noise(m.Q, m.H, m.Hinv)
    if m.u_lower is not None:
        core.set_control_bounds(m.u_lower, m.u_upper, m.bound_precision, m.bound_hysteresis)
    return True


def _term(core, term):
    """Add one task term; False when the task has no compiled form."""
    from agsim_aico.arm_tasks import EndEffectorPosition, TankCollision
    task, y, rho = term.task, term.target, term.precision
    kind = type(task)
    if getattr(task, "pairwise", False):  # not a task message on either path (see Problem.task_messages)
        return "python"
    if kind is LinearTask:
        core.add_linear(task.C, task.d, y, rho)
    elif kind is JointLimits:
        # the numpy task's own rule at the bound (active at q = upper, or only beyond it)
        inclusive = bool(task(np.array(task.hi, float))[1][0, 0] != 0.0)
        core.add_joint_limits(task.lo, task.hi, inclusive, y, rho)
    elif kind is EndEffectorPosition:
        core.add_ee_position(_chain(task.robot.chain), y, rho)
    elif kind is TankCollision:
        core.add_tank(_chain_from_kin(task.kin), task.segments, task.lo, task.hi, task.eps, y, rho)
    elif kind is CircleCollision:
        core.add_circles(task.c, task.rad, task.eps, y, rho)
    else:
        return False
    return True


def build_core(problem, opt):
    """A configured ``_core.Sweeper`` for the problem, or (None, why) when some part has no compiled form."""
    if _core is None:
        return None, f"extension not built ({IMPORT_ERROR})"
    from agsim_aico.problem import Problem
    m = problem.model
    if type(problem).task_messages is not Problem.task_messages or type(problem).cost is not Problem.cost:
        return None, "problem overrides task_messages or cost"
    if not 1 <= m.n <= 12:
        return None, f"state dimension {m.n} > 12"
    core = _core.Sweeper(m.n, m.m, problem.T)
    if not _model(core, m):
        return None, f"model {type(m).__name__} has no compiled form"
    core.python_terms = []  # pairwise terms: in the cost only, evaluated in numpy
    for i, term in enumerate(problem.terms):
        kind = _term(core, term)
        if not kind:
            return None, f"task {type(term.task).__name__} has no compiled form"
        if kind == "python":
            core.python_terms.append(i)
    if opt.clamp and m.lower is not None:
        core.set_state_bounds(m.lower, m.upper)
    core.set_options(float(opt.theta), int(opt.max_repeats), float(opt.s0_precision))
    return core, ""


class _CompiledCost:
    """The problem as the solver sees it, with ``cost`` evaluated in C++ (everything else is the problem's)."""

    def __init__(self, problem, core):
        self._problem, self._core = problem, core
        self._names = [t.task.name for t in problem.terms]
        self._linear = bool(getattr(problem.model, "linear", False))
        self._memo = None

    def __getattr__(self, name):
        return getattr(self._problem, name)

    def memo(self, X, vals):
        """Remember the C++ cost terms ``vals`` of X (the best sweep's, computed in the loop) for one cost(X)."""
        self._memo = (X, vals)

    def cost(self, X):
        X = np.ascontiguousarray(X, dtype=float)
        if X.shape != (self._problem.T + 1, self._problem.model.n):
            return self._problem.cost(X)
        memo, self._memo = self._memo, None
        if memo is not None and np.array_equal(memo[0], X):
            vals = memo[1]
        else:
            _, vals = self._core.cost(X, self._linear)
        parts, k, ts = {}, 0, None
        for i, (name, term) in enumerate(zip(self._names, self._problem.terms)):
            if i in self._core.python_terms:  # Problem.cost's own formula
                ts = np.arange(len(X)) if ts is None else ts
                phi, _ = term.task.evaluate(X, ts)
                c = float(np.sum(term.precision * np.sum((term.target - phi) ** 2, axis=1)))
            else:
                c, k = vals[k], k + 1
            parts[name] = parts.get(name, 0.0) + c
        parts["control"] = vals[-1]
        return float(sum(parts.values())), parts


class CompiledAICO(_solver.AICO):
    """``AICO`` whose sweeps run in agsim_aico._core (same arithmetic, same outer loop)."""

    def __init__(self, problem, options, core):
        super().__init__(_CompiledCost(problem, core), options)
        self.core = core
        self._bound = None
        self._cost_names = None

    @classmethod
    def make(cls, solver):
        """The compiled twin of a numpy ``AICO`` (same problem and options), or None."""
        core, _ = build_core(solver.problem, solver.opt)
        return None if core is None else cls(solver.problem, solver.opt, core)

    # -- binding the numpy arrays that solve() allocated ----------------------------------------
    def _bind(self):
        if self._bound is not self.Sinv:
            arrs = [getattr(self, k) for k in _ARRAYS]
            if not all(a.flags.c_contiguous and a.dtype == np.float64 for a in arrs):
                raise TypeError("solver arrays must be C-contiguous float64")
            self.core.bind(*arrs, self.n, self.problem.model.m)
            self._bound = self.Sinv

    def _deadline(self):
        return np.inf if self.deadline is None else self.deadline

    def _run(self, fn, *args):
        try:  # (_core.NotPositiveDefinite is a numpy LinAlgError: the solver's handler reports it)
            return fn(*args)
        except _core.TimeUp:
            raise _solver._TimeUp() from None

    def _covariances(self, Bprec):
        return _core.spd_inverses(np.ascontiguousarray(Bprec))

    def _result(self, *args):
        res = super()._result(*args)
        res.solver_backend = "compiled"
        return res

    # -- the whole solve in one C++ call -----------------------------------------------------------
    def solve(self, init=None):
        """solver.AICO.solve with its sweep loop (stopping rules, damping, best-sweep snapshot, time budget)
        in one ``_core.Sweeper.solve_loop`` call; problems with a cost term evaluated in numpy (pairwise
        terms) keep the numpy outer loop around the compiled sweeps."""
        if self.core.python_terms:
            return super().solve(init)
        opt = self.opt
        warm = self._start(init)
        best = {k: np.empty_like(getattr(self, k)) for k in _BEST}
        self.core.bind_best(*(best[k] for k in _BEST))
        out = self.core.solve_loop(
            float(opt.alpha), float(opt.alpha_min), float(opt.alpha_recovery), float(opt.cost_tol), float(opt.x_tol),
            int(opt.max_sweeps), int(opt.min_sweeps), int(opt.flat_sweeps), bool(opt.adaptive_damping), warm,
            bool(self.linear), bool(self.identity_A), self.t0,
            -1.0 if opt.time_budget is None else float(opt.time_budget))
        self.repeats, self.alpha, sweeps = out["repeats"], out["alpha"], out["sweeps"]
        hist, times, alphas = out["hist"], out["times"], out["alphas"]
        status, reason = "not_converged", ""
        rel, dx, stop = out["rel"], out["dx"], out["stop"]
        if stop == 0:
            status = "converged"
            reason = f"relative cost change {rel:.2g} < {opt.cost_tol:g} and trajectory change {dx:.2g}"
        elif stop == 1:
            status = "converged"
            reason = (f"cost flat: relative cost change < {opt.cost_tol:g} for {out['flat']} sweeps "
                      f"(last {rel:.2g}; trajectory change {dx:.2g})")
        elif stop == 2:
            reason = (f"sweep budget {opt.max_sweeps} exhausted: relative cost change {rel:.2g}, "
                      f"trajectory change {dx:.2g}")
        elif stop == 3:
            reason = f"time budget {opt.time_budget:g} s exhausted after {sweeps} sweeps"
        elif stop == 4:
            reason = f"time budget {opt.time_budget:g} s exhausted during sweep {sweeps + 1}"
        elif stop == 5:
            reason = f"numerical failure in sweep {sweeps + 1}: {out['message']}"
        else:
            reason = f"numerical failure in sweep {sweeps} (non-finite belief)"
        if out["has_best"]:
            best["cost"], best["sweep"] = out["best_cost"], out["best_sweep"]
            if out["best_parts"]:  # the cost of clamp(best b), as _result evaluates it
                self.problem.memo(self._clamp(best["b"]), out["best_parts"])
        else:  # failed inside the first sweep
            best = self._snapshot(np.inf)
        if hist and best["cost"] < hist[-1] * (1 - 1e-9):
            reason += f"; returned the best sweep ({best.get('sweep', 0)}, cost {best['cost']:.6g}), not the last"
        return self._result(best, hist, times, alphas, sweeps, status, reason)

    # -- the kernels ------------------------------------------------------------------------------
    def _linearize(self, ts):
        self._bind()
        self._run(self.core.linearize, np.atleast_1d(np.asarray(ts, dtype=np.int64)).tolist())

    def _tasks(self, ts):
        self._bind()
        self._run(self.core.tasks, np.atleast_1d(np.asarray(ts, dtype=np.int64)).tolist())

    def _bwd(self, t, R, r):
        if R is not self.R or r is not self.r:
            return super()._bwd(t, R, r)
        self._bind()
        self.core.bwd(int(t), False)  # (the warm start's loop: one cheap call per step)

    def _forward_sweep(self, cold):
        self._bind()
        self.repeats += self._run(self.core.forward_sweep, bool(cold), float(self.alpha), bool(self.linear),
                                  bool(self.identity_A), self._deadline())

    def _backward_sweep(self):
        self._bind()
        self.repeats += self._run(self.core.backward_sweep, float(self.alpha), bool(self.linear),
                                  bool(self.identity_A), self._deadline())


def for_solver(solver):
    """solver.py's dispatch hook: the compiled twin of ``solver`` or None (numpy path)."""
    backend = getattr(solver.opt, "backend", "auto")
    if backend == "numpy":
        return None
    fast = CompiledAICO.make(solver)
    if fast is None and backend == "compiled":
        raise ValueError(f"backend='compiled' but {build_core(solver.problem, solver.opt)[1]}")
    return fast
