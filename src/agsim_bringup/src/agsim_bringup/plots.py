"""Plots of the thesis' Ch. V arm figures from the recorded runs (matplotlib, Agg backend).

A run is a dict with ``plan`` (agsim_bringup.plan.Plan), ``plan_ee`` (N, 3), ``exec`` (Execution or None).
Each function writes one PNG and returns its path.
"""
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from agsim_bringup import metrics  # noqa: E402

JOINTS = ["xgantry_baselink", "ytrackplate_xgantry", "joint_s", "joint_l", "joint_e", "joint_u", "joint_r",
          "joint_b", "joint_t"]
STYLE = {"aico": dict(color="tab:green"), "rrt": dict(color="tab:blue"),
         "exec": dict(color="tab:orange"), "ref": dict(color="tab:red", ls="--"),
         "aico_exec": dict(color="tab:orange"), "rrt_exec": dict(color="tab:purple"),
         "rrt_raw": dict(color="tab:cyan"), "rrt_raw_exec": dict(color="tab:pink")}


def _save(fig, path):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _ee_lines(curves, goal=None, reference=None, start=None, title="", ref_t=None):
    """curves: list of (label, t, p (N,3), style). 3-D view plus x, y, z against time."""
    fig = plt.figure(figsize=(12, 5.2))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    for label, _, p, st in curves:
        ax.plot(p[:, 0], p[:, 1], p[:, 2], label=label, **st)
    if reference is not None:
        ax.plot(reference[:, 0], reference[:, 1], reference[:, 2], label="reference", **STYLE["ref"])
    if goal is not None:
        ax.scatter(*goal, color="tab:red", marker="*", s=120, label="goal")
    if start is not None:
        ax.scatter(*start, color="k", marker="o", s=30, label="start")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(title)
    ax.legend(fontsize=8, loc="upper left")
    for k, axis in enumerate("xyz"):
        a = fig.add_subplot(3, 2, 2 * k + 2)
        for label, t, p, st in curves:
            a.plot(t, p[:, k], label=label, **st)
        if reference is not None and ref_t is not None:
            a.plot(ref_t, reference[:, k], **STYLE["ref"])
        if goal is not None:
            a.axhline(goal[k], color="tab:red", lw=0.8, ls=":")
        a.set_ylabel(f"{axis} (m)")
        a.grid(alpha=0.3)
    a.set_xlabel("t (s)")
    return fig


def ee_trajectory(path, runs, goal=None, reference=None, ref_t=None, title="End-effector trajectory"):
    """runs: list of (label prefix, run, style key). Planned and executed EE paths."""
    curves = []
    for label, run, key in runs:
        curves.append((f"{label} planned", run["plan"].t, run["plan_ee"], STYLE[key]))
        ex = run.get("exec")
        if ex is not None and len(ex.t):
            st = STYLE.get(key + "_exec", STYLE["exec"])
            curves.append((f"{label} executed (sim)", ex.t, ex.ee, dict(st, lw=1.0, ls="-.")))
    start = runs[0][1]["plan_ee"][0] if runs else None
    return _save(_ee_lines(curves, goal, reference, start, title, ref_t), path)


