"""A planned joint trajectory, whichever planner made it, plus the in-process AICO fallback."""
import time
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np


@dataclass
class Plan:
    planner: str                     # "aico" or "rrt"
    source: str                      # what produced it (node / service name, or the in-process library)
    joint_names: List[str]
    t: np.ndarray                    # (N,) time_from_start, s
    q: np.ndarray                    # (N, n) positions in joint_names order
    qd: Optional[np.ndarray] = None
    qdd: Optional[np.ndarray] = None
    wall_time: float = float("nan")  # wall time of the planning call, s
    solve_time: float = float("nan")  # the planner's own solve time, s
    cost_history: list = field(default_factory=list)
    cost: float = float("nan")
    converged: Optional[bool] = None
    status: str = ""
    extras: dict = field(default_factory=dict)

    def reordered(self, names):
        """Positions (N, len(names)) in the given joint order."""
        idx = [self.joint_names.index(n) for n in names]
        return self.q[:, idx]

    def velocities_or_differences(self):
        if self.qd is not None and len(self.qd) == len(self.q):
            return self.qd
        return finite_difference_velocities(self.t, self.q)


def finite_difference_velocities(t, q):
    """Velocities at the waypoints: central differences inside, zero at both ends (start and stop at rest)."""
    t = np.asarray(t, float)
    q = np.asarray(q, float)
    v = np.zeros_like(q)
    if len(t) > 2:
        v[1:-1] = (q[2:] - q[:-2]) / (t[2:] - t[:-2])[:, None]
    return v


def aico_library_plan(exp, robot, **options):
    """Solve the experiment's AICO problem in-process with the agsim_aico library (no node needed): the
    catalogue's problem and solver options (agsim_aico.experiments.catalogue), as ``rosrun agsim_aico
    experiments`` solves it."""
    from agsim_aico.solver import AICO
    prob = exp.problem(robot, obstacles=False)
    t0 = time.perf_counter()
    res = AICO(prob, **{**exp.options, **options}).solve()
    wall = time.perf_counter() - t0
    X = np.asarray(res.trajectory)
    t = exp.h * np.arange(len(X))
    # iteration 0: the cost of the initial trajectory (q_t = q_0, the cold start), then one entry per sweep
    c0 = float(prob.cost(np.tile(prob.x0, (prob.T + 1, 1)))[0])
    return Plan("aico", "agsim_aico library (in-process, the catalogue's problem)", list(robot.joint_names), t, X,
                finite_difference_velocities(t, X), None, wall, res.solve_time, [c0] + list(res.cost_history),
                float(res.cost), bool(res.converged), res.summary())
