"""Disturbance bench (part of ``rosrun agsim_aico bench``): experiment 1 under pushes, three columns.

(a) 20 N down on the tool from t = 3 s to the end; (b) the same as a 1 s gust (t = 3..4 s); (c) a reach
below the water line (z 1.2 m) with the water model on and a towing current along x; (a) again
with the numpy solver (cycle times); a population of 20 N pushes in seeded random directions. Columns:
open loop (the plan sent once), constrained AICO's feedback law u = o + O x closed loop, receding
horizon (agsim_aico.receding); per case also the commanded reference's own deviation from the nominal
path, and the receding horizon's whole-cycle times beside its solve times. Baseline in the same run:
the first landing's receding horizon and feedback law (``BASELINE``) on (0), (a) and (a) numpy. The load
average is printed (the 2 cores are shared). Figure: EE error over time for (a), (b), (c) ->
out/bench/disturbance.png.
"""
import argparse

import numpy as np

from agsim_aico import receding as rc

COLUMNS = ("open", "law", "rh")
LABELS = {"open": "open loop", "law": "feedback law", "rh": "receding horizon"}


def cycles(cy):
    """The receding horizon's cycle figures: count, missed deadlines, whole-cycle and solve times, sweeps."""
    return (f"cycles {cy['cycles']}, missed {cy['missed']}, cycle median {1e3 * cy['cycle_median']:.1f} ms, p95 "
            f"{1e3 * cy['cycle_p95']:.1f} ms, max {1e3 * cy['cycle_max']:.1f} ms (solve p95 {1e3 * cy['solve_p95']:.1f}"
            f" ms), sweeps {cy['sweeps_median']:.0f}")


def row(name, runs, columns=COLUMNS):
    cells = "  ".join(f"{1e3 * runs[c].final_error:7.1f} / {1e3 * runs[c].max_deviation:6.1f}" if c in runs
                      else f"{'-':>16}" for c in COLUMNS)
    return f"  {name:<24} {cells}   rh {cycles(runs['rh'].cycles)}" if "rh" in runs else f"  {name:<24} {cells}"


def reference_row(runs):
    """Third line of a case: the commanded reference's own max deviation from the nominal EE path."""
    return ("      commanded reference (fk of q_des) max deviation from the nominal path, mm: "
            + ", ".join(f"{LABELS[c]} {1e3 * runs[c].reference_deviation:.1f}" for c in COLUMNS if c in runs))


ABBREV = {"acceleration": "acc", "controller": "ctrl", "position": "pos", "velocity": "vel", "torque": "torque",
          "tracking": "track", "contact": "contact", "saturation": "sat", "collision": "coll", "timing": "timing"}


def verdicts(runs):
    """Second line of a case: contacts and the validator's verdict of each column's commanded reference."""
    cells = []
    for c in COLUMNS:
        v = runs[c].validation
        failed = ",".join(ABBREV.get(k, k) for k in v.get("failed_checks", ()))
        cells.append(f"{LABELS[c]}: contacts {runs[c].contacts}, validator {v.get('verdict', '-')}"
                     + (f" ({failed})" if failed else ""))
    return "      " + "; ".join(cells)


def plot(cases, path):
    from agsim_aico.figures import disturbance_errors   # the one set of figure functions
    disturbance_errors(cases, path, push_start=rc.PUSH_START)


#: the first landing's receding horizon (issue 15): plans from q + estimate, solved to convergence every
#: cycle, the problem rebuilt every cycle; its feedback law sent q + h u as a lone waypoint
BASELINE = dict(start="estimate", sweeps=None, budget=None, reuse=False, land=False)


def baseline(robot, nominal):
    """The same cases with the first landing's receding horizon and feedback law (``BASELINE``), this run."""
    print("  baseline in the same run (first landing: receding horizon from q + estimate, solved to convergence, "
          "problem rebuilt each cycle; feedback law sending q + h u):")
    z = rc.compare(robot, [0.0, 0.0, 0.0], nominal=nominal, columns=("law", "rh"), law="measured", **BASELINE)
    print(row("(0) no push, baseline", z))
    print(reference_row(z), flush=True)
    a = rc.compare(robot, [0.0, 0.0, -20.0], nominal=nominal, columns=("law", "rh"), law="measured", **BASELINE)
    print(row("(a) push, baseline", a), flush=True)
    n = rc.compare(robot, [0.0, 0.0, -20.0], nominal=nominal, backend="numpy", columns=("rh",), **BASELINE)
    print(f"  (a) baseline receding horizon, numpy solver: final {1e3 * n['rh'].final_error:.1f} mm, "
          f"{cycles(n['rh'].cycles)}", flush=True)