def cost_curves(path, series, title="Trajectory cost over iterations"):
    """series: list of (label, cost history)."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for label, hist in series:
        if hist:
            ax.semilogy(np.arange(len(hist)), hist, marker="o", ms=3, label=label)
    ax.set_xlabel("iteration (sweep; 0 = the initial trajectory q_t = q_0)")
    ax.set_ylabel("trajectory cost")
    ax.set_title(title)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return _save(fig, path)


def joints(path, runs, which, title, executed=True):
    """Joint positions against time for the joints ``which`` (indices), one subplot each."""
    n = len(which)
    cols = 2 if n <= 4 else 3
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.8 * rows), squeeze=False)
    for k, j in enumerate(which):
        ax = axes[k // cols][k % cols]
        for label, run, st in runs:
            ax.plot(run["plan"].t, run["plan"].q[:, j], label=f"{label} planned", **st)
            ex = run.get("exec")
            if executed and ex is not None and len(ex.t):
                ax.plot(ex.t, ex.q[:, j], label=f"{label} executed", lw=0.9, ls="-.", color=st.get("color"),
                        alpha=0.7)
        ax.set_title(JOINTS[j], fontsize=10)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("m" if j < 2 else "rad")
        ax.grid(alpha=0.3)
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].axis("off")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(title)
    return _save(fig, path)


def reference_vs_tracked(path, run, reference, ref_t, title):
    """Reference and tracked (planned, executed) coordinates against time (Figs. 28, 31)."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    ex = run.get("exec")
    for k, axis in enumerate("xyz"):
        ax = axes[k]
        ax.plot(ref_t, reference[:, k], label="reference", **STYLE["ref"])
        ax.plot(run["plan"].t, run["plan_ee"][:, k], label="AICO planned", **STYLE["aico"])
        if ex is not None and len(ex.t):
            ax.plot(ex.t, ex.ee[:, k], label="executed (sim)", lw=1.0, ls="-.", **STYLE["exec"])
        ax.set_ylabel(f"{axis} (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(title)
    return _save(fig, path)


def tracking_errors(path, runs, reference, ref_t, title, nearest=True):
    """Per-axis tracking error (mm) (Fig. 34); runs: (label, t, ee, style) with t on the reference's clock.

    ``nearest``: error to the nearest reference point (timing-free, fair to a planner with its own
    timing), plotted against the run's time; else the error at the reference's times.
    """
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for label, t, ee, st in runs:
        keep = t <= ref_t[-1] + 1e-9
        if nearest:
            e = 1e3 * metrics.nearest_path_error(ee[keep], reference)["err"]
            tt = t[keep]
        else:
            e = 1e3 * (metrics.interp_at(t, ee, np.clip(ref_t, t[0], t[-1])) - reference)
            tt = ref_t
        for k in range(3):
            axes[k].plot(tt, e[:, k], label=label, **st)
    for k, axis in enumerate("xyz"):
        axes[k].set_ylabel(f"{axis} error (mm)")
        axes[k].grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    note = " (error to the nearest reference point)" if nearest else ""
    axes[-1].set_xlabel("t (s), on the reference's clock" + note)
    fig.suptitle(title)
    return _save(fig, path)


def execution_error(path, run, title):
    """Executed minus planned joint positions against time (the simulator's tracking)."""
    ex = run.get("exec")
    if ex is None or not len(ex.t):
        return None
    plan = run["plan"]
    qp = metrics.interp_at(plan.t, plan.q, np.clip(ex.t, 0, plan.t[-1]))
    e = ex.q - qp
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for j in range(2):
        axes[0].plot(ex.t, 1e3 * e[:, j], label=JOINTS[j])
    for j in range(2, 9):
        axes[1].plot(ex.t, 1e3 * e[:, j], label=JOINTS[j])
    axes[0].set_ylabel("gantry error (mm)")
    axes[1].set_ylabel("arm error (mrad)")
    axes[1].set_xlabel("t (s)")
    for a in axes:
        a.grid(alpha=0.3)
        a.legend(fontsize=7, ncol=3)
    fig.suptitle(title)
    return _save(fig, path)


def ee_top_view(path, runs, obstacles, goal=None, title="End-effector paths around the obstacles", margin=0.05):
    """EE paths (planned and executed) from above (x-y) and from the side (x-z) with the obstacles'
    outlines (solid) and their safety margin (dashed). runs: list of (label, run, style key)."""
    from matplotlib.patches import Circle, Rectangle
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    for ax, (i, j), names in ((axes[0], (0, 1), ("x", "y")), (axes[1], (0, 2), ("x", "z"))):
        for label, run, key in runs:
            p = run["plan_ee"]
            ax.plot(p[:, i], p[:, j], label=f"{label} planned", **STYLE[key])
            ex = run.get("exec")
            if ex is not None and len(ex.t):
                ax.plot(ex.ee[:, i], ex.ee[:, j], label=f"{label} executed (sim)", lw=1.0, ls="-.",
                        **STYLE.get(key + "_exec", STYLE["exec"]))
        for ob in obstacles:
            c = np.asarray(ob.position)
            if ob.type == 3:
                r, half = ob.dimensions[1], 0.5 * ob.dimensions[0]
                size = (r, r, half)
            elif ob.type == 2:
                size = (ob.dimensions[0],) * 3
            else:
                size = tuple(0.5 * np.asarray(ob.dimensions))
            for pad, ls in ((0.0, "-"), (margin, "--")):
                if ob.type in (2, 3) and (i, j) == (0, 1):
                    patch = Circle((c[i], c[j]), size[0] + pad, fill=pad == 0, alpha=0.5 if pad == 0 else 1,
                                   color="tab:brown", ls=ls, lw=1.2)
                else:
                    patch = Rectangle((c[i] - size[i] - pad, c[j] - size[j] - pad), 2 * (size[i] + pad),
                                      2 * (size[j] + pad), fill=pad == 0, alpha=0.5 if pad == 0 else 1,
                                      color="tab:brown", ls=ls, lw=1.2)
                ax.add_patch(patch)
        if goal is not None:
            ax.scatter(goal[i], goal[j], color="tab:red", marker="*", s=120, label="goal", zorder=5)
        if runs:
            s0 = runs[0][1]["plan_ee"][0]
            ax.scatter(s0[i], s0[j], color="k", marker="o", s=30, label="start", zorder=5)
        ax.set_xlabel(f"{names[0]} (m)")
        ax.set_ylabel(f"{names[1]} (m)")
        ax.set_title(f"{'from above' if j == 1 else 'from the side'} ({names[0]}-{names[1]})", fontsize=10)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(title)
    return _save(fig, path)
