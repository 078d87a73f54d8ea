"""The numbers an AICO request may carry, and why (ROS-free; aico_node refuses the rest as invalid_request).

Each check returns a message naming the field and the bound, or None. The bounds come from what the
numbers mean for the arm-gantry and for the solver's double-precision arithmetic:

- ``h`` in [H_MIN, H_MAX] s: no finer than the simulator's 1 ms physics step (the controller cannot
  follow a finer plan), no coarser than 10 s a step.
- duration T h <= DURATION_MAX s (an hour): far inside a JointTrajectory's time_from_start (int32
  seconds, 68 years) even after the retime's ramps, and within what the executor waits for (3x).
- weights in physical units (the per-step form converts first: H = h H_phys, rho_path = h rho_phys):
  control weight H_diag in [H_PHYS_MIN, H_PHYS_MAX] s, precisions rho_* in [0, RHO_MAX].
- conditioning: the belief blocks S_t^-1 + V_t^-1 + R_t (solver.py) are 9x9 precisions; the transition
  precision W^-1 = H_step / h^2 (arm_model: B = h I, Q = 0) is their smallest part in the directions the
  tasks do not see, the task precisions rho |J|^2 (|J|^2 <= JAC_SQ_MAX m^2 for the end effector) and the
  joint-limit / collision precisions (1e5) their largest. Cholesky in double precision keeps a relative
  pivot error ~ ratio x 2.2e-16; above RATIO_MAX = 1e12 (error 2e-4) it fails ("matrix not positive
  definite"), measured failing at 4e14 (H 1e-10 s at h 0.1 s).
- ``time_budget`` in [0, TIME_BUDGET_MAX] s (0: the node's ~time_budget).
- obstacles: at most OBSTACLES_MAX (the collision task has one row per link sphere and obstacle, and the
  verdict checks every link against every obstacle at each of ~2000 dense states: with agsim_sim.validate's
  pybullet checker today ~0.35 s per obstacle for a 10 s plan on the development VM, so 16 obstacles keep a
  reach within the node's 10 s ~time_budget; 256 took 130 s. Raise it with a faster collision world).
"""
import math

import numpy as np

H_MIN, H_MAX = 1e-3, 10.0              #: s, the step
DURATION_MAX = 3600.0                  #: s, T h
H_PHYS_MIN, H_PHYS_MAX = 1e-6, 1e6     #: s, the control weight of the physical form
RHO_MAX = 1e10                         #: the largest precision (1/m^2, path per second)
JAC_SQ_MAX = 4.0                       #: m^2, a bound on |J|^2 of the end effector's position Jacobian
LIMIT_PRECISION = 1e5                  #: the joint-limit, tank and collision tasks' precision (arm.py)
RATIO_MAX = 1e12                       #: largest / smallest precision in a 9x9 Cholesky block
TIME_BUDGET_MAX = 3600.0               #: s
OBSTACLES_MAX = 16


def _num(name, v):
    v = float(v)
    return None if math.isfinite(v) else f"{name}: must be finite, got {v}"


def step(h, T=None, points=None):
    """h (s) and the duration T h; ``points`` (a reference's length) gives T = points - 1."""
    err = _num("h", h)
    if err:
        return err
    if not H_MIN <= h <= H_MAX:
        return f"h: must lie in [{H_MIN:g}, {H_MAX:g}] s, got {h:g}"
    T = points - 1 if T is None else T
    if T * h > DURATION_MAX:
        what = "reference" if points is not None else "T"
        return f"{what}: the duration T h = {T * h:g} s exceeds {DURATION_MAX:g} s"
    return None


def time_budget(v):
    err = _num("time_budget", v)
    if err:
        return err
    if not 0.0 <= v <= TIME_BUDGET_MAX:
        return f"time_budget: must lie in [0, {TIME_BUDGET_MAX:g}] s (0: the node's default), got {v:g}"
    return None


def precision(name, v, default_below=0.0):
    """A precision: values <= ``default_below`` mean the default (checked for finiteness only)."""
    err = _num(name, v)
    if err or v <= default_below:
        return err
    if v > RHO_MAX:
        return f"{name}: must be at most {RHO_MAX:g}, got {v:g}"
    return None


def control_weight(H_diag, h, per_step):
    """H_diag (9 values > 0) in [H_PHYS_MIN, H_PHYS_MAX] s physical (x h per step)."""
    v = np.asarray(H_diag, float).ravel()
    if not np.all(np.isfinite(v)) or np.any(v <= 0):
        return f"H_diag: values must be finite and > 0, got {v.tolist()}"
    k = h if per_step else 1.0
    lo, hi = H_PHYS_MIN * k, H_PHYS_MAX * k
    if np.any(v < lo) or np.any(v > hi):
        unit = f" (per step at h = {h:g} s)" if per_step else " s"
        return f"H_diag: values must lie in [{lo:g}, {hi:g}]{unit}, got {v.tolist()}"
    return None


def conditioning(H_step_min, h, precisions, names):
    """The ratio bound of the belief blocks: max(rho JAC_SQ_MAX, LIMIT_PRECISION) / (min H_step / h^2).

    ``precisions``: the request's task precisions per step (after defaults), ``names`` their fields."""
    winv = H_step_min / h ** 2
    worst = max(LIMIT_PRECISION, *(JAC_SQ_MAX * p for p in precisions))
    if worst / winv <= RATIO_MAX:
        return None
    field = names[int(np.argmax(precisions))]
    return (f"H_diag and {field}: precisions differ too much for double precision: largest {worst:g} against "
            f"the transition precision min(H)/h^2 = {winv:g} per step (ratio {worst / winv:.3g} > {RATIO_MAX:g}; "
            f"raise H_diag or lower {', '.join(names)})")


def obstacle_count(n):
    if n > OBSTACLES_MAX:
        return f"obstacles: at most {OBSTACLES_MAX}, got {n}"
    return None
