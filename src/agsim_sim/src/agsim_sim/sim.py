"""The simulation loop (ROS-free): physics + JTC (with its effort adapter) + contacts.

Each physics step: read (q, qd) once, effort = JTC(q, qd) (``hardware_adapter.EffortAdapter``:
PID + velocity feed-forward + G(q), the KDL ChainDynParam gravity torques of agsim_description's
model, only when gravity is on; pybullet's calculateInverseDynamics rejects this robot), clamp to
the URDF efforts, TORQUE_CONTROL, step, then look for contacts. G(q) is refreshed every
``gravity_comp_every`` steps (1 = every step). Time is kept in integer nanoseconds (``t_ns``), so
stamps are exact multiples of the step.

Two implementations of ``step``, selected by ``fast`` (default: the compiled one when built):
- the Python loop (``fast=False``, the reference and the test oracle): controller.update,
  physics.apply / step / state / contacts, as above;
- the compiled loop (``agsim_sim._loop``, C++ with KDL's ChainDynParam): the same operations in the
  same order for every step it can take alone (no body wrench, no water, no contact pair open, the
  active goal in its path phase without a violation), calling pybullet's functions directly; every
  other step (a path violation, the goal phase after the last point, contacts found) runs through the
  Python loop, so results, goal outcomes and contact counts are the reference's.
"""
import numpy as np
import pybullet as pb

from agsim_description import load_model
from agsim_sim.controller import JointTrajectoryController
from agsim_sim.hardware_adapter import EffortAdapter, GravityCompensation
from agsim_sim.physics import Physics
from agsim_sim.trajectory import Limits


def _import_loop():
    """agsim_sim._loop: through the devel space's package relay, else (agsim_sim imported from its source
    directory, as in some Dask workers) from an ``agsim_sim/`` directory on PYTHONPATH / sys.path, so that
    every process of a sweep runs the same loop; None when not built (the Python loop only)."""
    try:
        from agsim_sim import _loop as mod
        return mod
    except ImportError:
        pass
    import glob
    import importlib.util
    import os
    import sys
    for d in os.environ.get("PYTHONPATH", "").split(os.pathsep) + sys.path:
        for f in sorted(glob.glob(os.path.join(d or ".", "agsim_sim", "_loop*.so"))):
            try:
                spec = importlib.util.spec_from_file_location("agsim_sim._loop", f)
                mod = importlib.util.module_from_spec(spec)
                spec.loader.exec_module(mod)
                sys.modules["agsim_sim._loop"] = mod
                return mod
            except ImportError:
                continue
    return None


_loop = _import_loop()


_EMPTY = np.zeros(0)


def compiled_available():
    """True when the compiled loop (agsim_sim._loop) is built and importable."""
    return _loop is not None


def compiled_gravity(model, g=9.81):
    """The model's KDL chain rebuilt in C++ (masses, centres of mass: all G(q) depends on)."""
    from agsim_description.model import frame_to_matrix
    gr = _loop.Gravity(g)
    chain = model.chain
    for i in range(chain.getNrOfSegments()):
        seg = chain.getSegment(i)
        j = seg.getJoint()
        inertia = seg.getInertia()
        cog = inertia.getCOG()
        gr.add_segment(int(j.getType()), np.array([j.JointOrigin()[k] for k in range(3)]),
                       np.array([j.JointAxis()[k] for k in range(3)]),
                       np.ascontiguousarray(frame_to_matrix(seg.getFrameToTip()), dtype=float),
                       float(inertia.getMass()), np.array([cog[k] for k in range(3)]))
    gr.finish()
    return gr


