"""Arm-gantry planning problems of Ch. V (Sec. 5.1): target reaching and reference tracking.

Two forms: ``reach_problem`` / ``tracking_problem`` take the thesis' per-step weights (H and rho per
time step: the reproductions of Ch. V use these); ``reach`` / ``track`` take physical units (per
second, per metre), so the horizon's resolution h does not change the plan (the user-facing form).

Default horizon T = 100 steps of h = 0.1 s (10 s): the thesis gives neither; with these the plan of
experiment 1 (1.5 m of gantry travel) stays well inside the 1 m/s gantry velocity limit, and the
terminal error at rho_T = 1e3 is 1.6 mm (6 mm at h = 0.05 s; see experiments.definitions).
"""
import numpy as np

from agsim_aico.arm_model import ArmKinematicModel
from agsim_aico.arm_tasks import EndEffectorPosition, TankCollision
from agsim_aico.problem import Problem, reach_precision
from agsim_aico.task import JointLimits

T_DEFAULT, H_STEP_DEFAULT = 100, 0.1
#: tow tank outer box in world (arm_gantry_facts.md)
TANK_LO, TANK_HI = np.array([-0.985, -2.852, 0.0]), np.array([4.015, -1.250, 1.286])


#: joint-limit task margin (m or rad) for tracking: the penalty starts this far inside the limits. The
#: thesis start has joint_s at its upper limit (3.1415) and the gantry x at its lower one: without a
#: margin the clamped x_hat sits on the limit and sinusoid tracking stalls (11 cm error), with it the
#: error is 8 mm. Reaching needs no margin.
TRACKING_JOINT_LIMIT_MARGIN = 0.1
#: the margin's precision ramps in over this many seconds (quadratically from 0): at full precision
#: from t = 1 the plan would move joint_s and the gantry 0.1 off their limits in one step (~1 m/s)
JOINT_LIMIT_MARGIN_RAMP = 2.0


def _common(robot, q0, T, h, H, Q, batched, joint_limit_precision, tank_eps, margin=0.0):
    model = ArmKinematicModel.from_robot(robot, h=h, H=H, Q=Q)
    q0 = np.asarray(robot.config.named_states["thesis_start"] if q0 is None else q0, float)
    prob = Problem(model, q0, T)
    ee = EndEffectorPosition(robot, batched=batched)
    if joint_limit_precision:
        rho = joint_limit_precision
        if margin > 0:
            ramp = max(1.0, JOINT_LIMIT_MARGIN_RAMP / h)
            rho = joint_limit_precision * np.clip(np.arange(T + 1) / ramp, 0.0, 1.0) ** 2
        prob.add(JointLimits(robot.lower, robot.upper, margin), np.zeros(robot.n), rho)
    if tank_eps is not None:
        prob.add(TankCollision(robot, TANK_LO, TANK_HI, tank_eps), [0.0], 1e5)
    prob.constrain("velocity_limit", lambda X: velocity_violation(model, X), tol=1e-9, hard=False)
    return prob, ee


def velocity_violation(model, X):
    """max_t,j |q_{t+1,j} - q_{t,j}| / h - v_max_j (0 when every step is within the limits)."""
    if model.velocity_limit is None:
        return 0.0
    u = np.abs(np.diff(X, axis=0)) / model.h
    return float(max(0.0, np.max(u - model.velocity_limit)))


def reach_problem(robot, goal, T=T_DEFAULT, h=H_STEP_DEFAULT, H=None, rho_path=1e-3, rho_final=1e3, q0=None,
                  Q=None, batched=True, joint_limit_precision=1e5, tank_eps=None):
    """Target reaching (5.1.3 a/b): y*_t = goal, rho = rho_path for t < T and rho_final at T."""
    prob, ee = _common(robot, q0, T, h, H, Q, batched, joint_limit_precision, tank_eps)
    prob.add(ee, np.asarray(goal, float), reach_precision(T, rho_path, rho_final))
    return prob


#: physical-unit weights of the user-facing builders (reach, track), equal to the thesis' per-step
#: numbers at h = 0.1 s: control cost int u^T H u dt with H = CONTROL_WEIGHT I (s; per-step H = h H),
#: path precision int rho |y - y*|^2 dt (1/(m^2 s); per-step rho = h rho), tracking likewise.
CONTROL_WEIGHT = 10.0
PATH_WEIGHT = 1e-2
TRACKING_WEIGHT = 1e5
#: terminal precision of ``reach`` (1/m^2): 100x the thesis' 1e3, so that a far goal ends well inside a
#: 5 mm tolerance (the terminal error is the control cost's pull divided by it)
GOAL_WEIGHT = 1e5


def _steps(duration, h):
    if not (np.isfinite(duration) and np.isfinite(h) and duration > 0 and h > 0):
        raise ValueError(f"duration and h must be finite and > 0, got {duration}, {h}")
    T = int(round(duration / h))
    if T < 1 or abs(T * h - duration) > 1e-6 * max(1.0, duration):
        raise ValueError(f"duration {duration} s must be a whole number (>= 1) of steps h = {h} s")
    return T


