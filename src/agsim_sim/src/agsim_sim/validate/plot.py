"""Figures of a validation: joints against their limits over time, and the end-effector path in 3D."""
import numpy as np

TANK = ((-0.985, 4.015), (-2.852, -1.250), (0.0, 1.286))  # outer box of the tow tank, world frame (m)


def _mpl():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_joints(rep, path, model):
    """Rows = joints; columns = position, velocity, acceleration, torque with their limits (dashed red),
    the dense re-sampling (blue), waypoints (dots), the simulated motion (orange) and the first offence of
    each violation (red x and a shaded band where the limit is exceeded)."""
    plt = _mpl()
    s = rep.samples
    if not s:
        raise ValueError("nothing to plot: the plan was not checked (unreadable or non-finite)")
    lim = rep.plan["limits"]
    names = model.joint_names
    n = len(names)
    cols = [("position", "q", None), ("velocity", "qd", "velocity"), ("acceleration", "qdd", "acceleration"),
            ("torque", "tau", "effort")]
    fig, axes = plt.subplots(n, 4, figsize=(18, 2.0 * n + 1.2), sharex=True, squeeze=False)
    t = s["t"]
    sim = rep.sim or {}
    for j, jn in enumerate(names):
        unit = "m" if model.joints[j].type == "prismatic" else "rad"
        units = {"position": unit, "velocity": unit + "/s", "acceleration": unit + "/s²",
                 "torque": "N" if unit == "m" else "Nm"}
        for c, (check, key, lkey) in enumerate(cols):
            ax = axes[j, c]
            y = s.get(key)
            if y is None:
                ax.text(0.5, 0.5, "not computed", transform=ax.transAxes, ha="center", va="center", color="grey")
                continue
            y = y[:, j]
            ax.plot(t, y, color="tab:blue", lw=1.0, label="plan (dense)")
            if check == "position":
                lo, hi = lim["lower"][j], lim["upper"][j]
                ax.plot(s["times"], s["P"][:, j], ".", color="tab:blue", ms=3, label="waypoints")
                if "q" in sim:
                    ax.plot(sim["t"] + t[0], sim["q"][:, j], color="tab:orange", lw=0.9, label="simulated")
            else:
                hi = lim[lkey][j]
                lo = -hi
                if check == "torque" and "tau" in sim:
                    ax.plot(sim["t"] + t[0], sim["tau"][:, j], color="tab:orange", lw=0.7, alpha=0.8,
                            label="simulated effort")
            for v in (lo, hi):
                if np.isfinite(v):
                    ax.axhline(v, color="red", ls="--", lw=0.8)
            over = (y > hi) | (y < lo)
            if over.any():
                ax.fill_between(t, 0, 1, where=over, color="red", alpha=0.15, transform=ax.get_xaxis_transform())
            for v in rep.violations:
                if v.check == check and v.joint == jn and v.time is not None and v.value is not None:
                    ax.plot([v.time], [v.value], "x", color="red", ms=9, mew=2)
            # keep the limits in view but do not let a huge violation flatten everything
            finite = [x for x in (lo, hi) if np.isfinite(x)]
            if finite:
                span = max(finite) - min(finite)
                ymin = min(min(finite), np.nanmin(y)) - 0.05 * span
                ymax = max(max(finite), np.nanmax(y)) + 0.05 * span
                if np.isfinite(ymin) and np.isfinite(ymax) and ymax > ymin:
                    ax.set_ylim(max(ymin, min(finite) - 2 * span), min(ymax, max(finite) + 2 * span))
            if j == 0:
                ax.set_title(check)
            if c == 0:
                ax.set_ylabel(f"{jn}\n[{units[check]}]", fontsize=8)
            else:
                ax.set_ylabel(units[check], fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
            if j == 0 and c in (0, 3):
                ax.legend(fontsize=6, loc="best")
    for c in range(4):
        axes[-1, c].set_xlabel("time from start [s]")
    title = f"{rep.verdict}: {rep.plan.get('source', '')}"
    if rep.reasons:
        title += "\n" + "\n".join(r if len(r) < 160 else r[:157] + "..." for r in rep.reasons[:6])
    fig.suptitle(title, fontsize=9, color="green" if rep.passed else "red", ha="left", x=0.01)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.012 * (2 + min(len(rep.reasons), 6))))
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _box_edges(ax, b, **kw):
    (x0, x1), (y0, y1), (z0, z1) = b
    for ys, zs in (((y0, y0), (z0, z0)), ((y1, y1), (z0, z0)), ((y0, y0), (z1, z1)), ((y1, y1), (z1, z1))):
        ax.plot((x0, x1), ys, zs, **kw)
    for xs, zs in (((x0, x0), (z0, z0)), ((x1, x1), (z0, z0)), ((x0, x0), (z1, z1)), ((x1, x1), (z1, z1))):
        ax.plot(xs, (y0, y1), zs, **kw)
    for xs, ys in (((x0, x0), (y0, y0)), ((x1, x1), (y0, y0)), ((x0, x0), (y1, y1)), ((x1, x1), (y1, y1))):
        ax.plot(xs, ys, (z0, z1), **kw)


