"""Effort hardware interface adapter (ros_controllers' ``hardware_interface_adapter.h``, effort case).

command = velocity_ff * desired velocity + PID(position error, velocity error) (control_toolbox,
``pid.py``), plus, as agsim adds for its gravity-loaded arm (gazebo_ros_control has no such term;
the thesis' hardware controller compensates gravity), the gravity torques G(q) of agsim_description's
KDL model, refreshed every ``gravity_every`` updates. ``starting`` resets the PID integrators.
"""
import numpy as np

from agsim_sim.pid import PID


class GravityCompensation:
    """Fast G(q) from the model's KDL chain (reused JntArrays, no per-call checks)."""

    def __init__(self, model, g=9.81):
        import PyKDL as kdl
        self.n = model.n
        self._dyn = kdl.ChainDynParam(model.chain, kdl.Vector(0.0, 0.0, -g))
        self._q = kdl.JntArray(self.n)
        self._g = kdl.JntArray(self.n)
        self._r = range(self.n)
        self._set = self._q.__setitem__
        self._get = self._g.__getitem__

    def __call__(self, q):
        for i, v in zip(self._r, q.tolist()):
            self._set(i, v)
        self._dyn.JntToGravity(self._q, self._g)
        return np.fromiter(map(self._get, self._r), float, self.n)


class EffortAdapter:
    """PID + velocity feed-forward (+ gravity compensation when ``gravity`` is set) per joint."""

    def __init__(self, joint_names, config, gravity=None, gravity_every=1):
        self.joint_names = list(joint_names)
        gains = config.get("gains", {})
        for j in self.joint_names:
            if j not in gains:
                raise ValueError(f"controller config: no gains for joint '{j}'")
        self.pid = PID.from_gains(self.joint_names, gains)
        vff = config.get("velocity_ff", {}) or {}
        self.velocity_ff = np.array([float(vff.get(j, 0.0)) for j in self.joint_names])
        self._use_vff = bool(np.any(self.velocity_ff != 0.0))
        self.gravity = gravity              # callable q -> G(q), or None
        self.gravity_every = max(1, int(gravity_every))
        self._g = np.zeros(len(self.joint_names))
        self._updates = 0

    @property
    def uses_velocity_ff(self):
        """Whether some joint has a non-zero velocity feed-forward gain."""
        return self._use_vff

    @property
    def gravity_cache(self):
        """(G(q) last computed (n,), updates counted): G is refreshed when updates % gravity_every == 0."""
        return self._g, self._updates

    def set_gravity_cache(self, g, updates):
        """Continue from a G(q) and update count computed elsewhere (the compiled loop's)."""
        self._g, self._updates = g, int(updates)

    def starting(self):
        self.pid.reset()
        self._g[:] = 0.0
        self._updates = 0

    def set_gravity(self, gravity):
        self.gravity = gravity
        self._g[:] = 0.0
        self._updates = 0

    def update(self, q, qd_des, e, ed, dt):
        """Effort (n,) for measured ``q``, desired velocity and position / velocity errors over ``dt``."""
        u = self.pid.command(e, ed, dt)
        if self._use_vff:
            u = u + self.velocity_ff * qd_des
        if self.gravity is not None:
            if self._updates % self.gravity_every == 0:
                self._g = self.gravity(q)
            self._updates += 1
            u = u + self._g
        return u
