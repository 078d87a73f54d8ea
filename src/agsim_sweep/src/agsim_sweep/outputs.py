"""What a person reads: workspace heat maps (from above and from the side), Monte-Carlo histograms and
CDFs with the pass rate and its 95 % Wilson interval, parameter-sweep summaries, and an HTML page
(``index.html`` beside ``table.csv``) that shows them.

:func:`workspace_map_png` renders a small map from rows for another report (agsim_bringup's demo).
"""
import html
import math
import os

import numpy as np

TANK_LO, TANK_HI = np.array([-0.985, -2.852, 0.0]), np.array([4.015, -1.250, 1.286])  # agsim_aico.arm
WATER_Z = 1.15          # bottom of the in-water band the maps cover (about 0.14 m below the rim)


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def wilson(k, n, z=1.959964):
    """Wilson score interval (lo, hi) of a proportion k/n at 95 % (z = 1.96)."""
    if n <= 0:
        return float("nan"), float("nan")
    p = k / n
    den = 1.0 + z * z / n
    c = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (0.0 if k == 0 else max(0.0, c - half)), (1.0 if k == n else min(1.0, c + half))


def _f(r, k):
    try:
        v = float(r.get(k, "nan"))
    except (TypeError, ValueError):
        return float("nan")
    return v


def _b(r, k):
    v = r.get(k)
    return v is True or str(v).lower() == "true"


def _edges(v, max_bins=14):
    u = np.unique(np.round(v, 6))
    if 1 < len(u) <= 40:
        mid = (u[1:] + u[:-1]) / 2
        return np.concatenate([[u[0] - (mid[0] - u[0])], mid, [u[-1] + (u[-1] - mid[-1])]])
    if len(u) == 1:
        return np.array([u[0] - 0.05, u[0] + 0.05])
    return np.linspace(u[0], u[-1], min(max_bins, len(u)) + 1)


def _binned(a, b, val, ea, eb, how):
    """Aggregate val over (a, b) bins: 'mean' or 'max' (nan where a bin is empty)."""
    ia = np.clip(np.searchsorted(ea, a, side="right") - 1, 0, len(ea) - 2)
    ib = np.clip(np.searchsorted(eb, b, side="right") - 1, 0, len(eb) - 2)
    out = np.full((len(eb) - 1, len(ea) - 1), np.nan)
    for i in range(len(ea) - 1):
        for j in range(len(eb) - 1):
            m = (ia == i) & (ib == j) & np.isfinite(val)
            if m.any():
                out[j, i] = np.mean(val[m]) if how == "mean" else np.max(val[m])
    return out


def _tank(ax, view):
    plt = _plt()
    if view == "top":
        ax.add_patch(plt.Rectangle(TANK_LO[:2], *(TANK_HI - TANK_LO)[:2], fill=False, ec="k", lw=1.2, ls="--"))
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    else:
        ax.add_patch(plt.Rectangle((TANK_LO[0], TANK_LO[2]), TANK_HI[0] - TANK_LO[0], TANK_HI[2] - TANK_LO[2],
                                   fill=False, ec="k", lw=1.2, ls="--"))
        ax.axhline(TANK_HI[2], color="tab:blue", lw=1, label="tank rim")
        ax.axhline(WATER_Z, color="tab:cyan", lw=1, ls=":", label=f"in-water band to z {WATER_Z} m")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")


