"""Sweep benchmark (``rosrun agsim_sweep bench``, ``make bench``), all figures from the same run.

1. jobs per minute of one workload (workspace-map jobs: AICO plan + static validation + execution in the
   ROS-free simulator loop as it is today): serially in this process without Dask (the baseline), on a
   LocalCluster of 1 and of 2 single-threaded worker processes; speed-up 2 vs 1 (target >= 1.8x) and
   Dask's overhead per job, (wall(1 worker) - wall(serial)) / jobs, against the serial job time
   (target < 5 %). Workers are warmed up (imports, model) before the clock starts; BLAS has one thread
   everywhere. Where each job's time goes (plan / validate / simulate) is printed too.
2. ``--full``: a 500-goal workspace map over the tank (z from 1.15 m) and a 200-run Monte-Carlo check
   end to end (spec check, cluster start, jobs, table, plots, page), with their wall times.
The machine may be shared: the load average is printed beside the figures.
"""
import argparse
import os
import tempfile
import time

from agsim_sweep import blas

blas.pin_one_thread()


def _load():
    try:
        return "load average %.2f %.2f %.2f on %d cores" % (*os.getloadavg(), os.cpu_count() or 1)
    except OSError:
        return "load average unknown"


def bench_spec(out, jobs, T):
    from agsim_sweep import spec as S
    return S.check({"kind": "workspace_map", "name": "bench", "seed": 11,
                    "goals": {"box": {"lo": [0.8, -2.6, 1.15], "hi": [3.3, -1.5, 1.7], "count": jobs}},
                    "aico": {"T": T, "h": 0.1}, "output": {"dir": out, "html": False, "plots": False}})


def serial_rate(sp):
    from agsim_sweep import jobs as J
    J.run(sp.jobs[0])                                      # warm-up: imports, model
    t = time.perf_counter()
    rows = [J.run(j) for j in sp.jobs]
    wall = time.perf_counter() - t
    return wall, rows


def dask_rate(sp, n_workers):
    from distributed import Client
    from agsim_sweep import engine, jobs as J
    cluster = engine.local_cluster(n_workers)
    with Client(cluster) as c:
        c.wait_for_workers(n_workers, timeout=120)
        warm = [c.submit(J.run, sp.jobs[0], key=f"warm-{i}", workers=[w]) for i, w in
                enumerate(c.scheduler_info()["workers"])]
        c.gather(warm)
        del warm
        t = time.perf_counter()
        res = engine.run_sweep(sp, client=c, fresh=True, progress=False, log=lambda s: None, render=False)
        wall = time.perf_counter() - t
    cluster.close()
    return wall, res


