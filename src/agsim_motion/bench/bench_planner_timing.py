"""agsim_planning's time parameterisation, judged by agsim_sim's validator on a population: N RRTConnect plans
from the thesis start to random joint goals (``rosrun agsim_planning timing_population``), each timed two ways
in the same run: now (the controller's quintic checked by its exact extrema, agsim_motion/segment_extrema.hpp)
and before (16 or 33 samples a segment, the baseline kept in timing_population.cpp). A plan passes when the
validator's static limit checks (position, velocity, acceleration, torque) pass from the robot's start."""
import json
import os
import subprocess

import numpy as np

GOALS = int(os.environ.get("AGSIM_BENCH_RRT_GOALS", "20"))
LIMIT_CHECKS = ("position", "velocity", "acceleration", "torque")


def plans(goals, seed=1, position=False):
    try:
        out = subprocess.run(["rosrun", "agsim_planning", "timing_population", "--goals", str(goals), "--seed",
                              str(seed)] + (["--position"] if position else []), check=False, capture_output=True,
                             text=True, timeout=1200)
    except (OSError, subprocess.TimeoutExpired) as e:
        return None, str(e)
    rows = [json.loads(line) for line in out.stdout.splitlines() if line.startswith("{")]
    for r in rows:
        for key in ("exact", "sampled"):
            r[key]["time"] = np.ravel(r[key]["time"])      # printed as one row
    return rows, out.stderr.strip()[-300:]


def dense_peak_ratio(tr, amax, per_segment=64):
    """Largest |acceleration| / limit of the quintics through the plan's points, from an independent solve of
    each segment's 6x6 boundary-value system, sampled ``per_segment`` + 1 times a segment."""
    t = np.asarray(tr["time"], float)
    P, V, A = (np.asarray(tr[k], float) for k in ("positions", "velocities", "accelerations"))
    T = np.diff(t)
    K = T.size
    M = np.zeros((K, 6, 6))
    M[:, 0, 0] = M[:, 1, 1] = 1.0
    M[:, 2, 2] = 2.0
    for k in range(6):
        M[:, 3, k] = T ** k
        M[:, 4, k] = k * T ** max(k - 1, 0) if k else 0.0
        M[:, 5, k] = k * (k - 1) * T ** max(k - 2, 0) if k > 1 else 0.0
    b = np.stack([P[:-1], V[:-1], A[:-1], P[1:], V[1:], A[1:]], axis=1)       # (K, 6, n)
    c = np.linalg.solve(M, b)                                                    # (K, 6, n)
    s = np.linspace(0.0, 1.0, per_segment + 1)[None, :] * T[:, None]            # (K, S)
    acc = sum(k * (k - 1) * c[:, k, None, :] * s[..., None] ** (k - 2) for k in range(2, 6))
    return float(np.max(np.abs(acc) / amax))


def judge(names, tr, start):
    from agsim_sim.validate import validate_arrays
    rep = validate_arrays(names, tr["time"], tr["positions"], tr["velocities"], tr["accelerations"],
                          dynamic=False, start=start)
    failed = [c for c in LIMIT_CHECKS if rep.checks.get(c, {}).get("status") == "fail"]
    acc = rep.checks.get("acceleration", {}).get("max_abs")
    return failed, (None if acc is None else np.asarray(acc, float)), rep


def main():
    try:
        from agsim_sim.validate.validator import default_model
    except ImportError as e:
        print(f"planner timing population: skipped ({e})")
        return 0
    model = default_model()
    for position in (False, True):
        population(model, position)
    return 0


def population(model, position):
    rows, err = plans(GOALS, position=position)
    if not rows:
        print(f"planner timing population: no plans ({err})")
        return
    amax = np.asarray(model.config.max_acceleration() if hasattr(model, "config") else [np.inf] * model.n, float)
    goals = "end-effector positions (IK included)" if position else "joint goals"
    print(f"agsim_planning time parameterisation, {len(rows)} RRTConnect plans to random {goals}, judged by "
          "agsim_sim's validator (static limit checks):")
    for key, label in (("exact", "now: exact spline extrema"), ("sampled", "before: 16 / 33 samples a segment")):
        ok, ok_plan, worst, dur, fails, over, peak = 0, 0, 0.0, [], {}, 0, 0.0
        for r in rows:
            tr = r[key]
            failed, acc, _ = judge(r["joint_names"], tr, tr["positions"][0])
            ok += not failed
            ok_plan += not judge(r["joint_names"], tr, None)[0]
            for c in failed:
                fails[c] = fails.get(c, 0) + 1
            if acc is not None and np.all(np.isfinite(amax)):
                worst = max(worst, float(np.max(acc / amax)))
            dur.append(tr["time"][-1])
            r_peak = dense_peak_ratio(tr, amax, 256)
            over += r_peak > 1.0 + 1e-9
            peak = max(peak, r_peak)
        print(f"  {label:<34} pass {ok:3d} / {len(rows)} from the robot's start ({ok_plan} / {len(rows)} from the "
              f"plan's first state)   failed {fails or '-'}   largest acceleration / limit {worst:.4f}   "
              f"median duration {np.median(dur):.2f} s")
        print(f"  {'':<34} the plans' own splines (independent 6x6 solve, 257 samples a segment): {over} / {len(rows)} "
              f"exceed an acceleration limit, largest acceleration / limit {peak:.6f}")


if __name__ == "__main__":
    main()