class Simulator:
    """Arm-gantry simulation with its trajectory controller; time ``t`` in seconds from 0."""

    def __init__(self, model=None, gravity=True, dt=0.001, gravity_comp=True, gravity_comp_every=1,
                 stop_on_path_violation=None, controller_config=None, urdf=None, contact_every=1, water=None,
                 fast=None):
        """``water``: agsim_sim.water.WaterParams (on when ``enabled``), None = agsim_description's
        water.yaml (off by default), False = off. ``fast``: the compiled loop (None: when built; True
        requires it; False: the Python reference loop)."""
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
        if fast and _loop is None:
            raise RuntimeError("fast=True: agsim_sim._loop is not built (catkin_make)")
        self.fast = _loop is not None if fast is None else bool(fast)
        self._loop = self._gains = None
        self._traj_arrays = (None, None)
        self._tol_arrays = (None, None)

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
        if self.fast:
            return self._step_fast(count)
        return self._step_python(count)

    def _step_python(self, count):
        """The reference loop."""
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

    # ------------------------------------------------------------------ compiled loop
    def _gain_arrays(self):
        ad, ph = self.adapter, self.physics
        return (ad.pid.p, ad.pid.i, ad.pid.d, ad.pid.i_max, ad.velocity_ff, ph.effort_limit)

    def _gains_same(self):
        """The gain / limit arrays the loop reads are still the adapter's and the physics' own."""
        g, ad = self._gains, self.adapter
        pid = ad.pid
        return (g is not None and pid.p is g[0] and pid.i is g[1] and pid.d is g[2] and pid.i_max is g[3]
                and ad.velocity_ff is g[4] and self.physics.effort_limit is g[5])

    def _make_loop(self):
        ph = self.physics
        self._gains = self._gain_arrays()
        if any(a.dtype != float or not a.flags.c_contiguous for a in self._gains):
            self._gains = None          # the loop reads these arrays in place: Python steps only
            return
        self._cgrav = compiled_gravity(self.model)
        self._loop = _loop.Loop(pb, ph.body, list(ph.idx), ph.client, self.dt_ns, *self._gains, self._cgrav)

    def _fast_ok(self):
        """Whether the compiled loop can take the next steps alone (else: one Python step)."""
        ph, ctrl, ad = self.physics, self.controller, self.adapter
        return (not ph.wrenches and not ph.applied_wrenches and ph.water is None and not self._pairs
                and ctrl.traj is not None and (ad.gravity is None or ad.gravity is self._gc)
                and type(ctrl) is JointTrajectoryController and type(ad) is EffortAdapter
                and ad.pid.i_error.dtype == float and ad.pid.i_error.flags.c_contiguous and self._gains_same())

    def _trajectory_arrays(self, traj, t0, t1):
        """(starts, ends, coefs, p1) of the segments the loop can reach between times t0 and t1: the one active
        at t0 up to the last one starting by t1 (the loop picks the last segment starting at or before now, so
        the window samples as the whole trajectory does there). Views of the trajectory's arrays, copied only
        where the window spans its two blocks: a 100 000-point goal is never concatenated in the loop."""
        st = traj.starts
        i0 = max(int(np.searchsorted(st, t0, side="right")) - 1, 0)
        i1 = max(int(np.searchsorted(st, t1, side="right")), i0 + 1)
        key = (traj, i0, i1)
        if self._traj_arrays[0] != key:
            nh = traj._nh
            parts = [(b, lo - off, hi - off) for b, off, lo, hi in
                     ((traj._blocks[0], 0, i0, min(i1, nh)),
                      (traj._blocks[-1] if len(traj._blocks) > 1 else None, nh, max(i0, nh), i1)) if hi > lo]
            if len(parts) == 1:
                (c, _, p1), lo, hi = parts[0]
                c, p1 = c[lo:hi], p1[lo:hi]
            else:
                c = np.concatenate([b[0][lo:hi] for b, lo, hi in parts])
                p1 = np.concatenate([b[2][lo:hi] for b, lo, hi in parts])
            self._traj_arrays = (key, (np.ascontiguousarray(st[i0:i1], dtype=float),
                                       np.ascontiguousarray(traj.ends[i0:i1], dtype=float),
                                       np.ascontiguousarray(c, dtype=float), np.ascontiguousarray(p1, dtype=float)))
        return self._traj_arrays[1]

    def _tolerance_arrays(self, tol):
        if self._tol_arrays[0] is not tol:
            pos, vel = tol._limits("path")
            self._tol_arrays = (tol, (np.ascontiguousarray(pos, dtype=float),
                                      np.ascontiguousarray(vel if vel is not None else np.zeros(0), dtype=float)))
        return self._tol_arrays[1]

    def _step_fast(self, count):
        if self._loop is None or not self._gains_same():
            self._make_loop()
        if self._loop is None:
            return self._step_python(count)
        ctrl, ad, ph = self.controller, self.adapter, self.physics
        left = int(count)
        while left > 0:
            if not self._fast_ok():
                self._step_python(1)
                left -= 1
                continue
            starts, ends, coefs, p1 = self._trajectory_arrays(ctrl.traj, self.t, self.t + (left + 1) * self.dt)
            goal = ctrl.goal
            if goal is not None:
                pos, vel = self._tolerance_arrays(ctrl.tol)
            else:
                pos = vel = _EMPTY
            has_last = ctrl.last_time is not None
            done, status, updates, last_time, checks, q, qd, g, o = self._loop.run(
                left, self.steps, float(ctrl.last_time) if has_last else 0.0, has_last, starts, ends, coefs, p1,
                self.q, self.qd, ad.pid.i_error, ad._g, ad._updates, ad.pid._use_i, ad._use_vff,
                ad.gravity is not None, ad.gravity_every, goal is not None, float(ctrl.goal_start),
                float(ctrl.goal_end), pos, vel, self.contact_every)
            if done:
                left -= done
                self.steps += done
                self.t_ns = self.steps * self.dt_ns
                self.t = self.t_ns * 1e-9
                self.q, self.qd = q, qd
                ad._g, ad._updates = g, updates
                ctrl.last_time = last_time
                ctrl.q_des, ctrl.qd_des, ctrl.qdd_des, ctrl.error, ctrl.error_dot = o[0], o[1], o[2], o[3], o[4]
                self.tau_cmd = ph.tau_requested = o[5]
                ph.tau = o[6]
                if ph.applied_wrenches:
                    ph.applied_wrenches = []
                if checks:
                    self.contacts = []
            if status == _loop.CONTACTS:
                self._check_contacts()
            elif status == _loop.PYTHON:
                self._step_python(1)
                left -= 1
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
