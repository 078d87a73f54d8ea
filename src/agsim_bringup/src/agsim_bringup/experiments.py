"""The thesis' arm-gantry experiments (Ch. V, facts sheet 1-6) as data: problem, planners, figures, claims.

References that the thesis does not give (sinusoid, ellipse) are agsim_aico.arm's, starting at the start
configuration's end effector so that t = 0 is on the reference.
"""
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

START = np.array([0.25, -0.25, 3.1415, 0.9494, 0.0, 2.3, 0.0, -1.5, 0.0])
GOAL = np.array([2.73, -2.11, 1.55])
START_EE = np.array([0.9868, -2.1101, 1.5580])   # FK of START (facts sheet)
H_NONUNIFORM = (10.0, 5.0, 1, 1, 1, 1, 1, 1, 1)

# reaching: T steps of h seconds; tracking: T steps of h seconds
REACH_T, REACH_H = 100, 0.1
TRACK_T, TRACK_H = 100, 0.1


@dataclass
class ArmExperiment:
    number: object                  # 1..6, or "3b" (a variant)
    key: str
    title: str
    kind: str                       # "reach" or "track"
    planners: List[str]             # "aico", "rrt"
    figures: str                    # thesis figures it reproduces
    snapshot_figure: str            # the RViz snapshot figure
    snapshot_planner: str           # whose run the snapshots show
    claim: str                      # the thesis' claim
    T: int = REACH_T
    h: float = REACH_H
    H: Optional[tuple] = None       # diag of the control cost (None = I)
    goal: Optional[np.ndarray] = None
    reference: Optional[np.ndarray] = None
    rho_path: float = 1e-3
    rho_final: float = 1e3
    rho_track: float = 1e4
    compare_with: Optional[int] = None   # experiment whose AICO run this one compares against
    extras: dict = field(default_factory=dict)
    obstacles: list = field(default_factory=list)   # agsim_aico.obstacles.Obstacle: sent to every planner

    @property
    def duration(self):
        return self.T * self.h

    def targets(self):
        """(T+1, 3) task-space targets y*_{0:T}."""
        if self.kind == "reach":
            return np.tile(self.goal, (self.T + 1, 1))
        return self.reference

    def precisions(self):
        if self.kind == "reach":
            rho = np.full(self.T + 1, self.rho_path)
            rho[-1] = self.rho_final
            return rho
        return np.full(self.T + 1, self.rho_track)

    def aico_key(self):
        """Identical AICO problems share one plan (experiment 3 reuses 1's, 6 reuses 5's)."""
        return (self.kind, self.T, self.h, self.H, None if self.goal is None else tuple(np.round(self.goal, 6)),
                None if self.reference is None else round(float(np.sum(self.reference)), 6),
                tuple((o.type, o.dimensions, o.position, o.orientation) for o in self.obstacles))


def references():
    """(sine, ellipse, description, source): the references of agsim_aico.arm (one definition for all)."""
    from agsim_aico import arm as aarm
    sine = np.asarray(aarm.sinusoid_reference(START_EE, TRACK_T), float)
    ellipse = np.asarray(aarm.ellipse_reference(START_EE, TRACK_T), float)
    return sine, ellipse, {4: _describe(sine, "sinusoid"), 5: _describe(ellipse, "ellipse")}, "agsim_aico.arm"


def _describe(ref, shape):
    lo, hi = ref.min(axis=0), ref.max(axis=0)
    span = ", ".join(f"{a} {lo[k]:.3f}..{hi[k]:.3f} m" for k, a in enumerate("xyz"))
    return f"{shape} of {len(ref)} points from the start end effector ({span})"


def wave_probe():
    """Experiment 3b's obstacle: a vertical cylinder (a wave probe, 0.8 m tall, 5 cm radius) standing across
    the straight line from the start end effector to the goal, which it blocks for the arm's links."""
    from agsim_aico.obstacles import CYLINDER, Obstacle
    return Obstacle(CYLINDER, (0.8, 0.05), (1.9, -2.05, 1.6), name="wave_probe")


def experiment_order(n):
    """Sort key of experiment labels: 1, 2, 3, '3b', 4, ... (numbers, then a letter suffix)."""
    s = str(n)
    digits = "".join(c for c in s if c.isdigit())
    return (int(digits) if digits else 0, s[len(digits):])