def plot_ee_path(rep, path):
    """Matplotlib 3D view of the planned and executed end-effector paths, the tank, workspace and obstacles."""
    plt = _mpl()
    s = rep.samples
    if not s:
        raise ValueError("nothing to plot: the plan was not checked (unreadable or non-finite)")
    fig = plt.figure(figsize=(10, 7))
    ax = fig.add_subplot(111, projection="3d")
    ee = s["ee"]
    ax.plot(ee[:, 0], ee[:, 1], ee[:, 2], color="tab:blue", lw=1.5, label="planned")
    sim = rep.sim or {}
    if "ee" in sim:
        e = sim["ee"]
        ax.plot(e[:, 0], e[:, 1], e[:, 2], color="tab:orange", lw=1.2, label="executed (simulation)")
    ax.scatter(*ee[0], color="green", s=30, label="start")
    ax.scatter(*ee[-1], color="black", s=30, label="end")
    _box_edges(ax, TANK, color="tab:cyan", lw=0.8)
    ws = rep.options.get("workspace")
    if ws:
        _box_edges(ax, (ws[0:2], ws[2:4], ws[4:6]), color="purple", lw=0.8, ls="--")
    for ob in rep.options.get("obstacles") or []:
        # agsim_motion.obstacles.Obstacle.to_dict(); drawn as the box that bounds it in the world frame
        from agsim_motion.obstacles import Obstacle
        o = Obstacle.from_dict(ob)
        c, sz = np.asarray(o.position), o.dimensions
        half = np.array(sz) / 2 if o.kind == "box" else (
            np.array([sz[0]] * 3) if o.kind == "sphere" else np.array([sz[1], sz[1], sz[0] / 2]))
        half = np.abs(o.rotation) @ half if o.kind != "sphere" else half
        _box_edges(ax, tuple(zip(c - half, c + half)), color="brown", lw=0.8)
    for v in rep.violations:
        if v.check == "collision" and v.time is not None:
            k = int(np.argmin(np.abs(s["t"] - v.time)))
            ax.scatter(*ee[k], color="red", marker="x", s=60)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    lo = np.minimum(ee.min(axis=0), [TANK[0][0], TANK[1][0], TANK[2][0]])
    hi = np.maximum(ee.max(axis=0), [TANK[0][1], TANK[1][1], TANK[2][1] + 0.5])
    ax.set_box_aspect(tuple(np.maximum(hi - lo, 0.3)))
    ax.set_title(f"{rep.verdict}: end-effector path ({rep.plan.get('source', '')})", fontsize=9,
                 color="green" if rep.passed else "red")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
