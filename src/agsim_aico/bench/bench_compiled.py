"""``make bench``: the compiled core (agsim_aico._core) beside the numpy path, measured in the same run (issue 12).

Every figure is a median of solve times, CPU time of this process (the machine is shared by many
processes: wall time follows the load, CPU time does not) with the wall time beside it; met / not met
is judged on CPU time. The numpy path solves the same problem with ``backend='numpy'`` in the same
run. Targets and the reference figures of Crocoddyl 3.2.1's C++ FDDP on the same problem (measured
on this machine kind, issue 12) are printed with each line.
"""
import os
import statistics

import numpy as np

from agsim_aico.experiments import definitions as d
from agsim_aico.solver import AICO

CROCODDYL_THESIS_GOAL_MS = 21.0   #: Crocoddyl 3.2.1 FDDP, C++ action model, arm experiment 1 (issue 12)
CROCODDYL_RANDOM_MEDIAN_MS = 15.0  #: the same, median over 30 random goals
CROCODDYL_PER_ITERATION_MS = 0.49


class Ms(float):
    """A CPU time in ms that remembers the wall time measured with it."""

    def __new__(cls, cpu, wall):
        x = super().__new__(cls, cpu)
        x.wall = wall
        return x


def _median_time(fn, runs):
    """(Ms: median CPU ms with the median wall ms, last result)."""
    from common import measure
    w, c, out = measure(fn, runs)
    return Ms(1e3 * c, 1e3 * w), out


def _pair(prob, runs, numpy_runs, init=None, **opts):
    """((compiled Ms, result), (numpy Ms, result)) of the same solve."""
    fast = AICO(prob, backend="compiled", **opts)
    slow = AICO(prob, backend="numpy", **opts)
    fast.solve(init)  # warm-up (allocations, chain cache)
    return _median_time(lambda: fast.solve(init), runs), _median_time(lambda: slow.solve(init), numpy_runs)


def _line(out, label, c_ms, n_ms, target_ms, rc, rn, ref=""):
    ok = "met" if c_ms <= target_ms else "NOT met"
    out(f"  {label:<36} compiled {c_ms:6.2f} ms CPU ({c_ms.wall:6.2f} wall, {rc.sweeps:2d} sweeps)  numpy "
        f"{n_ms:7.1f} ms CPU ({n_ms.wall:7.1f} wall, {rn.sweeps:2d} sweeps)  {n_ms / c_ms:5.1f}x  "
        f"target <= {target_ms:g} ms: {ok}{ref}", flush=True)
    return c_ms <= target_ms


