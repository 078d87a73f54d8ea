"""The solver's result: trajectory, belief covariances, cost history, status."""
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Result:
    """Outcome of an AICO solve.

    trajectory: belief means b_{0:T} (T+1, n), clamped to the model's bounds; covariances: B_t^-1;
    controls: u_{0:T-1} that explain the trajectory; cost_history / sweep_times: cost after each sweep
    and its time since the start (s); status: 'converged' or 'not_converged' with ``reason``.
    violations: constraint name -> violation of the returned trajectory (raw_* = before clamping).
    messages: the final messages (used by agsim_aico.control for the feedback law).
    """

    trajectory: np.ndarray
    covariances: np.ndarray
    controls: np.ndarray
    cost: float
    cost_parts: dict
    cost_history: list
    sweep_times: list
    sweeps: int
    repeats: int
    status: str
    reason: str
    solve_time: float
    violations: dict = field(default_factory=dict)
    messages: dict = field(default_factory=dict)
    alpha_history: list = field(default_factory=list)
    solver_backend: str = "numpy"  #: "compiled" when agsim_aico._core ran the sweeps (agsim_aico.compiled)

    @property
    def converged(self):
        return self.status == "converged"

    def summary(self):
        return (f"{self.status} ({self.reason}); sweeps {self.sweeps}, cost {self.cost:.6g}, "
                f"solve {1e3 * self.solve_time:.1f} ms")