def _cpu(rows):
    return sum(float(r["cpu_s"]) for r in rows) / max(len(rows), 1)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="bench", description=__doc__.split("\n")[0])
    ap.add_argument("--jobs", type=int, default=24, help="jobs per throughput measurement (default 24)")
    ap.add_argument("--T", type=int, default=60, help="AICO steps of the benchmark jobs (default 60)")
    ap.add_argument("--rounds", type=int, default=2, help="rounds of (serial, 1, 2 workers); best wall each")
    ap.add_argument("--full", action="store_true", help="also the 500-goal map and the 200-run Monte-Carlo")
    ap.add_argument("--out", default=None, help="where the --full sweeps write (default: a temporary folder)")
    a = ap.parse_args(argv)
    tmp = tempfile.mkdtemp(prefix="agsim-sweep-bench-")
    print(f"sweep throughput: {a.jobs} workspace-map jobs (AICO T = {a.T}, h = 0.1 s; static validation; "
          f"execution in today's ROS-free simulator loop), BLAS 1 thread, best of {a.rounds} interleaved rounds; "
          f"{_load()}")
    best = {}
    for k in range(a.rounds):
        ws, rows = serial_rate(bench_spec(os.path.join(tmp, "serial"), a.jobs, a.T))
        w1, r1 = dask_rate(bench_spec(os.path.join(tmp, "w1"), a.jobs, a.T), 1)
        w2, r2 = dask_rate(bench_spec(os.path.join(tmp, "w2"), a.jobs, a.T), 2)
        print(f"  round {k + 1}: serial {ws:.1f} s, 1 worker {w1:.1f} s, 2 workers {w2:.1f} s; {_load()}")
        for name, w, rs in (("serial", ws, rows), ("w1", w1, r1.rows), ("w2", w2, r2.rows)):
            if name not in best or w < best[name][0]:
                best[name] = (w, rs)
    (ws, rows), (w1, rows1), (w2, rows2) = best["serial"], best["w1"], best["w2"]
    n = a.jobs
    per = ws / n
    part = {k: sum(float(r[k]) for r in rows) / n for k in ("plan_s", "validate_s", "sim_s")}
    print(f"  serial (no Dask) : {60 * n / ws:7.1f} jobs/min  ({per:.3f} s wall, {_cpu(rows):.3f} s CPU per job: "
          f"plan {part['plan_s']:.3f}, validate {part['validate_s']:.3f}, simulate {part['sim_s']:.3f} s)")
    print(f"  Dask, 1 worker   : {60 * n / w1:7.1f} jobs/min  ({_cpu(rows1):.3f} s CPU per job in the worker)")
    print(f"  Dask, 2 workers  : {60 * n / w2:7.1f} jobs/min  ({_cpu(rows2):.3f} s CPU per job in the workers)")
    speed = w1 / w2
    over = (w1 - ws) / n
    print(f"  speed-up 2 vs 1 workers: {speed:.2f}x (target >= 1.8x: {'met' if speed >= 1.8 else 'NOT met'})")
    print(f"  Dask overhead per job: {1000 * over:.1f} ms = {100 * over / per:.1f} % of a serial job "
          f"(target < 5 %: {'met' if over / per < 0.05 else 'NOT met'})")
    c_s, c_1 = _cpu(rows), _cpu(rows1)
    print(f"  the same in CPU time (load-independent): a job costs {1000 * (c_1 - c_s):.1f} ms = "
          f"{100 * (c_1 - c_s) / c_s:.1f} % more CPU in a Dask worker (its threads included) than serially; "
          f"CPU share of the serial run {100 * c_s / per:.0f} % of a core")
    print("  (wall figures: the machine is shared; when the load average exceeds the cores, wall ratios measure "
          "the share of the CPU each run got, not Dask)")
    if a.full:
        full(a.out or tmp)
    return 0


def full(out):
    from agsim_sweep import engine, plans, spec as S
    print(f"\nend to end, LocalCluster of {os.cpu_count()} workers; {_load()}")
    t = time.perf_counter()
    sp = S.check({"kind": "workspace_map", "name": "500-goal workspace map", "seed": 1,
                  "goals": {"box": {"lo": [0.3, -2.8, 1.15], "hi": [3.7, -1.3, 1.9], "count": 500}},
                  "aico": {"T": 60, "h": 0.1}, "output": {"dir": os.path.join(out, "map500")}})
    res = engine.run_sweep(sp, fresh=True, progress=True)
    w = time.perf_counter() - t
    print(f"  500-goal workspace map : {w:7.1f} s wall ({res.ok} ran, {res.failed + res.killed} failed to run, "
          f"{sum(1 for r in res.rows if r.get('passed') == 'True')} succeed); {res.outputs.get('html')}")
    t = time.perf_counter()
    plan = plans.aico_plan_file(os.path.join(out, "mc_plan.yaml"), T=60)
    sp = S.check({"kind": "monte_carlo", "name": "200-run Monte-Carlo", "seed": 7, "plan": plan, "runs": 200,
                  "perturb": {"gains": 0.2, "payload": [0, 2], "friction": [0, 0.01], "start_offset": 0.005,
                              "start_delay": [0, 0.05]},
                  "tolerance": {"final": 0.005, "path": 0.05}, "output": {"dir": os.path.join(out, "mc200")}})
    res = engine.run_sweep(sp, fresh=True, progress=True)
    w = time.perf_counter() - t
    k = sum(1 for r in res.rows if r.get("passed") == "True")
    from agsim_sweep.outputs import wilson
    lo, hi = wilson(k, len(res.rows))
    print(f"  200-run Monte-Carlo    : {w:7.1f} s wall (pass {k}/{len(res.rows)}, 95 % Wilson "
          f"{100 * lo:.0f}-{100 * hi:.0f} %); {res.outputs.get('html')}")
    print(f"  {_load()} (after)")