def arm_experiments():
    sine, ellipse, described, source = references()
    return [
        ArmExperiment(1, "reach_uniform", "Target reaching, uniform control cost (H = I)", "reach", ["aico"],
                      "Figs. 17-19", "Fig. 17", "aico",
                      "The arm-gantry reaches the goal (2.73, -2.11, 1.55) m in the given time; the trajectory "
                      "cost falls over the iterations (Figs. 18-19).", goal=GOAL),
        ArmExperiment(2, "reach_nonuniform", "Target reaching, non-uniform control cost H = diag(10, 5, 1, ..., 1)",
                      "reach", ["aico"], "Figs. 20-23", "Fig. 20", "aico",
                      "With the gantry's control cost raised the inferred trajectory moves the gantry less and "
                      "uses the arm's range of motion more (Figs. 21-23).", goal=GOAL, H=H_NONUNIFORM,
                      compare_with=1),
        ArmExperiment(3, "reach_aico_vs_rrt", "Target reaching: AICO vs RRT", "reach", ["aico", "rrt", "rrt_raw"],
                      "Figs. 24-25", "Fig. 24", "rrt",
                      "RRT only finds a feasible path, not an optimal one; AICO infers the optimal trajectory "
                      "(Fig. 25).", goal=GOAL),
        ArmExperiment("3b", "reach_aico_vs_rrt_obstacle", "Target reaching around a wave probe: AICO vs RRT",
                      "reach", ["aico", "rrt", "rrt_raw"], "experiment 3 (Figs. 24-25) with an obstacle",
                      "Fig. 24 with a wave probe", "aico",
                      "RRT only finds a feasible path, not an optimal one; AICO infers the optimal trajectory "
                      "(Fig. 25). Here a wave probe (vertical cylinder) blocks the straight line: both planners "
                      "get the same obstacle (one world, SetObstacles) and must go around it.", goal=GOAL,
                      rho_final=1e5, compare_with=3, obstacles=[wave_probe()],
                      extras={"rho_final_note": "rho_T = 1e5 (agsim_aico.arm.GOAL_WEIGHT, the physical-unit "
                              "default): with the thesis' 1e3 the detour's plan ends off the goal and its retimed "
                              "trajectory breaks a velocity limit (aico_node: velocity_limit_violated)"}),
        ArmExperiment(4, "track_sine", "Sinusoidal reference tracking", "track", ["aico"], "Figs. 26-28", "Fig. 26",
                      "aico", "The inferred trajectory tracks the sinusoidal reference very well (Figs. 27-28).",
                      T=TRACK_T, h=TRACK_H, reference=sine,
                      extras={"reference": described[4], "reference_source": source}),
        ArmExperiment(5, "track_ellipse", "Elliptical reference tracking", "track", ["aico"], "Figs. 29-31",
                      "Fig. 29", "aico",
                      "The inferred trajectory tracks the elliptical reference very well (Figs. 30-31).",
                      T=TRACK_T, h=TRACK_H, reference=ellipse,
                      extras={"reference": described[5], "reference_source": source}),
        ArmExperiment(6, "track_ellipse_aico_vs_rrt", "Elliptical tracking: AICO vs RRT (position-only waypoints)",
                      "track", ["aico", "rrt"], "Figs. 32-34", "Fig. 32", "rrt",
                      "Both track the ellipse, with errors of the same order; AICO is slightly better than RRT "
                      "(MoveIt keeps the start orientation for position-only waypoints) (Figs. 33-34).",
                      T=TRACK_T, h=TRACK_H, reference=ellipse, compare_with=5,
                      extras={"reference": described[5], "reference_source": source}),
    ]


def select(experiments, only=None, quick=False):
    """Experiments to run: ``only`` = list of numbers or keys; ``quick`` = experiment 3 alone."""
    if quick and not only:
        only = ["3"]
    if not only:
        return list(experiments)
    want = {str(o).strip() for o in only}
    chosen = [e for e in experiments if str(e.number) in want or e.key in want]
    unknown = want - {str(e.number) for e in chosen} - {e.key for e in chosen}
    if unknown:
        raise ValueError(f"unknown experiment(s) {sorted(unknown)}; known: "
                         + ", ".join(f"{e.number} ({e.key})" for e in experiments))
    return chosen
