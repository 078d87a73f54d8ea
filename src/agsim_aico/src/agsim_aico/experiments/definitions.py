"""Every experiment of Ch. V with its parameters (arm_gantry_facts.md), as functions returning a run.

Arm-gantry (Sec. 5.1): the experiments' start, goal, references, weights and solver options are the
catalogue's (agsim_aico.experiments.catalogue, which the demo reads too). T = 100, h = 0.1 s (10 s
motions; the thesis gives neither). With B = h I and H = I the control cost is sum |dq/h|^2, so the
terminal error at rho_T = 1e3 scales with 1/h^2: h = 0.05 s ends 6 mm from the goal (and 48 mm with
experiment 2's H), h = 0.1 s 1.6 mm; joint speeds stay below 0.2 m/s and 0.3 rad/s, far inside the
limits (1 m/s gantry, 2.97-6.98 rad/s arm).

Unicycle (Sec. 5.2): h = 0.01 s, H = 1, Q = diag(1e-6, 1e-6, 0, 1e-6), start (-100, 20, 0, 100).
Obstacle fields (not given in the thesis; rows (cx, cy, radius), safety distance eps = 2 m) go
from the start to (-10, 30) with T = 100 (100 m of path for 90.6 m of distance), and the field
of Fig. 42 to (-13.25, 26.5) with T = 90; the over-constrained field is a wall of overlapping
circles across the whole corridor. The disturbance runs (Figs. 44-45) use experiment 8's goal
(0, 0) and T = 110 so that a path exists for both disturbances.
"""
import time

import numpy as np

from agsim_aico import unicycle
from agsim_aico.experiments import catalogue
from agsim_aico.solver import AICO, solve_hard

ARM_T, ARM_H = catalogue.REACH_T, catalogue.REACH_H
ARM_OPTIONS = catalogue.OPTIONS          # the reproductions' solver options (bench and tests read this name)
H_NON_UNIFORM = np.diag(catalogue.H_NONUNIFORM)
UNI_START = np.array([-100.0, 20.0, 0.0, 100.0])
UNI_OPTIONS = dict(alpha=1.0, max_sweeps=60)
EPS = 2.0
FIELDS = {
    "one": [(-50.0, 10.0, 3.0)],
    "three": [(-75.0, 21.0, 3.0), (-50.0, 27.5, 3.0), (-28.0, 26.0, 3.0)],
    "over_constrained": [(-55.0, float(y), 3.0) for y in range(-40, 95, 5)],
}
OVER_CONSTRAINED_SWEEPS = 15
FIG42_FIELD = [(-55.0, 14.5, 2.5), (-30.0, 18.5, 2.5)]
FIG42_GOAL, FIG42_T = np.array([-13.25, 26.5]), 90


def timed(solver, init=None):
    t = time.perf_counter()
    res = solver.solve(init)
    res.wall_time = time.perf_counter() - t
    return res


# ---- arm-gantry ----------------------------------------------------------------------------------
def arm_run(robot, exp, **options):
    """The catalogue experiment ``exp`` (catalogue.ArmExperiment) solved: (problem, result)."""
    prob = exp.problem(robot)
    return prob, timed(AICO(prob, **{**exp.options, **options}))


def exp1(robot):
    """Experiment 1 (H = I): reach the thesis goal."""
    return arm_run(robot, catalogue.get(1))


def exp2(robot):
    """Experiment 2 (H = diag(10, 5, 1, ...)): reach the thesis goal."""
    return arm_run(robot, catalogue.get(2))


def arm_track(robot, shape, **options):
    """Experiments 4 (``shape='sinusoid'``) and 5 (``'ellipse'``): rho = 1e4 at every t."""
    exp = catalogue.get(4 if shape == "sinusoid" else 5)
    prob, res = arm_run(robot, exp, **options)
    return prob, res, exp.reference


