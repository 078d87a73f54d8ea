"""Effort joint trajectory controller, ROS-free, with effort_controllers/JointTrajectoryController semantics.

Per update (one physics step, like gazebo_ros_control's 1 kHz loop): sample the active trajectory
(``trajectory.py``), effort = velocity_ff * desired_velocity + PID(position error, velocity error)
(``pid.py``), then check the active goal's tolerances (ros_controllers ``tolerances.h``):
- while the goal's segments run: path (``trajectory``) tolerances; a violation aborts with
  PATH_TOLERANCE_VIOLATED and, unlike the reference, holds the current position when
  ``stop_on_path_violation`` (agsim default true);
- after the last point: goal tolerances (position per joint, velocity = stopped_velocity_tolerance);
  success once met, GOAL_TOLERANCE_VIOLATED once ``goal_time`` has passed (0 = wait forever).
A tolerance of 0 is not enforced. Action goals override per joint (JointTolerance: > 0 replaces,
< 0 removes, 0 keeps the default) and goal_time_tolerance (> 0 replaces, < 0 removes).
"""
import math
from dataclasses import dataclass, field
from typing import Callable, List, Optional

import numpy as np

from agsim_sim import trajectory as tj
from agsim_sim.pid import PID
from agsim_sim.trajectory import TrajectoryError


@dataclass
class JointToleranceSpec:
    """As control_msgs/JointTolerance."""
    name: str
    position: float = 0.0
    velocity: float = 0.0
    acceleration: float = 0.0


@dataclass
class Goal:
    """An action goal's tolerances and a completion callback ``on_done(goal, code, message)``."""
    path_tolerance: List[JointToleranceSpec] = field(default_factory=list)
    goal_tolerance: List[JointToleranceSpec] = field(default_factory=list)
    goal_time_tolerance: float = 0.0
    on_done: Optional[Callable] = None
    # filled in by the controller
    code: Optional[int] = None
    message: str = ""
    preempted: bool = False
    contact_count: int = 0


def _enforced(tol):
    """Tolerance array for comparisons: 0 (not enforced) becomes +inf."""
    return np.where(tol > 0.0, tol, np.inf)


class _Tolerances:
    __slots__ = ("path_pos", "path_vel", "goal_pos", "goal_vel", "goal_time", "_eff")

    def __init__(self, path_pos, path_vel, goal_pos, goal_vel, goal_time):
        self.path_pos, self.path_vel = path_pos, path_vel
        self.goal_pos, self.goal_vel, self.goal_time = goal_pos, goal_vel, goal_time
        self._eff = None

    def effective(self):
        """(path_pos, path_vel or None, goal_pos, goal_vel or None) with inf where not enforced."""
        if self._eff is None:
            pv = _enforced(self.path_vel)
            gv = _enforced(self.goal_vel)
            self._eff = (_enforced(self.path_pos), None if np.isinf(pv).all() else pv,
                         _enforced(self.goal_pos), None if np.isinf(gv).all() else gv)
        return self._eff

    def copy(self):
        return _Tolerances(self.path_pos.copy(), self.path_vel.copy(), self.goal_pos.copy(),
                           self.goal_vel.copy(), self.goal_time)


def _override(value, default):
    """JointTolerance semantics: > 0 replaces the default, < 0 removes it (0 = not enforced), 0 keeps it."""
    if value > 0.0:
        return value
    if value < 0.0:
        return 0.0
    return default