def workspace_map_png(rows, path, title="workspace map", tolerance=None, small=False):
    """Heat maps of reach error, tracking error and success over the tank, from above (x-y, over z)
    and from the side (x-z, over y). Rows: dicts with goal_x/y/z, reach_error, track_error, success."""
    plt = _plt()
    rows = [r for r in rows if r.get("status", "ok") == "ok"]
    if not rows:
        return None
    P = np.array([[_f(r, "goal_x"), _f(r, "goal_y"), _f(r, "goal_z")] for r in rows])
    reach = np.array([_f(r, "reach_error") if np.isfinite(_f(r, "reach_error")) else _f(r, "plan_error")
                      for r in rows]) * 1000
    track = np.array([_f(r, "track_error") for r in rows]) * 1000
    ok = np.array([1.0 if _b(r, "success") else 0.0 for r in rows])
    ex, ey, ez = (_edges(P[:, k]) for k in range(3))
    panels = [("reach error (mm), mean", reach, "mean", "viridis"),
              ("tracking error (mm), max", track, "max", "magma"),
              ("success fraction", ok, "mean", "RdYlGn")]
    if small:
        panels = [panels[0], panels[2]]
    fig, axes = plt.subplots(2, len(panels), figsize=(4.6 * len(panels), 7.2) if not small else (8, 6),
                             squeeze=False)
    for c, (label, v, how, cmap) in enumerate(panels):
        for r_, (view, a, b, ea, eb) in enumerate((("top", P[:, 0], P[:, 1], ex, ey),
                                                   ("side", P[:, 0], P[:, 2], ex, ez))):
            ax = axes[r_, c]
            img = _binned(a, b, v, ea, eb, how)
            kw = {"vmin": 0.0, "vmax": 1.0} if "success" in label else {}
            finite = img[np.isfinite(img)]
            if "success" not in label and finite.size and not kw:
                kw = {"vmin": 0.0, "vmax": max(float(np.nanpercentile(finite, 95)), 1e-3)}
            m = ax.pcolormesh(ea, eb, np.ma.masked_invalid(img), cmap=cmap, shading="flat", **kw)
            fig.colorbar(m, ax=ax, shrink=0.85)
            _tank(ax, view)
            lo_b = min(eb[0], TANK_LO[1] - 0.1) if view == "top" else min(eb[0], WATER_Z - 0.05)
            hi_b = max(eb[-1], TANK_HI[1] + 0.1) if view == "top" else max(eb[-1], TANK_HI[2] + 0.1)
            ax.set_xlim(min(ea[0], TANK_LO[0] - 0.1), max(ea[-1], TANK_HI[0] + 0.1))
            ax.set_ylim(lo_b, hi_b)
            ax.set_title(f"{label}\n{'from above (over z)' if view == 'top' else 'from the side (over y)'}",
                         fontsize=9)
            if view == "side" and c == 0:
                ax.legend(fontsize=7, loc="upper right")
    n_ok = int(ok.sum())
    lo, hi = wilson(n_ok, len(ok))
    tol = f", success = plan valid and executed EE within {tolerance * 1000:g} mm" if tolerance else ""
    fig.suptitle(f"{title}: {n_ok}/{len(ok)} goals succeed ({100 * n_ok / len(ok):.0f} %, 95 % CI "
                 f"{100 * lo:.0f}-{100 * hi:.0f} %){tol}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90 if small else 100)
    plt.close(fig)
    return path


def monte_carlo_png(rows, path, tolerance, title="Monte-Carlo"):
    """Histograms and CDFs of final / tracking / schedule error, pass rate with its Wilson interval."""
    plt = _plt()
    done = [r for r in rows if r.get("status", "ok") == "ok"]
    n, k = len(rows), sum(1 for r in rows if _b(r, "passed"))
    lo, hi = wilson(k, n)
    metrics = [("final_error", "final EE error (mm)", tolerance["final"]),
               ("track_error", "EE tracking error, max (mm)", tolerance["path"]),
               ("schedule_error", "EE vs the plan at its own times, max (mm)", None)]
    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    for c, (key, label, tol) in enumerate(metrics):
        v = np.array([_f(r, key) for r in done]) * 1000
        v = v[np.isfinite(v)]
        ax, cx = axes[0, c], axes[1, c]
        if v.size:
            ax.hist(v, bins=min(40, max(5, v.size // 4)), color="tab:blue", alpha=0.8)
            s = np.sort(v)
            cx.step(s, np.arange(1, s.size + 1) / s.size, where="post")
        for a in (ax, cx):
            if tol:
                a.axvline(tol * 1000, color="r", ls="--", label=f"tolerance {tol * 1000:g} mm")
            a.set_xlabel(label)
        ax.set_ylabel("runs")
        cx.set_ylabel("fraction of runs (CDF)")
        cx.set_ylim(0, 1.02)
        if tol:
            ax.legend(fontsize=8)
    fig.suptitle(f"{title}: pass rate {k}/{n} = {100 * k / max(n, 1):.1f} % (95 % Wilson interval "
                 f"{100 * lo:.1f}-{100 * hi:.1f} %); {n - len(done)} runs failed to run", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def monte_carlo_factors_png(rows, path, tolerance):
    """Final error against each perturbation (which factor breaks the plan)."""
    plt = _plt()
    done = [r for r in rows if r.get("status", "ok") == "ok"]
    keys = [("gain_min", "smallest gain factor"), ("payload_kg", "payload (kg)"),
            ("friction_max", "largest joint friction (N m or N)"), ("offset_max", "start offset, max (rad or m)"),
            ("delay_s", "start delay (s)")]
    fig, axes = plt.subplots(1, len(keys), figsize=(3.2 * len(keys), 3.2), sharey=True)
    y = np.array([_f(r, "final_error") for r in done]) * 1000
    col = ["tab:green" if _b(r, "passed") else "tab:red" for r in done]
    for ax, (k, label) in zip(axes, keys):
        ax.scatter([_f(r, k) for r in done], y, c=col, s=10)
        ax.axhline(tolerance["final"] * 1000, color="r", ls="--", lw=0.8)
        ax.set_xlabel(label, fontsize=8)
    axes[0].set_ylabel("final EE error (mm)")
    fig.suptitle("final error against each perturbation (green: pass, red: fail)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def parameter_sweep_png(rows, path, title="parameter sweep"):
    """Per AICO parameter combination: reach error (median, 90th percentile) and mean gantry travel."""
    plt = _plt()
    done = [r for r in rows if r.get("status", "ok") == "ok"]
    combos = {}
    for r in done:
        label = f"H={r['H']} rho={float(r['rho_final']):g}\nT={r['T']} h={float(r['h']):g}"
        combos.setdefault(label, []).append(r)
    labels = sorted(combos)
    if not labels:
        return None
    err = [np.array([_f(r, "reach_error") if np.isfinite(_f(r, "reach_error")) else _f(r, "plan_error")
                     for r in combos[k]]) * 1000 for k in labels]
    travel = [np.mean([_f(r, "gantry_travel") for r in combos[k]]) for k in labels]
    fig, (a, b) = plt.subplots(1, 2, figsize=(max(8, 1.4 * len(labels)), 4.5))
    a.boxplot(err, labels=labels)
    a.set_ylabel("reach error (mm)")
    a.set_yscale("log")
    b.bar(range(len(labels)), travel, tick_label=labels, color="tab:orange")
    b.set_ylabel("mean gantry travel |dx| + |dy| (m)")
    for ax in (a, b):
        ax.tick_params(axis="x", labelsize=7)
    fig.suptitle(f"{title}: {len(done)} plans over {len(labels)} parameter combinations", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _table(rows, cols, limit=60):
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(r.get(c, '')))[:120]}</td>" for c in cols) + "</tr>"
                   for r in rows[:limit])
    more = f"<p>... {len(rows) - limit} more in the table.</p>" if len(rows) > limit else ""
    return f"<table><tr>{head}</tr>{body}</table>{more}"


def render(spec, rows, out_dir, html_page=True):
    """Plots for the spec's kind and ``index.html``; returns {'plots': [...], 'html': path}."""
    d = spec.data
    plots = []
    if spec.kind == "workspace_map":
        p = workspace_map_png(rows, os.path.join(out_dir, "workspace_map.png"), spec.name, d["tolerance"])
        plots += [p] if p else []
    elif spec.kind == "monte_carlo":
        plots.append(monte_carlo_png(rows, os.path.join(out_dir, "monte_carlo.png"), d["tolerance"], spec.name))
        plots.append(monte_carlo_factors_png(rows, os.path.join(out_dir, "monte_carlo_factors.png"), d["tolerance"]))
    else:
        p = parameter_sweep_png(rows, os.path.join(out_dir, "parameter_sweep.png"), spec.name)
        plots += [p] if p else []
    page = write_html(spec, rows, out_dir, plots) if html_page else None
    return {"plots": plots, "html": page}


def write_html(spec, rows, out_dir, plots):
    import yaml
    n = len(rows)
    ok = sum(1 for r in rows if r.get("status") == "ok")
    passed = sum(1 for r in rows if _b(r, "passed"))
    lo, hi = wilson(passed, n)
    bad = [r for r in rows if r.get("status") != "ok" or not _b(r, "passed")]
    cols = ["index", "job_id", "status", "message"]
    imgs = "".join(f'<figure><img src="{html.escape(os.path.basename(p))}" '
                   f'alt="{html.escape(os.path.basename(p))}"></figure>' for p in plots)
    e = html.escape
    study = spec.data.get("study")
    executed = " and executed in the ROS-free simulator" if spec.data.get("dynamic") else ""
    if study is None:
        question = ""
    elif study:
        question = "<p><b>A parameter study</b>, not what aico_node answers: " + e("; ".join(study)) + ".</p>"
    else:
        question = ("<p>Each cell is what <code>/aico_node/plan_reach</code> answers (the node's defaults), judged "
                    f"by the validator from the actual start{executed}.</p>")
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{e(spec.name)}: agsim sweep</title>
<style>body{{font-family:sans-serif;margin:1.5em;max-width:1400px}}img{{max-width:100%}}
table{{border-collapse:collapse;font-size:12px}}td,th{{border:1px solid #bbb;padding:2px 6px}}
pre{{background:#f4f4f4;padding:.6em;font-size:12px}}</style></head><body>
<h1>{e(spec.name)} <small>({e(spec.kind)})</small></h1>
{question}
<p>{n} jobs in <a href="table.csv">table.csv</a>: {ok} ran, {n - ok} failed to run (error or KilledWorker);
{passed} passed = {100 * passed / max(n, 1):.1f} % (95 % Wilson interval {100 * lo:.1f}-{100 * hi:.1f} %).</p>
{imgs}
<h2>Jobs that did not pass ({len(bad)})</h2>{_table(bad, cols)}
<h2>Spec</h2><pre>{e(yaml.safe_dump(spec.data, sort_keys=False))}</pre>
<p id="rendered"></p>
<script>document.getElementById("rendered").textContent = "page rendered " + new Date().toISOString();</script>
</body></html>
"""
    path = os.path.join(out_dir, "index.html")
    with open(path, "w", encoding="utf-8") as f:
        f.write(page)
    return path


def small_workspace_map(path, n=(4, 2, 3), z=(WATER_Z, 1.6), x=(0.6, 3.4), y=(-2.5, -1.6), T=100, h=0.1,
                        serial=True, out_dir=None, progress=False):
    """Run a small workspace map (default 24 goals over the tank, z down to 1.15 m) and draw it to
    ``path``: for a report (agsim_bringup's demo). Returns the SweepResult."""
    from agsim_sweep import engine, spec as S
    out_dir = out_dir or os.path.join(os.path.dirname(os.path.abspath(path)), "sweep_small_map")
    sp = S.check({"kind": "workspace_map", "name": "small workspace map",
                  "goals": {"grid": {"x": [x[0], x[1], n[0]], "y": [y[0], y[1], n[1]], "z": [z[0], z[1], n[2]]}},
                  "aico": {"T": T, "h": h}, "output": {"dir": out_dir, "html": False, "plots": False}})
    res = engine.run_sweep(sp, serial=serial, progress=progress, render=False, log=lambda s: None)
    workspace_map_png(res.rows, path, sp.name, sp.data["tolerance"], small=True)
    return res
