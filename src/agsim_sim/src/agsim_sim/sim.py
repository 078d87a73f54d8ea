"""The simulation loop (ROS-free): physics + JTC (with its effort adapter) + contacts.

Each physics step: read (q, qd) once, effort = JTC(q, qd) (``hardware_adapter.EffortAdapter``:
PID + velocity feed-forward + G(q), the KDL ChainDynParam gravity torques of agsim_description's
model, only when gravity is on; pybullet's calculateInverseDynamics rejects this robot), clamp to
the URDF efforts, TORQUE_CONTROL, step, then look for contacts. G(q) is refreshed every
``gravity_comp_every`` steps (1 = every step). Time is kept in integer nanoseconds (``t_ns``), so
stamps are exact multiples of the step.
"""
import numpy as np

from agsim_description import load_model
from agsim_sim.controller import JointTrajectoryController
from agsim_sim.hardware_adapter import EffortAdapter, GravityCompensation
from agsim_sim.physics import Physics
from agsim_sim.trajectory import Limits


class Simulator:
    """Arm-gantry simulation with its trajectory controller; time ``t`` in seconds from 0."""

    def __init__(self, model=None, gravity=True, dt=0.001, gravity_comp=True, gravity_comp_every=1,
                 stop_on_path_violation=None, controller_config=None, urdf=None, contact_every=1, water=None):
        """``water``: agsim_sim.water.WaterParams (on when ``enabled``), None = agsim_description's
        water.yaml (off by default), False = off."""
        self.model = model or load_model(urdf)
        cfg = self.model.config
        self.joint_names = list(cfg.joint_names)
        self.n = len(self.joint_names)
        self.dt = float(dt)
        self.physics = Physics(self.joint_names, urdf=urdf, dt=dt, gravity=gravity,
                               allowed_pairs=cfg.allowed_collisions)
        self.dt_ns = int(round(self.dt * 1e9))
        if water is None:
            from agsim_sim.water import WaterParams
            water = WaterParams.load()
        if water and water.enabled:
            from agsim_sim.water import Water
            self.physics.water = Water(self.physics, self.model.urdf, water)
        self.limits = Limits.from_config(cfg.joint_limits, self.joint_names)
        ctrl_cfg = controller_config or cfg.controller
        self._gc_enabled = bool(gravity_comp)
        self.gravity_comp_every = max(1, int(gravity_comp_every))
        self._gc = GravityCompensation(self.model)
        self.adapter = EffortAdapter(self.joint_names, ctrl_cfg, None, self.gravity_comp_every)
        self.controller = JointTrajectoryController(self.joint_names, ctrl_cfg, self.limits, stop_on_path_violation,
                                                    adapter=self.adapter)
        self._update_gravity_comp()
        self.contact_every = max(1, int(contact_every))
        self.t = 0.0
        self.t_ns = 0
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

    @property
    def gravity_comp_enabled(self):
        return self._gc_enabled

    @gravity_comp_enabled.setter
    def gravity_comp_enabled(self, on):
        self._gc_enabled = bool(on)
        self._update_gravity_comp()

    def _update_gravity_comp(self):
        on = self.gravity_comp_enabled and self.physics.gravity
        self.adapter.set_gravity(self._gc if on else None)

    def set_gravity(self, on):
        self.physics.set_gravity(on)
        self._update_gravity_comp()

    def reset(self, q, qd=None):
        """Teleport to ``q`` and hold it (the active goal, if any, is preempted)."""
        q = np.asarray(q, dtype=float)
        self.physics.reset(q, qd)
        self.q, self.qd = self.physics.state()
        self.controller.preempt("preempted by a reset")
        self.controller.start(self.t, self.q)
        self._pairs = set()

    def step(self, count=1):
        """Advance ``count`` physics steps; returns the contacts seen at the last one.

        One getJointStates per step: the state read after a step is the next step's feedback.
        """
        ph, ctrl = self.physics, self.controller
        q, qd = self.q, self.qd
        for _ in range(count):
            tau = ctrl.update(self.t, q, qd)
            self.tau_cmd = tau
            ph.apply(tau)
            ph.step(self.t_ns)
            self.steps += 1
            self.t_ns = self.steps * self.dt_ns
            self.t = self.t_ns * 1e-9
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
