"""Benchmark (``make bench``): AICO solve time for arm experiment 1 (T = 100) and unicycle experiment 7,
and the population benchmark of reach plans (``population``).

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
    ap.add_argument("--goals", type=int, default=100, help="population: goals per start set (0: skip)")
    ap.add_argument("--no-execute", action="store_true", help="population: plan only")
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
    from agsim_aico import bench_compiled  # the compiled core beside the numpy path (issue 12)
    bench_compiled.main(robot, runs=a.runs)
    if a.goals > 0:
        population(robot, a.goals, execute=not a.no_execute)
    __import__("agsim_aico.bench_timing").bench_timing.main(robot, a.goals)   # timing and the one verdict (issue 19)
    # ---- disturbances (agsim_aico.bench_disturbance; wt/dist) ----
    from agsim_aico import bench_disturbance
    bench_disturbance.main([])
    # ---- end disturbances ----
    return 0


POPULATION_SEEDS = {"thesis start": 2026, "random starts": 2027}
GOAL_TIME = 3.0  # s after the last point: the controller's goal_time (agsim_description/config/controllers.yaml)


def _pct(x, q):
    return float(np.percentile(x, q)) if len(x) else float("nan")


def population(robot, count, execute=True, tolerance=None, out=print):
    """Reach plans (agsim_aico.planner.plan_reach, the node's planner) to ``count`` goals per start set:
    goals = FK of random in-limit collision-free configurations (the witnesses) with the EE in x [0.2, 3.5],
    y [-2.6, -1.5], z [1.15, 1.9] and a quarter of them below the tank rim (z 1.286 m); from the thesis
    start and from random collision-free starts (drawn in the same box). Success: planned within the
    tolerance (5 mm) and every limit respected (validator static checks), and executed in the ROS-free
    simulator loop (agsim_sim.execute) with the final EE within the tolerance. Baseline in the same run:
    one cold AICO solve with the thesis' per-step weights (arm.reach_problem), planned error only."""
    from agsim_aico import arm, population as pop
    from agsim_aico.planner import plan_reach
    from agsim_aico.requests import REACH_TOLERANCE
    tol = REACH_TOLERANCE if tolerance is None else tolerance
    sim = None
    if execute:
        from agsim_sim.execute import execute_trajectory
        from agsim_sim.sim import Simulator
        sim = Simulator(gravity=True, dt=0.001)
    rows = {}
    z_below = (pop.TANK_RIM_Z, 0.25)
    for label, seed in POPULATION_SEEDS.items():
        goals, _ = pop.goals(robot, seed, count, box=pop.BOX_DEEP, z_below=z_below)
        if label == "thesis start":
            starts = np.tile(robot.config.named_states["thesis_start"], (count, 1))
        else:
            starts = pop.sample_configurations(robot, np.random.default_rng(seed + 1000), count, pop.BOX_DEEP)
        out(f"population, {label}: {count} goals (seed {seed}; {int(np.sum(goals[:, 2] < pop.TANK_RIM_Z))} below "
            f"the rim), tolerance {1e3 * tol:g} mm, plan{' + execute' if execute else ''}", flush=True)
        r = {k: [] for k in ("plan_ok", "valid", "exec_ok", "exec_err", "err", "time", "sweeps", "attempts",
                             "status", "base_err", "base_sweeps", "base_time")}
        for i, (g, q0) in enumerate(zip(goals, starts)):
            p = plan_reach(robot, g, q0=q0, tolerance=tol)
            r["err"].append(p.final_ee_error)
            r["plan_ok"].append(p.final_ee_error <= tol)
            r["valid"].append(p.checks.get("validator") == "PASS")
            r["time"].append(p.solve_time)
            r["sweeps"].append(p.sweeps)
            r["attempts"].append(p.attempts)
            r["status"].append(p.status)
            ex_ok, ex_err = False, float("nan")
            if execute and p.success:
                ex = execute_trajectory(robot.joint_names, p.times, p.positions, p.velocities, p.accelerations,
                                        simulator=sim, record_every=100, settle_time=GOAL_TIME)
                if not ex.success:
                    out(f"  execution: {ex.error_name} {ex.error_string}")
                ex_err = float(np.linalg.norm(ex.ee[-1] - g)) if len(ex.ee) else float("nan")
                ex_ok = ex.success and ex_err <= tol
            r["exec_ok"].append(ex_ok)
            r["exec_err"].append(ex_err)
            w = time.perf_counter()
            base = AICO(arm.reach_problem(robot, g, q0=q0), **d.ARM_OPTIONS).solve()
            r["base_time"].append(time.perf_counter() - w)
            r["base_err"].append(float(np.linalg.norm(robot.fk(base.trajectory[-1]) - g)))
            r["base_sweeps"].append(base.sweeps)
            if (i + 1) % 10 == 0 or not p.success:
                out(f"  [{i + 1:3d}/{count}] goal ({g[0]:.2f}, {g[1]:.2f}, {g[2]:.2f}): planned "
                    f"{1e3 * p.final_ee_error:.2f} mm, {p.status}, {p.attempts} attempt(s), {p.sweeps} sweeps, "
                    f"{1e3 * p.solve_time:.0f} ms" + (f", executed {1e3 * ex_err:.2f} mm" if execute else "")
                    + ("" if p.success else f"  <- {p.message[:160]}"), flush=True)
        rows[label] = r
    out(f"\npopulation summary (success at {1e3 * tol:g} mm; time = plan + retime + validator checks):")
    out("| start set | goals | planned <= tol | validator pass | executed <= tol | converged | median / p95 time "
        "| median / p95 sweeps | max attempts | baseline planned <= tol (median / p95 sweeps) |")
    out("|---|---|---|---|---|---|---|---|---|---|")
    for label, r in rows.items():
        n = len(r["err"])
        ex = f"{sum(r['exec_ok'])}/{n}" if execute else "-"
        out(f"| {label} | {n} | {sum(r['plan_ok'])}/{n} | {sum(r['valid'])}/{n} | {ex} | "
            f"{r['status'].count('converged')}/{n} | {1e3 * _pct(r['time'], 50):.0f} / {1e3 * _pct(r['time'], 95):.0f}"
            f" ms | {_pct(r['sweeps'], 50):.0f} / {_pct(r['sweeps'], 95):.0f} | {max(r['attempts'])} | "
            f"{sum(e <= tol for e in r['base_err'])}/{n} ({_pct(r['base_sweeps'], 50):.0f} / "
            f"{_pct(r['base_sweeps'], 95):.0f}) |")
        out(f"  {label}: planned error median {1e3 * _pct(r['err'], 50):.3f} mm, max {1e3 * max(r['err']):.3f} mm;"
            + (f" executed error median {1e3 * np.nanmedian(r['exec_err']):.3f} mm, max "
               f"{1e3 * np.nanmax(r['exec_err']):.3f} mm;" if execute else "")
            + f" baseline (thesis per-step weights, one cold solve) median {1e3 * _pct(r['base_err'], 50):.2f} mm,"
              f" max {1e3 * max(r['base_err']):.1f} mm")
    g = robot.config.goal_position
    p = plan_reach(robot, g)
    _, r1 = d.exp1(robot)
    e1 = np.linalg.norm(robot.fk(r1.trajectory[-1]) - g)
    out(f"thesis goal: experiment 1 (per-step weights) {1e3 * e1:.2f} mm in {r1.sweeps} sweeps; plan_reach "
        f"{1e3 * p.final_ee_error:.3f} mm in {p.sweeps} sweeps, {p.status}, validator {p.checks.get('validator')}")
    if sim is not None:
        sim.close()
    return rows
