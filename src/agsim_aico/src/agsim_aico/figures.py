"""The one set of figure functions (matplotlib, Agg) of the thesis' Ch. V figures and agsim's own.

Used by ``rosrun agsim_aico experiments`` (planned runs), the demo (agsim_bringup.figures: planned and
executed runs) and the disturbance bench. Every function takes arrays, writes one PNG and returns its
path. A curve is ``(label, t, P, style)`` or ``(label, P, style)`` where a style is a matplotlib
format string ("b-") or a dict of line properties.
"""
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

JOINTS = ["xgantry_baselink", "ytrackplate_xgantry", "joint_s", "joint_l", "joint_e", "joint_u", "joint_r",
          "joint_b", "joint_t"]
STYLE = {"aico": dict(color="tab:green"), "rrt": dict(color="tab:blue"),
         "exec": dict(color="tab:orange"), "ref": dict(color="tab:red", ls="--"),
         "aico_exec": dict(color="tab:orange"), "rrt_exec": dict(color="tab:purple"),
         "rrt_raw": dict(color="tab:cyan"), "rrt_raw_exec": dict(color="tab:pink"),
         "open": dict(color="tab:red"), "law": dict(color="tab:purple"), "rh": dict(color="tab:green")}
#: experiment 12's columns
COLUMNS = ("open", "law", "rh")
COLUMN_LABELS = {"open": "open loop", "law": "feedback law", "rh": "receding horizon"}


def save(fig, path, dpi=110):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def _line(ax, style, *xy, **kw):
    if isinstance(style, str):
        return ax.plot(*xy, style, **kw)
    return ax.plot(*xy, **{**(style or {}), **kw})


def ee_paths(path, title, curves, goal=None, start=None, reference=None, ref_t=None, points=(), over_time=True):
    """End-effector paths in 3-D (equal axis scales), and with ``over_time`` x, y, z against time beside.
    curves: [(label, t, P (N, 3), style)]; points: [(label, p (3,), marker)]."""
    fig = plt.figure(figsize=(12, 5.2) if over_time else (6.4, 5.2))
    ax = fig.add_subplot(1, 2, 1, projection="3d") if over_time else fig.add_subplot(projection="3d")
    for label, _, P, st in curves:
        _line(ax, st, P[:, 0], P[:, 1], P[:, 2], label=label)
    if reference is not None:
        _line(ax, STYLE["ref"], reference[:, 0], reference[:, 1], reference[:, 2], label="reference")
    pts = list(points) + ([("goal", goal, "*")] if goal is not None else []) + \
        ([("start", start, "o")] if start is not None else [])
    for label, p, marker in pts:
        ax.scatter(*p, marker=marker, s=120 if marker == "*" else 30, label=label,
                   color="tab:red" if label == "goal" else ("k" if label == "start" else None))
    allp = np.vstack([P for _, _, P, _ in curves] + ([reference] if reference is not None else [])
                     + [np.atleast_2d(p) for _, p, _ in pts])
    c, half = 0.5 * (allp.max(0) + allp.min(0)), 0.5 * max(float(np.max(allp.max(0) - allp.min(0))), 0.05)
    ax.set_xlim(c[0] - half, c[0] + half)
    ax.set_ylim(c[1] - half, c[1] + half)
    ax.set_zlim(c[2] - half, c[2] + half)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(title)
    ax.legend(fontsize=8, loc="upper left")
    if over_time:
        for k, axis in enumerate("xyz"):
            a = fig.add_subplot(3, 2, 2 * k + 2)
            for label, t, P, st in curves:
                _line(a, st, t, P[:, k], label=label)
            if reference is not None and ref_t is not None:
                _line(a, STYLE["ref"], ref_t, reference[:, k])
            if goal is not None:
                a.axhline(goal[k], color="tab:red", lw=0.8, ls=":")
            a.set_ylabel(f"{axis} (m)")
            a.grid(alpha=0.3)
        a.set_xlabel("t (s)")
    return save(fig, path)


