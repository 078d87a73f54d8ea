"""Matplotlib (Agg) figures in the style of the thesis' Ch. V."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

JOINTS = ["xgantry_baselink", "ytrackplate_xgantry", "joint_s", "joint_l", "joint_e", "joint_u", "joint_r",
          "joint_b", "joint_t"]


def save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def ee_path_3d(path, title, curves, points=()):
    """curves: [(label, P (N, 3), style)], points: [(label, p (3,), marker)]."""
    fig = plt.figure(figsize=(6.4, 5.2))
    ax = fig.add_subplot(projection="3d")
    for label, P, style in curves:
        ax.plot(P[:, 0], P[:, 1], P[:, 2], style, label=label)
    for label, p, marker in points:
        ax.scatter(*p, marker=marker, s=50, label=label)
    # equal scales on the three axes (a path flat in y must not be blown up to fill the box)
    allp = np.vstack([P for _, P, _ in curves] + [np.atleast_2d(p) for _, p, _ in points])
    c, half = 0.5 * (allp.max(0) + allp.min(0)), 0.5 * max(float(np.max(allp.max(0) - allp.min(0))), 0.05)
    ax.set_xlim(c[0] - half, c[0] + half)
    ax.set_ylim(c[1] - half, c[1] + half)
    ax.set_zlim(c[2] - half, c[2] + half)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(title)
    ax.legend(fontsize=8)
    save(fig, path)


def cost_over_sweeps(path, title, res):
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(np.arange(1, len(res.cost_history) + 1), res.cost_history, "o-")
    ax.set_yscale("log")
    ax.set_xlabel("sweep (iteration)")
    ax.set_ylabel("trajectory cost")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    save(fig, path)


def joints_compare(path, title, t, runs, idx):
    """runs: [(label, X)], idx: joint indices, one subplot each."""
    k = len(idx)
    cols = 2 if k > 2 else k
    rows = int(np.ceil(k / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.6 * rows), squeeze=False)
    for a, j in zip(axes.flat, idx):
        for label, X in runs:
            a.plot(t, X[:, j], label=label)
        a.set_title(JOINTS[j], fontsize=9)
        a.set_xlabel("t (s)", fontsize=8)
        a.set_ylabel("m" if j < 2 else "rad", fontsize=8)
        a.grid(alpha=0.3)
    for a in list(axes.flat)[k:]:
        a.axis("off")
    axes.flat[0].legend(fontsize=8)
    fig.suptitle(title)
    save(fig, path)


def axes_compare(path, title, t, ref, P):
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 6.4), sharex=True)
    for i, (a, n) in enumerate(zip(axes, "xyz")):
        a.plot(t, ref[:, i], "r--", label="reference")
        a.plot(t, P[:, i], "b-", label="tracked (AICO)")
        a.set_ylabel(f"{n} (m)")
        a.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(title)
    save(fig, path)


def xy(path, title, curves, obstacles=None, eps=None, points=(), ax=None):
    own = ax is None
    if own:
        fig, ax = plt.subplots(figsize=(6.4, 4.6))
    if obstacles is not None:
        for cx, cy, rad in obstacles:
            ax.add_patch(plt.Circle((cx, cy), rad, color="0.4"))
            if eps:
                ax.add_patch(plt.Circle((cx, cy), rad + eps, fill=False, ls=":", color="0.4"))
    for label, X, style in curves:
        ax.plot(X[:, 0], X[:, 1], style, label=label)
    for label, p, marker in points:
        ax.plot(p[0], p[1], marker, ms=8, label=label)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=9)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    if own:
        save(fig, path)


def series(path, title, t, curves, ylabel, bounds=None):
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for label, y, style in curves:
        ax.plot(t[: len(y)], y, style, label=label)
    if bounds is not None:
        for b in bounds:
            ax.axhline(b, color="k", ls=":", lw=1)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, path)


def fields(path, title, runs, eps):
    """runs: [(name, problem, result)] one subplot each."""
    fig, axes = plt.subplots(1, len(runs), figsize=(5.0 * len(runs), 4.2), squeeze=False)
    for ax, (name, prob, res) in zip(axes.flat, runs):
        obs = np.column_stack([prob.collision.c, prob.collision.rad])
        xy(None, f"{name}: {res.status}", [("AICO", res.trajectory, "b-")], obs, eps,
           [("start", prob.x0[:2], "go"), ("goal", prob.goal, "r*")], ax=ax)
    fig.suptitle(title)
    save(fig, path)
