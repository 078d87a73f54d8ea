"""Benchmark (``make bench``): AICO solve time for arm experiment 1 (T = 100) and unicycle experiment 7.

For each: the median over ``--runs`` solves of the wall time and the CPU time of this process, the
sweeps and the final error; for the arm also the straightforward implementation (agsim_aico.naive:
per-step np.linalg.inv, per-step KDL calls) measured in the same run, and the ratio. CPU time is
printed beside wall time because the machine is shared.
"""
import argparse
import os
import statistics
import time

import numpy as np

from agsim_aico.experiments import definitions as d
from agsim_aico.naive import naive_solve
from agsim_aico.solver import AICO


def measure(fn, runs):
    walls, cpus, out = [], [], None
    for _ in range(runs):
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return statistics.median(walls), statistics.median(cpus), out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=11)
    ap.add_argument("--naive-runs", type=int, default=3)
    a = ap.parse_args(argv)
    from agsim_description import load_model
    from agsim_aico import arm
    robot = load_model()
    goal = np.asarray(robot.config.goal_position)
    prob = arm.reach_problem(robot, goal, T=d.ARM_T, h=d.ARM_H)
    naive_prob = arm.reach_problem(robot, goal, T=d.ARM_T, h=d.ARM_H, batched=False)
    solver = AICO(prob, **d.ARM_OPTIONS)
    solver.solve()  # warm-up (imports, caches)
    w, c, res = measure(solver.solve, a.runs)
    err = np.linalg.norm(robot.fk(res.trajectory[-1]) - goal)
    wn, cn, resn = measure(lambda: naive_solve(naive_prob, **d.ARM_OPTIONS), a.naive_runs)
    errn = np.linalg.norm(robot.fk(resn.trajectory[-1]) - goal)
    print(f"arm experiment 1 (T = {prob.T}, h = {prob.model.h} s, 9 DOF), median of {a.runs}:")
    print(f"  agsim_aico AICO : {1e3 * w:8.1f} ms wall, {1e3 * c:8.1f} ms CPU, {res.sweeps} sweeps, "
          f"final error {1e3 * err:.2f} mm, {res.status}")
    print(f"  straightforward : {1e3 * wn:8.1f} ms wall, {1e3 * cn:8.1f} ms CPU, {resn.sweeps} sweeps, "
          f"final error {1e3 * errn:.2f} mm (median of {a.naive_runs})")
    print(f"  speed-up        : {wn / w:.1f}x wall, {cn / c:.1f}x CPU")
    ok_w, ok_c = w <= 0.050 and err <= 5e-3, c <= 0.050 and err <= 5e-3
    print(f"  goal <= 50 ms at <= 5 mm: wall {'met' if ok_w else 'NOT met'} ({1e3 * w:.1f} ms), "
          f"CPU {'met' if ok_c else 'NOT met'} ({1e3 * c:.1f} ms); load average {os.getloadavg()[0]:.1f} "
          f"on {os.cpu_count()} cores")
    uprob, _ = d.exp7()
    usolver = AICO(uprob, **d.UNI_OPTIONS)
    usolver.solve()
    w, c, ures = measure(usolver.solve, a.runs)
    uerr = np.linalg.norm(ures.trajectory[-1, :2] - uprob.goal)
    print(f"unicycle experiment 7 (T = {uprob.T}, h = {uprob.model.h} s), median of {a.runs}:")
    print(f"  agsim_aico AICO : {1e3 * w:8.1f} ms wall, {1e3 * c:8.1f} ms CPU, {ures.sweeps} sweeps, "
          f"final error {uerr:.3f} m, {ures.status}")
    return 0