class JointTrajectoryController:
    """The JTC over ``joint_names`` (controller order), configured like controllers.yaml."""

    def __init__(self, joint_names, config, limits=None, stop_on_path_violation=None):
        """``config``: the controller namespace dict (gains, velocity_ff, constraints, ...)."""
        self.joint_names = list(joint_names)
        n = self.n = len(self.joint_names)
        gains = config.get("gains", {})
        for j in self.joint_names:
            if j not in gains:
                raise ValueError(f"controller config: no gains for joint '{j}'")
        self.pid = PID.from_gains(self.joint_names, gains)
        vff = config.get("velocity_ff", {}) or {}
        self.velocity_ff = np.array([float(vff.get(j, 0.0)) for j in self.joint_names])
        self._use_vff = bool(np.any(self.velocity_ff != 0.0))
        c = config.get("constraints", {}) or {}
        stopped = float(c.get("stopped_velocity_tolerance", 0.01))
        self.default_tol = _Tolerances(
            np.array([float(c.get(j, {}).get("trajectory", 0.0)) for j in self.joint_names]), np.zeros(n),
            np.array([float(c.get(j, {}).get("goal", 0.0)) for j in self.joint_names]), np.full(n, stopped),
            float(c.get("goal_time", 0.0)))
        if stop_on_path_violation is None:
            stop_on_path_violation = bool(config.get("stop_on_path_violation", True))
        self.stop_on_path_violation = stop_on_path_violation
        self.limits = limits
        self.traj = None
        self.goal = None
        self.tol = self.default_tol
        self.goal_start = self.goal_end = 0.0
        self.q_des = np.zeros(n)
        self.qd_des = np.zeros(n)
        self.qdd_des = np.zeros(n)
        self.error = np.zeros(n)
        self.error_dot = np.zeros(n)
        self.last_time = None
        self.last_warning = ""

    # ------------------------------------------------------------------ commands
    def start(self, now, q):
        """Hold the current position (controller start, reset)."""
        self.traj = tj.Trajectory.hold(now, q)
        self.pid.reset()
        self.last_time = None
        self.q_des = np.asarray(q, dtype=float).copy()
        self.qd_des = np.zeros(self.n)

    def hold(self, now, q):
        """Stop and hold ``q`` (empty trajectory, path violation)."""
        self.traj = tj.Trajectory.hold(now, q)

    def _finish(self, code, message):
        g, self.goal = self.goal, None
        if g is not None:
            g.code, g.message = code, message
            if g.on_done is not None:
                g.on_done(g, code, message)

    def preempt(self, message="preempted by a new trajectory"):
        """End the active goal as preempted (a new goal or command arrived)."""
        if self.goal is not None:
            self.goal.preempted = True
            self._finish(tj.SUCCESSFUL, message)

    def cancel(self, goal, now, q):
        """Cancel ``goal`` if active: stop and hold the current position (as the reference)."""
        if goal is not None and goal is self.goal:
            self.goal.preempted = True
            self._finish(tj.SUCCESSFUL, "canceled")
            self.hold(now, q)

    def _goal_tolerances(self, goal):
        tol = self.default_tol.copy()
        for field_name, spec_list in (("path_tolerance", goal.path_tolerance), ("goal_tolerance", goal.goal_tolerance)):
            for k, spec in enumerate(spec_list):
                if spec.name not in self.joint_names:
                    raise TrajectoryError(tj.INVALID_JOINTS, f"{field_name}[{k}].name: unknown joint '{spec.name}'")
                for attr in ("position", "velocity", "acceleration"):
                    v = getattr(spec, attr)
                    if not math.isfinite(v):
                        raise TrajectoryError(tj.INVALID_GOAL, f"{field_name}[{k}].{attr} ({spec.name}) is {v!r}: "
                                                               "must be finite")
                i = self.joint_names.index(spec.name)
                if field_name == "path_tolerance":
                    tol.path_pos[i] = _override(spec.position, tol.path_pos[i])
                    tol.path_vel[i] = _override(spec.velocity, tol.path_vel[i])
                else:
                    tol.goal_pos[i] = _override(spec.position, tol.goal_pos[i])
                    tol.goal_vel[i] = _override(spec.velocity, tol.goal_vel[i])
        gtt = goal.goal_time_tolerance
        if not math.isfinite(gtt):
            raise TrajectoryError(tj.INVALID_GOAL, f"goal_time_tolerance is {gtt!r}: must be finite")
        tol.goal_time = _override(gtt, tol.goal_time)
        return tol

    def command(self, traj, now, q, goal=None):
        """Accept a JointTrajectory (topic command if ``goal`` is None, else an action goal).

        Returns the number of points dropped as past. Raises TrajectoryError (nothing changes, the
        robot keeps its current trajectory/hold) when the trajectory or the goal is invalid.
        An empty trajectory stops and holds the current position. A valid new command or goal
        preempts the active goal.
        """
        if self.traj is None:
            self.start(now, q)
        _, pts = tj.validate(traj, self.joint_names, self.limits)
        tol = self._goal_tolerances(goal) if goal is not None else None
        if not pts:
            self.preempt("preempted by an empty trajectory (stop)")
            self.hold(now, q)
            if goal is not None:
                goal.code, goal.message = tj.SUCCESSFUL, "empty trajectory: stopped and holding"
                if goal.on_done is not None:
                    goal.on_done(goal, goal.code, goal.message)
            return 0
        new, bridge_time, end, dropped = tj.build(self.traj, now, pts, traj.stamp, tag=goal)
        self.preempt()
        self.traj = new
        if goal is not None:
            self.goal = goal
            self.tol = tol
            self.goal_start, self.goal_end = bridge_time, end
        self.last_warning = (f"dropped {dropped} trajectory point(s) that occur before the current time"
                             if dropped else "")
        return dropped

    # ------------------------------------------------------------------ update
    def update(self, now, q, qd):
        """Effort command (n,) for measured ``q``, ``qd`` at time ``now``; checks the active goal."""
        if self.traj is None:
            self.start(now, q)
        dt = 0.0 if self.last_time is None else now - self.last_time
        self.last_time = now
        q_des, qd_des, qdd_des = self.traj.sample(now)
        self.q_des, self.qd_des, self.qdd_des = q_des, qd_des, qdd_des
        e = q_des - q
        ed = qd_des - qd
        self.error, self.error_dot = e, ed
        if self.goal is not None:
            self._check_goal(now, q, e, ed)
        u = self.pid.command(e, ed, dt)
        return u + self.velocity_ff * qd_des if self._use_vff else u

    def _check_goal(self, now, q, e, ed):
        tol = self.tol
        path_pos, path_vel, goal_pos, goal_vel = tol.effective()
        if now < self.goal_end:
            if now < self.goal_start:
                return
            bad = np.abs(e) > path_pos
            if path_vel is not None:
                bad |= np.abs(ed) > path_vel
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                msg = (f"path tolerance violated at t={now:.3f} s: {self.joint_names[i]} position error "
                       f"{e[i]:.4g} (tolerance {tol.path_pos[i]:.4g}), velocity error {ed[i]:.4g}")
                if self.stop_on_path_violation:
                    self.hold(now, q)
                    msg += "; stopped, holding position"
                self._finish(tj.PATH_TOLERANCE_VIOLATED, msg)
            return
        bad = np.abs(e) > goal_pos
        if goal_vel is not None:
            bad |= np.abs(ed) > goal_vel
        if not bad.any():
            self._finish(tj.SUCCESSFUL, "")
        elif tol.goal_time != 0.0 and now > self.goal_end + tol.goal_time:
            parts = [f"{self.joint_names[i]} position error {e[i]:.4g} (tolerance {tol.goal_pos[i]:.4g}), "
                     f"velocity {-ed[i]:.4g} (tolerance {tol.goal_vel[i]:.4g})" for i in np.flatnonzero(bad)]
            self._finish(tj.GOAL_TOLERANCE_VIOLATED, f"goal tolerance violated {now - self.goal_end:.3f} s after "
                                                     f"the last point: " + "; ".join(parts))
