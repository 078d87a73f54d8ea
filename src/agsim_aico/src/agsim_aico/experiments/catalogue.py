"""The one catalogue of the arm-gantry experiments: thesis Ch. V 1-6 (facts sheet), 3b and 12 beyond it.

Each entry holds its start, goal or reference, horizon, weights, obstacles and solver options, and builds
its AICO problem (``ArmExperiment.problem``). ``rosrun agsim_aico experiments`` (definitions, runner), the
demo (agsim_bringup) and the requests the demo sends to aico_node all read it. The start and the goal
are agsim_description's ``thesis_start`` and ``thesis_goal_position`` (robot.yaml); the node's own
production solver options live in agsim_aico.defaults, not here.

References that the thesis does not give (sinusoid, ellipse) are agsim_aico.arm's, starting at the start
configuration's end effector (the facts sheet's FK check value) so that t = 0 is on the reference.
Experiment 12 (issue 15) is experiment 1 under disturbances, run by agsim_aico.receding.compare: (a) 20 N
down on the tool from t = receding.PUSH_START to the end, (b) the same as a 1 s gust, (c) a reach below
the water line (receding.TOW_GOAL) with the water model on and a towing current (receding.towing).
"""
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from agsim_description.config import load_config

_CONFIG = load_config()
START = np.asarray(_CONFIG.named_states["thesis_start"], float)    # facts sheet: all experiments start here
GOAL = np.asarray(_CONFIG.goal_position, float)                     # experiments 1-3: (2.73, -2.11, 1.55) m
START_EE = np.array([0.9868, -2.1101, 1.5580])   # FK of START (facts sheet check value, 1 mm)
H_NONUNIFORM = (10.0, 5.0, 1, 1, 1, 1, 1, 1, 1)

# reaching: T steps of h seconds (10 s; the thesis gives neither, see definitions); tracking likewise
REACH_T, REACH_H = 100, 0.1
TRACK_T, TRACK_H = 100, 0.1
#: solver options of the thesis reproductions (agsim_aico.solver.AICO keywords)
OPTIONS = dict(alpha=0.8, cost_tol=1e-4, x_tol=1e-3)

#: experiment 12's targets (issue 15): final error within 5 mm in (a) and (c), where open loop ends >= 20 mm off
DISTURBANCE_FINAL_OK, DISTURBANCE_OPEN_OFF = 0.005, 0.020
DISTURBANCE_PUSH = (0.0, 0.0, -20.0)   # N, world: down on the tool
DISTURBANCE_GUST = 1.0                 # s, case (b)


@dataclass
class DisturbanceCase:
    """One case of experiment 12: ``force`` (N, None: no push) for ``duration`` s (< 0: to the end) from
    agsim_aico.receding.PUSH_START, to ``goal`` (None: GOAL), ``water``: the towing current's water model."""
    key: str
    title: str
    force: Optional[tuple]
    duration: float = -1.0
    goal: Optional[tuple] = None
    water: bool = False
    target: str = "final"        # "final": within DISTURBANCE_FINAL_OK at the end; "report": numbers only

    def goal_position(self):
        return GOAL.copy() if self.goal is None else np.asarray(self.goal, float)

    def water_params(self):
        """agsim_sim.water.WaterParams of the towing current (receding.towing) or None (water.yaml, off)."""
        if not self.water:
            return None
        from agsim_aico import receding
        return receding.towing()


def disturbance_cases():
    from agsim_aico import receding as rc
    s = rc.PUSH_START
    return [DisturbanceCase("a", f"(a) 20 N down from t = {s:g} s to the end", DISTURBANCE_PUSH),
            DisturbanceCase("b", f"(b) 20 N down, a {DISTURBANCE_GUST:g} s gust (t = {s:g}..{s + DISTURBANCE_GUST:g} "
                            "s)", DISTURBANCE_PUSH, DISTURBANCE_GUST, target="report"),
            DisturbanceCase("c", f"(c) water, towing current {rc.TOW_CURRENT:g} m/s along x, goal z = "
                            f"{rc.TOW_GOAL[2]:g} m", None, goal=tuple(rc.TOW_GOAL), water=True)]


@dataclass
class ArmExperiment:
    number: object                  # 1..6, "3b" (a variant), 12 (beyond the thesis)
    key: str
    title: str
    kind: str                       # "reach", "track" or "disturbance"
    planners: List[str]             # "aico", "rrt", "rrt_raw"; for "disturbance" the columns "open", "law", "rh"
    figures: str                    # thesis figures it reproduces
    snapshot_figure: str            # the RViz snapshot figure
    snapshot_planner: str           # whose run the snapshots show
    claim: str                      # the thesis' claim (or the issue's target)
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
    start: np.ndarray = field(default_factory=lambda: START.copy())
    options: dict = field(default_factory=lambda: dict(OPTIONS))
    cases: list = field(default_factory=list)       # DisturbanceCase (kind "disturbance")

    @property
    def duration(self):
        return self.T * self.h

    def H_matrix(self):
        return None if self.H is None else np.diag(np.asarray(self.H, float))

    def targets(self):
        """(T+1, 3) task-space targets y*_{0:T}."""
        if self.kind == "track":
            return self.reference
        return np.tile(self.goal, (self.T + 1, 1))

    def precisions(self):
        if self.kind == "track":
            return np.full(self.T + 1, self.rho_track)
        rho = np.full(self.T + 1, self.rho_path)
        rho[-1] = self.rho_final
        return rho

    def problem(self, robot, obstacles=True):
        """The experiment's AICO problem (agsim_aico.arm, the thesis' per-step weights) from ``start``."""
        from agsim_aico import arm
        if self.kind == "track":
            return arm.tracking_problem(robot, self.reference, h=self.h, H=self.H_matrix(), rho=self.rho_track,
                                        q0=self.start)
        return arm.reach_problem(robot, self.goal, T=self.T, h=self.h, H=self.H_matrix(), rho_path=self.rho_path,
                                 rho_final=self.rho_final, q0=self.start,
                                 obstacles=self.obstacles if obstacles else ())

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
        ArmExperiment(12, "disturbance_closed_loop", "Experiment 1 under disturbances: open loop, feedback law, "
                      "receding horizon (issue 15)", "disturbance", ["open", "law", "rh"],
                      "beyond the thesis (issue 15)", "final poses", "rh",
                      "Closing the loop removes the steady offset a kinematic plan cannot see: within 5 mm of the "
                      "goal at the end in (a) and (c), where open loop ends >= 20 mm off; (b) max deviation and "
                      "final error per column.", goal=GOAL, cases=disturbance_cases()),
    ]


def get(number):
    """The catalogue's experiment ``number`` (1, '3b', 12, ...)."""
    for e in arm_experiments():
        if str(e.number) == str(number):
            return e
    raise KeyError(f"no experiment {number!r}")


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
