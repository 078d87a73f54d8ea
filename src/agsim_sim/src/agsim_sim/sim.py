"""The simulation loop (ROS-free): physics + JTC + gravity-compensation feed-forward + contacts.

Each physics step: read (q, qd) once, effort = JTC(q, qd) + G(q) (KDL ChainDynParam gravity
torques of agsim_description's model, only when gravity is on; pybullet's
calculateInverseDynamics rejects this robot), clamp to the URDF efforts, TORQUE_CONTROL, step,
then look for contacts. G(q) is refreshed every ``gravity_comp_every`` steps (1 = every step).
"""
import numpy as np
import PyKDL as kdl

from agsim_description import load_model
from agsim_sim.controller import JointTrajectoryController
from agsim_sim.physics import Physics
from agsim_sim.trajectory import Limits


class GravityCompensation:
    """Fast G(q) from the model's KDL chain (reused JntArrays, no per-call checks)."""

    def __init__(self, model, g=9.81):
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


class Simulator:
    """Arm-gantry simulation with its trajectory controller; time ``t`` in seconds from 0."""

    def __init__(self, model=None, gravity=True, dt=0.001, gravity_comp=True, gravity_comp_every=1,
                 stop_on_path_violation=None, controller_config=None, urdf=None, contact_every=1):
        self.model = model or load_model(urdf)
        cfg = self.model.config
        self.joint_names = list(cfg.joint_names)
        self.n = len(self.joint_names)
        self.dt = float(dt)
        self.physics = Physics(self.joint_names, urdf=urdf, dt=dt, gravity=gravity,
                               allowed_pairs=cfg.allowed_collisions)
        lim = cfg.joint_limits
        self.limits = Limits(np.array([lim[j]["min_position"] for j in self.joint_names]),
                             np.array([lim[j]["max_position"] for j in self.joint_names]),
                             np.array([lim[j]["max_velocity"] for j in self.joint_names]))
        self.controller = JointTrajectoryController(self.joint_names, controller_config or cfg.controller,
                                                    self.limits, stop_on_path_violation)
        self.gravity_comp_enabled = bool(gravity_comp)
        self.gravity_comp_every = max(1, int(gravity_comp_every))
        self.contact_every = max(1, int(contact_every))
        self._gc = GravityCompensation(self.model)
        self._g_ff = np.zeros(self.n)
        self.t = 0.0
        self.steps = 0
        self.contacts = []          # contacts after the last step
        self._pairs = set()         # link pairs in contact after the last check
        self.new_contacts = 0       # contact onsets (a pair coming into contact) since start
        self.tau_cmd = np.zeros(self.n)
        self.q, self.qd = self.physics.state()
        self.controller.start(self.t, self.q)

    @property
    def gravity(self):
        return self.physics.gravity

    def set_gravity(self, on):
        self.physics.set_gravity(on)
        self._g_ff[:] = 0.0

    def reset(self, q, qd=None):
        """Teleport to ``q`` and hold it (the active goal, if any, is preempted)."""
        q = np.asarray(q, dtype=float)
        self.physics.reset(q, qd)
        self.q, self.qd = self.physics.state()
        self.controller.preempt("preempted by a reset")
        self.controller.start(self.t, self.q)
        self._g_ff[:] = 0.0
        self._pairs = set()

    def step(self, count=1):
        """Advance ``count`` physics steps; returns the contacts seen at the last one.

        One getJointStates per step: the state read after a step is the next step's feedback.
        """
        ph, ctrl = self.physics, self.controller
        use_g = self.gravity_comp_enabled and ph.gravity
        q, qd = self.q, self.qd
        for _ in range(count):
            tau = ctrl.update(self.t, q, qd)
            if use_g:
                if self.steps % self.gravity_comp_every == 0:
                    self._g_ff = self._gc(q)
                tau = tau + self._g_ff
            self.tau_cmd = tau
            ph.apply(tau)
            ph.step()
            self.steps += 1
            self.t = self.steps * self.dt
            q, qd = self.q, self.qd = ph.state()
            if self.steps % self.contact_every == 0:
                self._check_contacts()
        return self.contacts

    def _check_contacts(self):
        cs = self.physics.contacts()
        self.contacts = cs
        if cs or self._pairs:
            pairs = {(a, b) for a, b, _, _ in cs}
            onsets = len(pairs - self._pairs)
            self._pairs = pairs
            if onsets:
                self.new_contacts += onsets
                g = self.controller.goal
                if g is not None:
                    g.contact_count += onsets

    def ee_position(self, q=None):
        """End-effector position (origin of the tip link in world) by KDL FK."""
        return self.model.fk(self.q if q is None else q)

    def close(self):
        self.physics.close()
