"""Run the thesis experiments, write the figures (PNG) and a results table (JSON and Markdown)."""
import argparse
import json
import os
import sys
import time

import numpy as np

from agsim_aico import feedback_law, rollout, timing
from agsim_aico import figures as plots
from agsim_aico.experiments import definitions as d

NAMES = ["arm1", "arm2", "arm4", "arm5", "uni7", "uni8", "uni9", "uni10", "uni11", "uni_claims"]


def _row(name, prob, res, final_error, **extra):
    """One results-table row; ``violations`` holds only the constraints exceeded beyond their tolerance."""
    tol = {c.name: c.tol for c in prob.constraints}
    viol = {k: round(float(v), 6) for k, v in res.violations.items() if v > tol.get(k, 0.0) and not k.startswith("raw")}
    return {"experiment": name, "status": res.status, "reason": res.reason, "sweeps": res.sweeps,
            "solve_time_s": round(res.solve_time, 4), "final_error_m": round(float(final_error), 5),
            "cost": round(float(res.cost), 5), "violations": viol, **extra}


class Runner:
    def __init__(self, out):
        self.out, self.rows, self.cache, self.claims = out, [], {}, []
        os.makedirs(out, exist_ok=True)
        self._robot = None

    @property
    def robot(self):
        if self._robot is None:
            from agsim_description import load_model
            self._robot = load_model()
        return self._robot

    def png(self, name):
        return os.path.join(self.out, name + ".png")

    def cached(self, key, fn):
        if key not in self.cache:
            self.cache[key] = fn()
        return self.cache[key]

    # ---- arm ----------------------------------------------------------------------------------
    def _ee(self, X):
        return np.array([self.robot.fk(q) for q in X])

    def arm1(self):
        prob, res = self.cached("arm1", lambda: d.exp1(self.robot))
        goal = d.catalogue.get(1).goal
        P = self._ee(res.trajectory)
        t = np.arange(prob.T + 1) * prob.model.h
        plots.ee_paths(self.png("fig18_arm1_ee_path"), "Fig. 18: end-effector path, target reaching (H = I)",
                       [("AICO", t, P, "b-")], goal=goal, start=P[0])
        plots.cost_curves(self.png("fig19_arm1_cost"), [("AICO, H = I", res.cost_history)],
                          "Fig. 19: trajectory cost over sweeps", first=1)
        law = feedback_law(prob, res)
        Xc, _ = rollout(prob.model, prob.x0, law)
        self.rows.append(_row("arm1 reach H=I", prob, res, np.linalg.norm(P[-1] - goal),
                              closed_loop_error_m=round(float(np.linalg.norm(self.robot.fk(Xc[-1]) - goal)), 5)))

    def arm2(self):
        p1, r1 = self.cached("arm1", lambda: d.exp1(self.robot))
        prob, res = self.cached("arm2", lambda: d.exp2(self.robot))
        goal = d.catalogue.get(2).goal
        P1, P2 = self._ee(r1.trajectory), self._ee(res.trajectory)
        t = np.arange(prob.T + 1) * prob.model.h
        plots.ee_paths(self.png("fig21_arm2_ee_paths"), "Fig. 21: end-effector paths, uniform vs non-uniform H",
                       [("H = I", t, P1, "b-"), ("H = diag(10,5,1,..)", t, P2, "r-")], goal=goal, start=P1[0])
        runs = [("H = I", t, r1.trajectory, None), ("H = diag(10,5,1,..)", t, res.trajectory, None)]
        plots.joints(self.png("fig22_arm2_gantry_joints"), runs, [0, 1], "Fig. 22: XY-gantry joints")
        plots.joints(self.png("fig23_arm2_arm_joints"), runs, list(range(2, 9)), "Fig. 23: arm joints")
        g = [float(np.abs(r.trajectory[-1, :2] - r.trajectory[0, :2]).sum()) for r in (r1, res)]
        self.rows.append(_row("arm2 reach H=diag(10,5,1..)", prob, res, np.linalg.norm(P2[-1] - goal),
                              gantry_travel_m=round(g[1], 4), gantry_travel_H_I_m=round(g[0], 4)))

    def _track(self, shape, figs, title):
        prob, res, ref = d.arm_track(self.robot, shape)
        P = self._ee(res.trajectory)
        t = np.arange(prob.T + 1) * prob.model.h
        plots.ee_paths(self.png(figs[0]), f"{title}: end-effector path", [("AICO", t, P, "b-")], reference=ref,
                       ref_t=t)
        plots.reference_axes(self.png(figs[1]), f"{title}: reference vs tracked", t, ref,
                             [("tracked (AICO)", t, P, "b-")])
        err = np.linalg.norm(P - ref, axis=1)
        # the plan as sent (timing.time_tracking) against the validator's static checks; forward differences
        # on the reference's clock (what aico_node sent before) as the baseline
        from agsim_sim.validate import validate_arrays
        X, h = res.trajectory, prob.model.h
        tt, V, A = timing.time_tracking(self.robot, X, h)
        timed = validate_arrays(self.robot.joint_names, tt, X, V, A, model=self.robot, dynamic=False)
        V0 = np.vstack([np.diff(X, axis=0) / h, np.zeros((1, X.shape[1]))])
        fd = validate_arrays(self.robot.joint_names, t, X, V0, model=self.robot, dynamic=False)
        self.rows.append(_row(f"{shape} tracking", prob, res, err[-1], max_tracking_error_m=round(float(err.max()), 5),
                              rms_tracking_error_m=round(float(np.sqrt(np.mean(err ** 2))), 5),
                              validator_timed=timed.verdict, timed_duration_s=round(float(tt[-1]), 3),
                              clock_lag_s=round(float(np.median(timing.reference_lag(tt, h))), 3),
                              validator_forward_differences=fd.verdict + (f" ({fd.reasons[0].split(' (')[0]})"
                                                                          if fd.reasons else "")))

    def arm4(self):
        self._track("sinusoid", ["fig27_arm4_sinusoid_ee_path", "fig28_arm4_sinusoid_ref_vs_tracked"], "Figs. 27-28")

    def arm5(self):
        self._track("ellipse", ["fig30_arm5_ellipse_ee_path", "fig31_arm5_ellipse_ref_vs_tracked"], "Figs. 30-31")

    # ---- unicycle -----------------------------------------------------------------------------
    def _uni_reach_figs(self, prob, res, figs, title, bound):
        X = res.trajectory
        t = np.arange(prob.T + 1) * prob.model.h
        plots.xy(self.png(figs[0]), f"{title}: xy-trajectory", [("AICO", X, "b-")],
                 points=[("start", prob.x0[:2], "go"), ("goal", prob.goal, "r*")])
        plots.series(self.png(figs[1]), f"{title}: linear velocity v", t, [("v", X[:, 3], "b-")], "v (m/s)")
        w = np.diff(X[:, 2]) / prob.model.h
        plots.series(self.png(figs[2]), f"{title}: angular velocity", t, [("omega", w, "b-")], "omega (rad/s)",
                     bounds=[-bound, bound])

    def _uni_row(self, name, prob, res, **extra):
        X = res.trajectory
        w = np.diff(X[:, 2]) / prob.model.h
        err = np.linalg.norm(X[-1, :2] - prob.goal) if hasattr(prob, "goal") else np.nan
        law = feedback_law(prob, res)
        Xc, _ = rollout(prob.model, prob.x0, law)
        cl = np.linalg.norm(Xc[-1, :2] - prob.goal) if hasattr(prob, "goal") else np.nan
        self.rows.append(_row(name, prob, res, err, max_abs_omega=round(float(np.abs(w).max()), 4),
                              v_range=[round(float(X[:, 3].min()), 4), round(float(X[:, 3].max()), 4)],
                              closed_loop_error_m=round(float(cl), 5), **extra))

    def uni7(self):
        prob, res = self.cached("uni7", d.exp7)
        self._uni_reach_figs(prob, res, ["fig35_uni7_xy", "fig36_uni7_v", "fig37_uni7_omega"],
                             "Figs. 35-37 (T = 91)", 3.14)
        self._uni_row("uni7 reach exact T", prob, res)

    def uni8(self):
        prob, res = self.cached("uni8", d.exp8)
        self._uni_reach_figs(prob, res, ["fig38_uni8_xy", "fig39_uni8_v", "fig40_uni8_omega"],
                             "Figs. 38-40 (T = 110)", 3.14)
        self._uni_row("uni8 reach inexact T", prob, res)

    def uni9(self):
        runs = []
        for f in d.FIELDS:
            prob, res = d.exp9(f)
            runs.append((f, prob, res))
            dmin = float(prob.collision.distances(res.trajectory).min())
            self._uni_row(f"uni9 field {f}", prob, res, min_clearance_minus_eps_m=round(dmin - d.EPS, 4))
        plots.fields(self.png("fig41_uni9_fields"), "Fig. 41: obstacle fields (dotted: safety distance)", runs, d.EPS)
        prob, res = self.cached("fig42", d.fig42)
        obs = np.column_stack([prob.collision.c, prob.collision.rad])
        plots.xy(self.png("fig42_uni9_field_path"), "Fig. 42: xy-trajectory in an obstacle field",
                 [("AICO", res.trajectory, "b-")], obs, d.EPS,
                 [("start", prob.x0[:2], "go"), ("goal", prob.goal, "r*")])
        t = np.arange(prob.T + 1) * prob.model.h
        plots.series(self.png("fig43_uni9_field_omega"), "Fig. 43: angular velocity for Fig. 42", t,
                     [("omega", np.diff(res.trajectory[:, 2]) / prob.model.h, "b-")], "omega (rad/s)", [-3.14, 3.14])
        dmin = float(prob.collision.distances(res.trajectory).min())
        self._uni_row("uni9 Fig. 42 field", prob, res, min_clearance_minus_eps_m=round(dmin - d.EPS, 4))

    def uni10(self):
        _, free = self.cached("uni8", d.exp8)
        for (mu, gamma), fig in [((0.0, -5.0), "fig44_uni10_dist_0_-5"), ((2.5, 2.5), "fig45_uni10_dist_2.5_2.5")]:
            prob, res = d.exp10(mu, gamma)
            plots.xy(self.png(fig), f"xy-trajectories with and without disturbance (mu = {mu}, gamma = {gamma} m/s)",
                     [("no disturbance", free.trajectory, "r--"), ("with disturbance", res.trajectory, "b-")],
                     points=[("start", prob.x0[:2], "go"), ("goal", prob.goal, "r*")])
            self._uni_row(f"uni10 disturbance mu={mu} gamma={gamma}", prob, res)
            self._loop_row(10, f"mu={mu} gamma={gamma}", *d.exp10_loop(mu, gamma), res.trajectory, fig + "_loop",
                           points=[("start", prob.x0[:2], "go"), ("goal", prob.goal, "r*")])

    def _loop_row(self, exp, label, runs, prob, res, known, fig, obstacles=None, points=(), ref=None):
        """Experiments 10-11 closed loop: the plan made without the disturbance on the disturbed unicycle,
        open loop / feedback law / receding horizon (agsim_aico.unicycle_loop), beside the thesis' plan that
        knows it."""
        tracking = ref is not None
        curves = ([("reference", ref, "k:")] if tracking else []) + [
            ("plan that knows the disturbance", known, "r--"), ("open loop", runs["open"].X, "g-"),
            ("feedback law", runs["law"].X, "m-"), ("receding horizon", runs["rh"].X, "b-")]
        plots.xy(self.png(fig), f"experiment {exp} under {label}, planned without it: three columns", curves,
                 obstacles, d.EPS if obstacles is not None else None, points)
        kn = (np.linalg.norm(known[:, :2] - ref, axis=1).max() if tracking
              else np.linalg.norm(known[-1, :2] - prob.goal))
        what = "max_tracking_error_m" if tracking else "final_error_m"
        rh = runs["rh"]
        row = {"experiment": f"uni{exp} closed loop {label}", "status": res.status, "reason": res.reason,
               "sweeps": res.sweeps, "solve_time_s": round(res.solve_time, 4),
               "final_error_m": round(runs["rh"].final_error, 5), "cost": round(float(res.cost), 5), "violations": {},
               "metric": what, "open_loop": round(runs["open"].error, 4), "feedback_law": round(runs["law"].error, 4),
               "receding_horizon": round(rh.error, 4), "plan_knowing_disturbance": round(float(kn), 4),
               "rh_cycles": rh.cycles["cycles"], "rh_solve_median_ms": round(1e3 * rh.cycles["solve_median"], 2),
               "rh_solve_max_ms": round(1e3 * rh.cycles["solve_max"], 2),
               "rh_estimate_mu_gamma": [round(v, 3) for v in rh.estimate]}
        if obstacles is not None:
            row["min_clearance_m"] = {k: round(r.min_clearance, 3) for k, r in runs.items()}
        self.rows.append(row)

    def uni11(self):
        _, ref_res = self.cached("fig42", d.fig42)
        prob, res, ref = d.exp11(ref_res.trajectory)
        h = prob.model.h
        w_ref = np.diff(ref_res.trajectory[:, 2])[: prob.T] / h
        Xd = [prob.x0]
        for t in range(prob.T):
            Xd.append(prob.model.step(Xd[-1], [w_ref[t]]))
        Xd = np.array(Xd)
        obs = np.column_stack([prob.collision.c, prob.collision.rad])
        plots.xy(self.png("fig46_uni11_tracking_disturbance"), "Fig. 46: tracking with mu = 2.0 m/s, gamma = 0",
                 [("reference (Fig. 42)", ref, "r-"), ("disturbed, not accounted", Xd, "g-"),
                  ("tracked (AICO)", res.trajectory, "b-")], obs, d.EPS)
        t = np.arange(prob.T + 1) * h
        plots.series(self.png("fig47_uni11_omega"), "Fig. 47: angular velocity with and without disturbance", t,
                     [("reference", w_ref, "r-"), ("tracked", np.diff(res.trajectory[:, 2]) / h, "b-")],
                     "omega (rad/s)", [-10, 10])
        err = np.linalg.norm(res.trajectory[:, :2] - ref, axis=1)
        errd = np.linalg.norm(Xd[:, :2] - ref, axis=1)
        self._uni_row("uni11 tracking under disturbance", prob, res, max_tracking_error_m=round(float(err.max()), 4),
                      max_error_not_accounted_m=round(float(errd.max()), 4))
        self._loop_row(11, "mu=2.0 gamma=0.0", *d.exp11_loop(ref), res.trajectory, "fig46_uni11_loop",
                       obstacles=obs, ref=ref)

    def _claim(self, exp, fig, claim, measured, verdict):
        self.claims.append({"experiment": exp, "figure": fig, "claim": claim, "measured": measured, "verdict": verdict})

    def uni_claims(self):
        """Experiments 7-11 claim by claim; 7 and 8 under both weightings (thesis text, thesis' public code)."""
        step = d.UNI_START[3] * 0.01  # m travelled per time step
        for exp, fn, fig, claim in ((7, d.exp7_weighted, "Fig. 35", "the robot reaches the goal (exact T = 91)"),
                                    (8, d.exp8_weighted, "Fig. 38", "reaches the goal at T = 110, bending away from "
                                                                    "the straight line")):
            errs = {}
            for w in d.WEIGHTINGS:
                prob, res = self.cached(f"uni{exp}_{w}", lambda: fn(w))
                X = res.trajectory
                errs[w] = float(np.linalg.norm(X[-1, :2] - prob.goal))
                line = prob.goal - prob.x0[:2]
                nrm = np.array([-line[1], line[0]]) / np.linalg.norm(line)
                dev = float(np.max(np.abs((X[:, :2] - prob.x0[:2]) @ nrm)))
                self._uni_row(f"uni{exp} weighting {w}", prob, res, max_deviation_from_line_m=round(dev, 3))
                ok = errs[w] <= step
                self._claim(exp, fig, f"{claim} [{w}: rho_1 {d.WEIGHTINGS[w]['rho_path']:g} for t < T]",
                            f"final error {errs[w]:.3f} m ({res.status}, {res.sweeps} sweeps); path leaves the line "
                            f"by up to {dev:.2f} m", ("met" if ok else "not met") + f": within one step's travel "
                            f"({step:g} m)" + ("" if errs[w] <= 0.1 else "; not within 0.1 m"))
            t, c = errs["thesis text"], errs["public code"]
            self._claim(exp, fig, "which weighting reproduces it", f"public code {c:.3f} m vs thesis text {t:.3f} m",
                        f"public code closer by {t - c:.3f} m ({t / c:.1f}x)" if c < t else
                        f"thesis text closer by {c - t:.3f} m")
        rows = {r["experiment"]: r for r in self.rows}
        f9 = [r for k, r in rows.items() if k.startswith("uni9 field") and "over" not in k] + \
            [r for k, r in rows.items() if k == "uni9 Fig. 42 field"]
        if f9:
            cl = min(r["min_clearance_minus_eps_m"] for r in f9) + d.EPS
            err = max(r["final_error_m"] for r in f9)
            ok = all(r["status"] == "converged" for r in f9) and cl >= d.EPS * (1 - 1e-6)
            self._claim(9, "Figs. 41-42", "all trajectories reach the goal avoiding all obstacles",
                        f"min clearance {cl:.3f} m = {100 * cl / d.EPS:.1f} % of the safety distance {d.EPS:g} m; "
                        f"final error <= {err:.2f} m", "met" if ok else "not met")
        over = rows.get("uni9 field over_constrained")
        if over:
            self._claim(9, "Fig. 41", "an over-constrained field: AICO does not converge (detected, reported)",
                        f"{over['status']}: {over['reason'][:90]}", "met" if over["status"] == "not_converged"
                        else "not met")
        dist = [r for k, r in rows.items() if k.startswith("uni10")]
        if dist:
            err = max(r["final_error_m"] for r in dist)
            self._claim(10, "Figs. 44-45", "the disturbance shifts the path, which re-aims and reaches the goal at T",
                        f"final error <= {err:.3f} m under (0, -5) and (2.5, 2.5) m/s",
                        "met" if err <= step else "not met")
        self._loop_claims(rows, step)
        tr = rows.get("uni11 tracking under disturbance")
        if tr:
            a, b = tr["max_tracking_error_m"], tr["max_error_not_accounted_m"]
            self._claim(11, "Fig. 46", "tracking that accounts for the disturbance stays close to the reference",
                        f"max error {a:.3f} m vs {b:.3f} m not accounted", "met" if a < b else "not met")

    def _loop_claims(self, rows, step):
        for k, r in rows.items():
            if " closed loop " not in k:
                continue
            exp = int(k[3:5])
            nums = (f"{r['metric'].replace('_m', '')}: open loop {r['open_loop']:.3f} m, feedback law "
                    f"{r['feedback_law']:.3f} m, receding horizon {r['receding_horizon']:.3f} m (plan that knows "
                    f"it: {r['plan_knowing_disturbance']:.3f} m; estimate mu, gamma {r['rh_estimate_mu_gamma']})")
            if exp == 10:
                ok = r["receding_horizon"] <= step
                self._claim(10, "beyond the thesis", f"planned WITHOUT the disturbance ({k[len('uni10 closed loop '):]}"
                            "), the receding horizon (model corrected by the estimated flow) still reaches the goal",
                            nums, ("met" if ok else "not met") + f": within one step's travel ({step:g} m)")
            else:
                best = min(r["feedback_law"], r["receding_horizon"])
                self._claim(11, "beyond the thesis", "planned WITHOUT the disturbance, closing the loop (feedback law "
                            "or receding horizon) tracks closer than open loop", nums,
                            "met" if best < r["open_loop"] else "not met")

    def write_table(self):
        with open(os.path.join(self.out, "results.json"), "w") as f:
            json.dump(self.rows, f, indent=1)
        cols = ["experiment", "status", "sweeps", "solve_time_s", "final_error_m", "cost"]
        lines = ["| " + " | ".join(cols + ["constraint violations", "other"]) + " |",
                 "|" + "---|" * (len(cols) + 2)]
        for r in self.rows:
            viol = ", ".join(f"{k} {v:g}" for k, v in r["violations"].items()) or "none"
            other = ", ".join(f"{k} {v}" for k, v in r.items() if k not in cols + ["violations", "reason"])
            lines.append("| " + " | ".join(str(r[c]) for c in cols) + f" | {viol} | {other} |")
        if self.claims:
            with open(os.path.join(self.out, "claims.json"), "w") as f:
                json.dump(self.claims, f, indent=1)
            lines += ["", "## Unicycle, claim by claim", "",
                      "| experiment | figure | thesis claim | measured | verdict |", "|---|---|---|---|---|"]
            lines += [f"| {c['experiment']} | {c['figure']} | {c['claim']} | {c['measured']} | {c['verdict']} |"
                      for c in self.claims]
        with open(os.path.join(self.out, "results.md"), "w") as f:
            f.write("# AICO experiments (thesis Ch. V)\n\n" + "\n".join(lines) + "\n")
        return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description="Reproduce the thesis' AICO experiments (figures + results table).")
    ap.add_argument("--out", default="out/aico", help="output directory (default out/aico)")
    ap.add_argument("--only", default="", help="comma-separated subset of: " + ",".join(NAMES))
    a = ap.parse_args(argv)
    names = [n.strip() for n in a.only.split(",") if n.strip()] or NAMES
    bad = [n for n in names if n not in NAMES]
    if bad:
        ap.error(f"unknown experiment(s) {bad}; choose from {NAMES}")
    r = Runner(a.out)
    t0 = time.perf_counter()
    for i, n in enumerate(names, 1):
        print(f"[{i}/{len(names)}] {n} ...", flush=True)
        t = time.perf_counter()
        getattr(r, n)()
        print(f"[{i}/{len(names)}] {n} done in {time.perf_counter() - t:.1f} s", flush=True)
    print(r.write_table())
    print(f"figures and results.json / results.md in {a.out} ({time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