# ---- unicycle ----------------------------------------------------------------------------------
def uni_reach(goal, T, omega_bounds=(-3.14, 3.14), mu=0.0, gamma=0.0, obstacles=None, start=UNI_START, init=None,
              **kw):
    """Experiments 7-10: reaching, optionally around obstacles and under a disturbance (mu, gamma)."""
    opts = {**UNI_OPTIONS, **{k: kw.pop(k) for k in list(kw) if k in ("alpha", "max_sweeps", "theta", "time_budget")}}
    prob = unicycle.reach_problem(start, goal, T, omega_bounds=omega_bounds, mu=mu, gamma=gamma, obstacles=obstacles,
                                  eps=EPS, **kw)
    if obstacles is not None and len(obstacles):  # the safety distance is hard: raise rho_2 until it holds
        return prob, timed(_Hard(prob, opts), init)
    return prob, timed(AICO(prob, **opts), init)


def _inflate(prob, shortfall):
    """Inflate the collision task's safety distance by 1.5x the shortfall (the hard constraint stays at EPS)."""
    prob.collision.eps += 1.5 * shortfall


class _Hard:
    """solver.solve_hard on the 'collision' constraint (outer loop inflating the task's safety distance)."""

    def __init__(self, prob, opts):
        self.prob, self.opts = prob, opts

    def solve(self, init=None):
        t = time.perf_counter()
        res = solve_hard(self.prob, "collision", _inflate, init=init, warm=False, **self.opts)
        res.solve_time = time.perf_counter() - t
        return res


#: the unicycle's reaching weights: the thesis text (5.2.2: rho_1 = 1e-2 for t < T, 1e2 at T, rho_3 = 1e5)
#: and the thesis' public code (rho_1 = 1e-4 for t < T, 1e2 at T, the speed term at 1e13)
WEIGHTINGS = {"thesis text": dict(rho_path=1e-2, rho_final=1e2),
              "public code": dict(rho_path=1e-4, rho_final=1e2, rho_speed=1e13)}


def exp7_weighted(name):
    return uni_reach((-10.0, 30.0), 91, **WEIGHTINGS[name])


def exp8_weighted(name):
    return uni_reach((0.0, 0.0), 110, **WEIGHTINGS[name])


def exp7():
    return uni_reach((-10.0, 30.0), 91)


def exp8():
    return uni_reach((0.0, 0.0), 110)


def exp9(field, **kw):
    if field == "over_constrained":
        kw.setdefault("max_sweeps", OVER_CONSTRAINED_SWEEPS)
    return uni_reach((-10.0, 30.0), 100, obstacles=FIELDS[field], **kw)


def fig42():
    return uni_reach(FIG42_GOAL, FIG42_T, obstacles=FIG42_FIELD)


def exp10(mu, gamma):
    return uni_reach((0.0, 0.0), 110, mu=mu, gamma=gamma)


def exp10_loop(mu, gamma, every=10):
    """Experiment 10 planned WITHOUT (mu, gamma), run on the disturbed unicycle: open loop, feedback law,
    receding horizon (agsim_aico.unicycle_loop); returns (runs, nominal problem, nominal result)."""
    from agsim_aico import unicycle_loop
    return unicycle_loop.compare_reach((0.0, 0.0), 110, mu, gamma, UNI_START, EPS, every=every, options=UNI_OPTIONS)


def exp11_loop(reference, mu=2.0, gamma=0.0, every=10):
    """Experiment 11 (``reference`` as exp11 resamples it) planned WITHOUT (mu, gamma), three columns."""
    from agsim_aico import unicycle_loop
    return unicycle_loop.compare_tracking(reference, mu, gamma, EXP11_START, FIG42_FIELD, EPS, every=every,
                                          options=UNI_OPTIONS)


EXP11_START = np.array([-100.0, 20.0, 0.0, 100.2])


def exp11(reference_traj, mu=2.0, gamma=0.0, T=87):
    """Tracking the Fig. 42 path (resampled to T + 1 points) under (mu, gamma), omega in [-10, 10]."""
    ref = unicycle.resample_path(reference_traj[:, :2], T + 1)
    prob = unicycle.tracking_problem(EXP11_START, ref, omega_bounds=(-10.0, 10.0), mu=mu, gamma=gamma,
                                     obstacles=FIG42_FIELD, eps=EPS)
    return prob, timed(AICO(prob, **UNI_OPTIONS)), ref
