"""The demo's figures of each experiment from its runs, drawn by agsim_aico.figures (the one set of figure
functions); this module only turns runs into curves and picks the figures of each thesis experiment.

A run is a dict with ``plan`` (agsim_bringup.plan.Plan), ``plan_ee`` (N, 3), ``exec`` (Execution or None).
"""
import numpy as np

from agsim_aico import figures as F
from agsim_bringup import metrics

STYLE = F.STYLE


def _executed(run):
    ex = run.get("exec")
    return ex if ex is not None and len(ex.t) else None


def ee_curves(runs):
    """(label, t, EE, style) of each run's plan and execution; runs: [(label, run, style key)]."""
    curves = []
    for label, run, key in runs:
        curves.append((f"{label} planned", run["plan"].t, run["plan_ee"], STYLE[key]))
        ex = _executed(run)
        if ex is not None:
            st = STYLE.get(key + "_exec", STYLE["exec"])
            curves.append((f"{label} executed (sim)", ex.t, ex.ee, dict(st, lw=1.0, ls="-.")))
    return curves


def ee_trajectory(path, runs, goal=None, reference=None, ref_t=None, title="End-effector trajectory"):
    """Planned and executed EE paths of runs [(label prefix, run, style key)]."""
    start = runs[0][1]["plan_ee"][0] if runs else None
    return F.ee_paths(path, title, ee_curves(runs), goal=goal, start=start, reference=reference, ref_t=ref_t)


def joints(path, runs, which, title):
    """Planned and executed joints ``which``; runs: [(label, run, style dict)]."""
    curves = []
    for label, run, st in runs:
        curves.append((f"{label} planned", run["plan"].t, run["plan"].q, st))
        ex = _executed(run)
        if ex is not None:
            curves.append((f"{label} executed", ex.t, ex.q, dict(lw=0.9, ls="-.", color=st.get("color"), alpha=0.7)))
    return F.joints(path, curves, which, title)


def reference_vs_tracked(path, run, reference, ref_t, title):
    curves = [("AICO planned", run["plan"].t, run["plan_ee"], STYLE["aico"])]
    ex = _executed(run)
    if ex is not None:
        curves.append(("executed (sim)", ex.t, ex.ee, dict(STYLE["exec"], lw=1.0, ls="-.")))
    return F.reference_axes(path, title, ref_t, reference, curves)


def tracking_errors(path, runs, reference, ref_t, title):
    """Per-axis error (mm) to the nearest reference point (timing-free, fair to a planner with its own
    timing) against the run's time; runs: (label, t, ee, style) with t on the reference's clock."""
    curves = []
    for label, t, ee, st in runs:
        keep = t <= ref_t[-1] + 1e-9
        curves.append((label, t[keep], 1e3 * metrics.nearest_path_error(ee[keep], reference)["err"], st))
    return F.axis_errors(path, title, curves, "t (s), on the reference's clock (error to the nearest reference "
                         "point)")


def execution_error(path, run, title):
    """Executed minus planned joint positions against time (the simulator's tracking)."""
    ex = _executed(run)
    if ex is None:
        return None
    plan = run["plan"]
    return F.joint_errors(path, title, ex.t, ex.q - metrics.interp_at(plan.t, plan.q, np.clip(ex.t, 0, plan.t[-1])))


def ee_top_view(path, runs, obstacles, goal=None, title="End-effector paths around the obstacles"):
    curves = []
    for label, run, key in runs:
        curves.append((f"{label} planned", run["plan_ee"], STYLE[key]))
        ex = _executed(run)
        if ex is not None:
            st = dict(STYLE.get(key + "_exec", STYLE["exec"]), lw=1.0, ls="-.")
            curves.append((f"{label} executed (sim)", ex.ee, st))
    start = runs[0][1]["plan_ee"][0] if runs else None
    return F.plan_views(path, title, curves, obstacles, goal=goal, start=start)


def _planner_runs(runs, n, keys):
    names = {"aico": "AICO", "rrt": "RRT", "rrt_raw": "RRT not simplified"}
    return [(names[k], runs[(n, k)], k) for k in keys if (n, k) in runs]