def cost_curves(path, series, title="Trajectory cost over iterations", first=0):
    """series: [(label, cost history)]; ``first``: the iteration number of the history's first entry
    (0 = the cost of the initial trajectory q_t = q_0, 1 = after the first sweep)."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for label, hist in series:
        if hist is not None and len(hist):
            ax.semilogy(first + np.arange(len(hist)), hist, marker="o", ms=3, label=label)
    ax.set_xlabel("iteration (sweep" + ("; 0 = the initial trajectory q_t = q_0)" if first == 0 else ")"))
    ax.set_ylabel("trajectory cost")
    ax.set_title(title)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return save(fig, path)


def joints(path, curves, which, title):
    """Joint positions against time for the joints ``which`` (indices), one subplot each.
    curves: [(label, t, Q (N, 9), style)]."""
    n = len(which)
    cols = 2 if n <= 4 else 3
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.8 * rows), squeeze=False)
    for k, j in enumerate(which):
        ax = axes[k // cols][k % cols]
        for label, t, Q, st in curves:
            _line(ax, st, t, Q[:, j], label=label)
        ax.set_title(JOINTS[j], fontsize=10)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("m" if j < 2 else "rad")
        ax.grid(alpha=0.3)
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].axis("off")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(title)
    return save(fig, path)


def reference_axes(path, title, ref_t, reference, curves):
    """Reference and tracked coordinates against time (Figs. 28, 31); curves: [(label, t, P, style)]."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for k, axis in enumerate("xyz"):
        ax = axes[k]
        _line(ax, STYLE["ref"], ref_t, reference[:, k], label="reference")
        for label, t, P, st in curves:
            _line(ax, st, t, P[:, k], label=label)
        ax.set_ylabel(f"{axis} (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(title)
    return save(fig, path)


def axis_errors(path, title, curves, xlabel="t (s)", unit="mm"):
    """Per-axis errors against time (Fig. 34); curves: [(label, t, E (N, 3) in ``unit``, style)]."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for label, t, E, st in curves:
        for k in range(3):
            _line(axes[k], st, t, E[:, k], label=label)
    for k, axis in enumerate("xyz"):
        axes[k].set_ylabel(f"{axis} error ({unit})")
        axes[k].grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel(xlabel)
    fig.suptitle(title)
    return save(fig, path)


def joint_errors(path, title, t, E):
    """Joint errors (N, 9) against time: gantry in mm, arm in mrad (E in m / rad)."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for j in range(2):
        axes[0].plot(t, 1e3 * E[:, j], label=JOINTS[j])
    for j in range(2, 9):
        axes[1].plot(t, 1e3 * E[:, j], label=JOINTS[j])
    axes[0].set_ylabel("gantry error (mm)")
    axes[1].set_ylabel("arm error (mrad)")
    axes[1].set_xlabel("t (s)")
    for a in axes:
        a.grid(alpha=0.3)
        a.legend(fontsize=7, ncol=3)
    fig.suptitle(title)
    return save(fig, path)


def plan_views(path, title, curves, obstacles=(), goal=None, start=None, margin=0.05):
    """EE paths from above (x-y) and from the side (x-z) with the obstacles' outlines (solid) and their
    safety margin (dashed); curves: [(label, P, style)], obstacles: agsim_aico.obstacles.Obstacle."""
    from matplotlib.patches import Circle, Rectangle
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    for ax, (i, j), names in ((axes[0], (0, 1), ("x", "y")), (axes[1], (0, 2), ("x", "z"))):
        for label, P, st in curves:
            _line(ax, st, P[:, i], P[:, j], label=label)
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
        if start is not None:
            ax.scatter(start[i], start[j], color="k", marker="o", s=30, label="start", zorder=5)
        ax.set_xlabel(f"{names[0]} (m)")
        ax.set_ylabel(f"{names[1]} (m)")
        ax.set_title(f"{'from above' if j == 1 else 'from the side'} ({names[0]}-{names[1]})", fontsize=10)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(title)
    return save(fig, path)


def xy(path, title, curves, obstacles=None, eps=None, points=(), ax=None):
    """Unicycle xy-trajectories; curves: [(label, X, style)], obstacles rows (cx, cy, radius)."""
    own = ax is None
    if own:
        fig, ax = plt.subplots(figsize=(6.4, 4.6))
    if obstacles is not None:
        for cx, cy, rad in obstacles:
            ax.add_patch(plt.Circle((cx, cy), rad, color="0.4"))
            if eps:
                ax.add_patch(plt.Circle((cx, cy), rad + eps, fill=False, ls=":", color="0.4"))
    for label, X, style in curves:
        _line(ax, style, X[:, 0], X[:, 1], label=label)
    for label, p, marker in points:
        ax.plot(p[0], p[1], marker, ms=8, label=label)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=9)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    if own:
        return save(fig, path)
    return None