def physical_weights(h, H=None, path_weight=PATH_WEIGHT):
    """Per-step (H, rho_path) of physical weights: a sum over steps of h times the integrand."""
    Hp = CONTROL_WEIGHT * np.eye(9) if H is None else np.asarray(H, float)
    return h * Hp, h * float(path_weight)


def reach(robot, goal, duration=T_DEFAULT * H_STEP_DEFAULT, h=H_STEP_DEFAULT, H=None, path_weight=PATH_WEIGHT,
          goal_weight=GOAL_WEIGHT, q0=None, **kw):
    """Target reaching with costs in physical units (the user-facing builder; aico_node's):

        C = int_0^D [u^T H u + path_weight |fk(q) - goal|^2] dt + goal_weight |fk(q_D) - goal|^2

    H (s, default CONTROL_WEIGHT I) weighs joint speeds u (m/s, rad/s), path_weight is per second and
    per m^2, goal_weight per m^2. The horizon is ``duration`` (s) in steps of ``h``: h sets the
    resolution, not the answer. (``reach_problem`` keeps the thesis' per-step form: its H and rho are
    per step, so the same motion at a finer h weighs the control more and ends farther from the goal.)
    """
    T = _steps(duration, h)
    Hs, rho_path = physical_weights(h, H, path_weight)
    return reach_problem(robot, goal, T=T, h=h, H=Hs, rho_path=rho_path, rho_final=goal_weight, q0=q0, **kw)


def track(robot, reference, h=H_STEP_DEFAULT, H=None, weight=TRACKING_WEIGHT, q0=None, **kw):
    """Reference tracking with costs in physical units: int u^T H u + weight |fk(q) - ref(t)|^2 dt,
    ``reference`` (T+1, 3) sampled every h (see ``reach``; ``tracking_problem`` is the per-step form)."""
    Hs, rho = physical_weights(h, H, weight)
    return tracking_problem(robot, reference, h=h, H=Hs, rho=rho, q0=q0, **kw)


def tracking_problem(robot, reference, h=H_STEP_DEFAULT, H=None, rho=1e4, q0=None, Q=None, batched=True,
                     joint_limit_precision=1e4, tank_eps=None, joint_limit_margin=TRACKING_JOINT_LIMIT_MARGIN):
    """Reference tracking (5.1.3 trajectory tracking): y*_t = reference[t] for t = 0..T, rho_t = rho."""
    ref = np.asarray(reference, float)
    if ref.ndim != 2 or ref.shape[1] != 3 or len(ref) < 2:
        raise ValueError("reference must be (T+1, 3) with T >= 1")
    T = len(ref) - 1
    prob, ee = _common(robot, q0, T, h, H, Q, batched, joint_limit_precision, tank_eps, joint_limit_margin)
    prob.add(ee, ref, rho)
    return prob


def min_jerk_time_law(T):
    """s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 at tau = t / T: 0 -> 1 with zero speed and acceleration at both ends."""
    tau = np.linspace(0.0, 1.0, T + 1)
    return tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau ** 2)


def sinusoid_reference(start, T=T_DEFAULT, length=1.5, amplitude=0.15, periods=1.5, ease=True):
    """Sinusoidal reference (defined here; the thesis gives none) above the tank.

    Starts at the end-effector start position p0 and runs ``length`` m in +x while z oscillates:
    p(s) = p0 + [length s, 0, amplitude sin(2 pi periods s)]. With p0 = (0.987, -2.110, 1.558)
    it spans x 0.99..2.49 m, z 1.41..1.71 m: over the tank (x -0.985..4.015, y -2.852..-1.250) and
    >= 0.12 m above its top (z 1.286). ``ease``: s follows the minimum-jerk time law, so the reference
    starts and ends at rest (a real robot cannot jump to 0.2 m/s at t = 0); else s = t / T.
    """
    s = (min_jerk_time_law(T) if ease else np.linspace(0.0, 1.0, T + 1))[:, None]
    p0 = np.asarray(start, float)
    return p0 + np.hstack([length * s, 0 * s, amplitude * np.sin(2 * np.pi * periods * s)])


def ellipse_reference(start, T=T_DEFAULT, a=0.6, b=0.25):
    """Elliptical reference (defined here; the thesis gives none), in the horizontal plane z = z0.

    An ellipse with semi-axes a (x) and b (y), centred at p0 + (a, 0, 0) so it starts and ends at
    the end-effector start p0 and is traced once counter-clockwise: p(s) = c + [-a cos 2 pi s, -b sin 2 pi s, 0].
    With p0 = (0.987, -2.110, 1.558): x 0.99..2.19 m, y -2.36..-1.86 m, z 1.558: inside the tank's
    footprint, 0.27 m above its top.
    """
    s = np.linspace(0.0, 1.0, T + 1)
    p0 = np.asarray(start, float)
    c = p0 + np.array([a, 0.0, 0.0])
    return c + np.stack([-a * np.cos(2 * np.pi * s), -b * np.sin(2 * np.pi * s), 0 * s], axis=1)