def plots_for(exp, runs, P):
    """[(png, caption)] of experiment ``exp``'s figures from ``runs`` {(number, planner): run}, into folder P."""
    out = []
    n = exp.number
    run, rrt = runs.get((n, "aico")), runs.get((n, "rrt"))
    ref_t = exp.h * np.arange(exp.T + 1)
    if n == 1 and run:
        out.append((ee_trajectory(f"{P}/fig18_ee_trajectory.png", [("AICO", run, "aico")], goal=exp.goal,
                                  title="Fig. 18: end-effector trajectory (target reaching, H = I)"),
                    "Fig. 18: end-effector trajectory, planned and executed"))
        out.append((F.cost_curves(f"{P}/fig19_cost.png", [("AICO, H = I", run["plan"].cost_history)],
                                  "Fig. 19: trajectory cost over iterations"), "Fig. 19: trajectory cost"))
    if n == 2 and run:
        base = runs.get((1, "aico"))
        pairs = [("H = I", base, STYLE["aico"])] if base else []
        pairs.append(("H = diag(10,5,1..)", run, dict(color="tab:brown")))
        out.append((ee_trajectory(f"{P}/fig21_ee_uniform_vs_nonuniform.png",
                                  ([("H = I", base, "aico")] if base else []) + [("H = diag(10,5,1..)", run, "rrt")],
                                  goal=exp.goal, title="Fig. 21: EE trajectories, uniform vs non-uniform H"),
                    "Fig. 21: end-effector trajectories, uniform vs non-uniform control cost"))
        out.append((joints(f"{P}/fig22_gantry_joints.png", pairs, [0, 1],
                           "Fig. 22: XY-gantry joints, uniform vs non-uniform H"),
                    "Fig. 22: gantry joint trajectories"))
        out.append((joints(f"{P}/fig23_arm_joints.png", pairs, list(range(2, 9)),
                           "Fig. 23: arm joints, uniform vs non-uniform H"), "Fig. 23: arm joint trajectories"))
        series = [("H = diag(10,5,1..)", run["plan"].cost_history)]
        if base:
            series.insert(0, ("H = I", base["plan"].cost_history))
        out.append((F.cost_curves(f"{P}/exp2_cost.png", series, "Trajectory cost, uniform vs non-uniform H"),
                    "Trajectory cost over iterations, uniform vs non-uniform H"))
    if n == 3 and (run or rrt):
        rs = _planner_runs(runs, n, ("aico", "rrt", "rrt_raw"))
        out.append((ee_trajectory(f"{P}/fig25_ee_aico_vs_rrt.png", rs, goal=exp.goal,
                                  title="Fig. 25: EE trajectories, AICO vs RRT (target reaching)"),
                    "Fig. 25: end-effector trajectories, AICO vs RRT"))
        if run and rrt:
            out.append((joints(f"{P}/exp3_joints_aico_vs_rrt.png",
                               [("AICO", run, STYLE["aico"]), ("RRT", rrt, STYLE["rrt"])], list(range(9)),
                               "Joint trajectories, AICO vs RRT (target reaching)"), "Joint trajectories, AICO vs RRT"))
    if n == "3b" and (run or rrt):
        rs = _planner_runs(runs, n, ("aico", "rrt", "rrt_raw"))
        out.append((ee_top_view(f"{P}/exp3b_ee_around_the_probe.png", rs, exp.obstacles, goal=exp.goal,
                                title="Experiment 3b: EE paths around the wave probe, from above"),
                    "Experiment 3b: end-effector paths around the wave probe (from above; the circle is the "
                    "probe, dashed its 5 cm safety margin)"))
        out.append((ee_trajectory(f"{P}/exp3b_ee_aico_vs_rrt.png", rs, goal=exp.goal,
                                  title="Experiment 3b: EE trajectories, AICO vs RRT, with a wave probe"),
                    "Experiment 3b: end-effector trajectories, AICO vs RRT"))
    if n in (4, 5) and run:
        f1, f2 = ("27", "28") if n == 4 else ("30", "31")
        shape = "sinusoidal" if n == 4 else "elliptical"
        out.append((ee_trajectory(f"{P}/fig{f1}_ee_{shape}.png", [("AICO", run, "aico")], reference=exp.reference,
                                  ref_t=ref_t, title=f"Fig. {f1}: EE trajectory, {shape} tracking"),
                    f"Fig. {f1}: end-effector trajectory, {shape} tracking"))
        out.append((reference_vs_tracked(f"{P}/fig{f2}_reference_vs_tracked.png", run, exp.reference, ref_t,
                                         f"Fig. {f2}: reference and tracked {shape} trajectories"),
                    f"Fig. {f2}: reference vs tracked ({shape})"))
    if n == 6 and (run or rrt):
        rs = _planner_runs(runs, n, ("aico", "rrt"))
        out.append((ee_trajectory(f"{P}/fig33_ee_ellipse_aico_vs_rrt.png", rs, reference=exp.reference, ref_t=ref_t,
                                  title="Fig. 33: EE trajectories, AICO vs RRT (ellipse)"),
                    "Fig. 33: end-effector trajectories, AICO vs RRT (ellipse)"))
        curves = []
        for label, r, key in rs:   # each run on the reference's clock (same fraction of its duration)
            sc = ref_t[-1] / r["plan"].t[-1] if r["plan"].t[-1] > 0 else 1.0
            note = "" if abs(sc - 1) < 1e-6 else f" (time x{sc:.2f})"
            curves.append((f"{label} planned{note}", r["plan"].t * sc, r["plan_ee"], STYLE[key]))
            ex = _executed(r)
            if ex is not None:
                curves.append((f"{label} executed{note}", ex.t * sc, ex.ee, dict(STYLE[key + "_exec"], ls="-.")))
        out.append((tracking_errors(f"{P}/fig34_tracking_error.png", curves, exp.reference, ref_t,
                                    "Fig. 34: tracking error per axis, AICO vs RRT (ellipse)"),
                    "Fig. 34: tracking error per axis (x, y, z), AICO vs RRT"))
    for planner in ("aico", "rrt", "rrt_raw"):
        r = runs.get((n, planner))
        if r is not None and not r.get("shared_with"):
            p = execution_error(f"{P}/exp{n}_{planner}_sim_tracking.png", r,
                                f"Experiment {n}, {planner.upper()}: executed minus planned joints (sim)")
            if p:
                out.append((p, f"Experiment {n} ({planner.upper()}): executed minus planned joint positions"))
    return out