def series(path, title, t, curves, ylabel, bounds=None):
    """Signals against time; curves: [(label, y, style)] (y may be shorter than t)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for label, y, style in curves:
        _line(ax, style, t[: len(y)], y, label=label)
    if bounds is not None:
        for b in bounds:
            ax.axhline(b, color="k", ls=":", lw=1)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save(fig, path)


def fields(path, title, runs, eps):
    """Unicycle obstacle fields: runs [(name, problem, result)], one subplot each."""
    fig, axes = plt.subplots(1, len(runs), figsize=(5.0 * len(runs), 4.2), squeeze=False)
    for ax, (name, prob, res) in zip(axes.flat, runs):
        obs = np.column_stack([prob.collision.c, prob.collision.rad])
        xy(None, f"{name}: {res.status}", [("AICO", res.trajectory, "b-")], obs, eps,
           [("start", prob.x0[:2], "go"), ("goal", prob.goal, "r*")], ax=ax)
    fig.suptitle(title)
    return save(fig, path)


# ---------------------------------------------------------------------------------------------- disturbances
def disturbance_errors(cases, path, push_start=None, ok=0.005, dpi=90):
    """Experiment 12 / the disturbance bench: |EE - goal| over time of each column (open loop, feedback
    law, receding horizon), one subplot a case. cases: [(title, {column: agsim_aico.receding.Run}, goal)]
    or [(title, runs, goal, (t, |F|))] with the disturbance's force magnitude (N) drawn on a second axis;
    ``push_start``: a vertical line where the push starts (not for a case whose title starts '(c)')."""
    fig, axes = plt.subplots(1, len(cases), figsize=(6 * len(cases), 4), squeeze=False)
    for ax, case in zip(axes[0], cases):
        title, runs, goal = case[:3]
        for c in COLUMNS:
            if c in runs:
                r = runs[c]
                _line(ax, STYLE[c], r.t, 1e3 * np.linalg.norm(r.ee - goal, axis=1), label=COLUMN_LABELS[c])
        if push_start is not None and not title.startswith("(c)"):   # (c) has no push: the water acts throughout
            ax.axvline(push_start, color="k", lw=0.5)
        ax.axhline(1e3 * ok, color="g", lw=0.5, ls="--")
        ax.set_yscale("log")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("|EE - goal| (mm)")
        ax.set_title(title)
        ax.legend(loc="lower left", fontsize=8)
        if len(case) > 3 and case[3] is not None:
            tf, f = case[3]
            ax2 = ax.twinx()
            ax2.fill_between(tf, 0, f, color="0.5", alpha=0.15, step="post")
            ax2.set_ylabel("disturbance |F| (N, grey)")
            ax2.set_ylim(0, max(1.0, 1.6 * float(np.max(f))))
    return save(fig, path, dpi)


def disturbance_paths(path, title, cases):
    """Experiment 12's EE paths from the side (x-z) and from above (x-y), one column a case, each
    column's path with the goal. cases: [(title, {column: Run}, goal)]."""
    fig, axes = plt.subplots(2, len(cases), figsize=(5.2 * len(cases), 7.4), squeeze=False)
    for k, case in enumerate(cases):
        name, runs, goal = case[:3]
        for row, (i, j) in enumerate(((0, 2), (0, 1))):
            ax = axes[row][k]
            for c in COLUMNS:
                if c in runs:
                    _line(ax, STYLE[c], runs[c].ee[:, i], runs[c].ee[:, j], label=COLUMN_LABELS[c])
            ax.scatter(goal[i], goal[j], color="tab:red", marker="*", s=120, label="goal", zorder=5)
            ax.set_xlabel("x (m)")
            ax.set_ylabel("z (m)" if j == 2 else "y (m)")
            ax.set_title(f"{name}: {'side (x-z)' if j == 2 else 'above (x-y)'}", fontsize=9)
            ax.grid(alpha=0.3)
        axes[0][k].legend(fontsize=7)
    fig.suptitle(title)
    return save(fig, path)