def main(argv=None):
    import os
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--population", type=int, default=6, help="random push directions (0: skip)")
    ap.add_argument("--out", default="out/bench/disturbance.png")
    a = ap.parse_args(argv)
    from agsim_description import load_model
    robot = load_model()
    goal = np.asarray(robot.config.goal_position)
    nominal = rc.nominal_plan(robot, goal)
    print("disturbances: experiment 1 (10 s reach), 20 N on the tool from t = 3 s; final error / max deviation "
          "from the nominal EE path at the same time (mm; row 0: the PD lag every column shares)")
    print(f"  load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores (shared: cycle times depend on it)")
    print(f"  {'case':<24} " + "  ".join(f"{LABELS[c]:>16}" for c in COLUMNS))
    z_runs = rc.compare(robot, [0.0, 0.0, 0.0], nominal=nominal)
    print(row("(0) no push (baseline)", z_runs))
    print(reference_row(z_runs), flush=True)
    a_runs = rc.compare(robot, [0.0, 0.0, -20.0], nominal=nominal, validate=True)
    print(row("(a) push to the end", a_runs))
    print(verdicts(a_runs))
    print(reference_row(a_runs), flush=True)
    b_runs = rc.compare(robot, [0.0, 0.0, -20.0], duration=1.0, nominal=nominal, validate=True)
    print(row("(b) 1 s gust", b_runs))
    print(verdicts(b_runs))
    print(reference_row(b_runs), flush=True)
    goal_c = np.asarray(rc.TOW_GOAL)
    c_runs = rc.compare(robot, None, goal=goal_c, nominal=rc.nominal_plan(robot, goal_c), water=rc.towing(),
                        validate=True)
    print(row(f"(c) water, {rc.TOW_CURRENT:g} m/s tow", c_runs))
    print(verdicts(c_runs))
    print(reference_row(c_runs), flush=True)
    depth = 1e3 * (rc.towing().level - rc.TOW_GOAL[2])
    print(f"      (c): goal {list(rc.TOW_GOAL)} m ({depth:.0f} mm below the surface), water model on "
          f"(agsim_description water.yaml), current {rc.TOW_CURRENT:g} m/s along x, no push; validator: each "
          f"column's commanded reference (sampled 0.05 s) under the same disturbance; ctrl = the controller's "
          f"joint goal tolerance, which no pushed arm meets")
    np_runs = rc.compare(robot, [0.0, 0.0, -20.0], nominal=nominal, backend="numpy", columns=("rh",))
    print(f"  (a) receding horizon, numpy solver: final {1e3 * np_runs['rh'].final_error:.1f} mm, "
          f"{cycles(np_runs['rh'].cycles)} (compiled above)", flush=True)
    baseline(robot, nominal)
    plot([("(a) 20 N down from t = 3 s to the end", a_runs, goal), ("(b) 20 N down, t = 3..4 s", b_runs, goal),
          (f"(c) water, tow {rc.TOW_CURRENT:g} m/s along x", c_runs, goal_c)], a.out)
    print(f"  figure: {a.out}; load average {os.getloadavg()[0]:.2f}")
    if a.population > 0:
        rng = np.random.default_rng(15)
        fin = {c: [] for c in ("open", "rh")}
        for _ in range(a.population):
            d = rng.normal(size=3)
            runs = rc.compare(robot, 20.0 * d / np.linalg.norm(d), nominal=nominal, columns=("open", "rh"))
            for c in fin:
                fin[c].append(runs[c].final_error)
        o, r = 1e3 * np.array(fin["open"]), 1e3 * np.array(fin["rh"])
        print(f"  population: {a.population} pushes of 20 N, seeded random directions (seed 15), final error mm:")
        print(f"    open loop (baseline): median {np.median(o):.1f}, max {o.max():.1f}; receding horizon: median "
              f"{np.median(r):.1f}, max {r.max():.1f}; within 5 mm: open {int(np.sum(o <= 5))}, rh "
              f"{int(np.sum(r <= 5))} of {a.population}")
    return 0