def main(robot=None, runs=11, numpy_runs=3, goals=30, out=print):
    """Print every target of issue 12 with the measured figure, met / not met and the ratio to numpy."""
    from agsim_aico import arm, compiled
    if not compiled.available():
        out(f"compiled core: NOT built ({compiled.IMPORT_ERROR})")
        return 1
    if robot is None:
        from agsim_description import load_model
        robot = load_model()
    out(f"compiled core (agsim_aico._core) vs numpy path, median of {runs} (numpy: {numpy_runs}); met / not met on "
        f"CPU time; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores", flush=True)
    met = []
    # arm experiment 1 and its per-sweep time
    prob = arm.reach_problem(robot, robot.config.goal_position, T=d.ARM_T, h=d.ARM_H)
    (c, rc), (n, rn) = _pair(prob, runs, numpy_runs, **d.ARM_OPTIONS)
    met.append(_line(out, "arm experiment 1 (thesis goal)", c, n, 8.0, rc, rn,
                     f"  [Crocoddyl C++ FDDP: {CROCODDYL_THESIS_GOAL_MS:g} ms]"))
    per_c, per_n = Ms(c / rc.sweeps, c.wall / rc.sweeps), Ms(n / rn.sweeps, n.wall / rn.sweeps)
    met.append(_line(out, "arm experiment 1, per sweep", per_c, per_n, 0.5, rc, rn,
                     f"  [Crocoddyl: {CROCODDYL_PER_ITERATION_MS:g} ms per iteration]"))
    # random goals (agsim_aico.population: FK of collision-free in-limit configurations)
    if goals:
        from agsim_aico import population
        G, _ = population.goals(robot, 2026, goals)
        cs, ns, sw_c, sw_n = [], [], [], []
        for g in G:
            p = arm.reach_problem(robot, g, T=d.ARM_T, h=d.ARM_H)
            (c, rc), (n, rn) = _pair(p, max(3, runs // 3), 1, **d.ARM_OPTIONS)
            cs.append(c)
            ns.append(n)
            sw_c.append(rc.sweeps)
            sw_n.append(rn.sweeps)
        c = Ms(statistics.median(cs), statistics.median([x.wall for x in cs]))
        n = Ms(statistics.median(ns), statistics.median([x.wall for x in ns]))
        rc.sweeps, rn.sweeps = int(statistics.median(sw_c)), int(statistics.median(sw_n))
        met.append(_line(out, f"arm, {goals} random goals (median)", c, n, 10.0, rc, rn,
                         f"  [Crocoddyl C++ FDDP: {CROCODDYL_RANDOM_MEDIAN_MS:g} ms]"))
    # tracking experiments 4 and 5
    p0 = robot.fk(robot.config.named_states["thesis_start"])
    refs = (("sinusoid", arm.sinusoid_reference(p0, d.ARM_T)), ("ellipse", arm.ellipse_reference(p0, d.ARM_T)))
    for name, ref in refs:
        p = arm.tracking_problem(robot, ref, h=d.ARM_H)
        (c, rc), (n, rn) = _pair(p, runs, numpy_runs, **d.ARM_OPTIONS)
        met.append(_line(out, f"arm experiment {4 if name == 'sinusoid' else 5} ({name} tracking)", c, n, 10.0, rc, rn))
    # warm-started replan after a 1-step shift (receding horizon)
    X = AICO(prob, **d.ARM_OPTIONS).solve().trajectory
    shifted = arm.reach_problem(robot, robot.config.goal_position, T=d.ARM_T, h=d.ARM_H, q0=X[1])
    init = np.vstack([X[1:], X[-1:]])
    (c, rc), (n, rn) = _pair(shifted, runs, numpy_runs, init=init, **d.ARM_OPTIONS)
    met.append(_line(out, "arm replan, warm start, 1-step shift", c, n, 2.0, rc, rn))
    ok = 1 <= rc.sweeps <= 3
    met.append(ok)
    out(f"  {'  warm start sweeps':<36} {rc.sweeps} (target 1-3: {'met' if ok else 'NOT met'}), final EE error "
        f"{1e3 * np.linalg.norm(robot.fk(rc.trajectory[-1]) - robot.config.goal_position):.2f} mm")
    # unicycle experiments 7-11
    _, fig42 = d.fig42()
    cases = [("unicycle experiment 7", d.exp7, 5.0), ("unicycle experiment 8", d.exp8, 20.0),
             ("unicycle exp. 9, one obstacle", lambda: d.exp9("one"), 20.0),
             ("unicycle exp. 9, three obstacles", lambda: d.exp9("three"), 20.0),
             ("unicycle exp. 9, over-constrained", lambda: d.exp9("over_constrained"), 20.0),
             ("unicycle Fig. 42 field", d.fig42, 20.0),
             ("unicycle exp. 10 (mu = 2)", lambda: d.exp10(2.0, 0.0), 20.0),
             ("unicycle exp. 11 (tracking, mu = 2)", lambda: d.exp11(fig42.trajectory), 20.0)]
    for label, make, target in cases:
        p = make()[0]
        opts = dict(d.UNI_OPTIONS)
        if "over-constrained" in label:
            opts["max_sweeps"] = d.OVER_CONSTRAINED_SWEEPS
        (c, rc), (n, rn) = _pair(p, runs, numpy_runs, **opts)
        met.append(_line(out, label, c, n, target, rc, rn))
    out(f"  compiled-core targets met: {sum(met)} of {len(met)}")
    return 0
