"""Path and goal tolerances of the trajectory controller, shared with the plan validator.

As ros_controllers' ``tolerances.h``:
- ``from_config`` reads ``constraints``: per joint ``trajectory`` (path position) and ``goal``
  (goal position), ``stopped_velocity_tolerance`` (goal velocity, default 0.01), ``goal_time``
  (default 0); a tolerance of 0 is not enforced;
- ``updated`` applies an action goal (control_msgs/JointTolerance per joint: > 0 replaces the
  default, < 0 removes it, 0 keeps it; goal_time_tolerance: > 0 replaces, < 0 means 0, 0 keeps);
- ``violated`` is checkStateTolerancePerJoint for every joint at once.
agsim refuses tolerances naming an unknown joint and non-finite values (the peer ignores them).
"""
import math
from dataclasses import dataclass

import numpy as np

from agsim_motion.trajectory import INVALID_GOAL, INVALID_JOINTS, TrajectoryError

DEFAULT_STOPPED_VELOCITY_TOLERANCE = 0.01


@dataclass
class JointToleranceSpec:
    """As control_msgs/JointTolerance."""
    name: str
    position: float = 0.0
    velocity: float = 0.0
    acceleration: float = 0.0


def _update(msg_value, current):
    """updateStateTolerances: > 0 replaces, < 0 removes (0 = not enforced), 0 keeps."""
    if msg_value > 0.0:
        return msg_value
    if msg_value < 0.0:
        return 0.0
    return current


def violated(error, tolerance):
    """(n,) bool: joints whose |error| exceeds an enforced (> 0) tolerance; arrays (3, n): p, v, a rows."""
    return ((tolerance > 0.0) & (np.abs(error) > tolerance)).any(axis=0)


class SegmentTolerances:
    """``path`` and ``goal``: (3, n) arrays (position, velocity, acceleration rows); ``goal_time`` in s."""

    def __init__(self, joint_names, path, goal, goal_time=0.0):
        self.joint_names = list(joint_names)
        self.path = np.asarray(path, dtype=float)
        self.goal = np.asarray(goal, dtype=float)
        self.goal_time = float(goal_time)

    @classmethod
    def zero(cls, joint_names):
        """Nothing enforced (a stop's goal: it succeeds at once)."""
        n = len(joint_names)
        return cls(joint_names, np.zeros((3, n)), np.zeros((3, n)), 0.0)

    @classmethod
    def from_config(cls, constraints, joint_names):
        """getSegmentTolerances of a ``constraints`` dict (controllers.yaml)."""
        c = constraints or {}
        n = len(joint_names)
        path, goal = np.zeros((3, n)), np.zeros((3, n))
        for i, j in enumerate(joint_names):
            jc = c.get(j) or {}
            path[0, i] = float(jc.get("trajectory", 0.0))
            goal[0, i] = float(jc.get("goal", 0.0))
        goal[1, :] = float(c.get("stopped_velocity_tolerance", DEFAULT_STOPPED_VELOCITY_TOLERANCE))
        return cls(joint_names, path, goal, float(c.get("goal_time", 0.0)))

    def copy(self):
        return SegmentTolerances(self.joint_names, self.path.copy(), self.goal.copy(), self.goal_time)

    def updated(self, path_tolerance=(), goal_tolerance=(), goal_time_tolerance=0.0):
        """updateSegmentTolerances: a copy with an action goal's tolerances applied (or TrajectoryError)."""
        t = self.copy()
        for field_name, specs, arr in (("path_tolerance", path_tolerance, t.path),
                                       ("goal_tolerance", goal_tolerance, t.goal)):
            for k, spec in enumerate(specs):
                if spec.name not in self.joint_names:
                    raise TrajectoryError(INVALID_JOINTS, f"{field_name}[{k}].name: unknown joint '{spec.name}'")
                i = self.joint_names.index(spec.name)
                for row, attr in enumerate(("position", "velocity", "acceleration")):
                    v = float(getattr(spec, attr))
                    if not math.isfinite(v):
                        raise TrajectoryError(INVALID_GOAL, f"{field_name}[{k}].{attr} ({spec.name}) is {v!r}: "
                                                            "must be finite")
                    arr[row, i] = _update(v, arr[row, i])
        gtt = float(goal_time_tolerance)
        if not math.isfinite(gtt):
            raise TrajectoryError(INVALID_GOAL, f"goal_time_tolerance is {gtt!r}: must be finite")
        t.goal_time = _update(gtt, t.goal_time)
        return t

    def bounds(self, which):
        """(position, velocity or None) comparison bounds of ``which`` ("path" or "goal"): inf where not
        enforced, None when no velocity is (cached per object; do not modify)."""
        cache = self.__dict__.setdefault("_cache", {})
        if which not in cache:
            tol = self.path if which == "path" else self.goal
            pos = np.where(tol[0] > 0.0, tol[0], np.inf)
            vel = np.where(tol[1] > 0.0, tol[1], np.inf)
            cache[which] = (pos, None if np.isinf(vel).all() else vel)
        return cache[which]

    def _check(self, which, e, ed):
        """(n,) bool violations of position / velocity errors (the controller's acceleration error is 0,
        as the peer's, so an acceleration tolerance never fails)."""
        pos, vel = self.bounds(which)
        bad = np.abs(e) > pos
        if vel is not None:
            bad |= np.abs(ed) > vel
        return bad

    def path_violated(self, e, ed):
        return self._check("path", e, ed)

    def goal_violated(self, e, ed):
        return self._check("goal", e, ed)

    def describe(self, which, i, e, ed):
        """'joint position error x (tolerance y), velocity error z (tolerance w)' for joint i."""
        tol = self.path if which == "path" else self.goal
        return (f"{self.joint_names[i]} position error {e[i]:.4g} (tolerance {tol[0, i]:.4g}), "
                f"velocity error {ed[i]:.4g} (tolerance {tol[1, i]:.4g})")
