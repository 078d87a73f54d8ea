"""Trajectory representation, validation and sampling with ros_controllers' JTC semantics.

Reference: joint_trajectory_controller (ros_controllers, noetic), ``quintic_spline_segment.h`` and
``init_joint_trajectory.h``:
- a segment joins two waypoints; it is linear when only positions are given at both ends, cubic
  when velocities are, quintic when velocities and accelerations are;
- outside a segment's span, sampling returns the boundary position with zero velocity and
  acceleration (so after the last point the controller holds the last position);
- header stamp 0 means "start now"; points whose absolute time is before now are dropped; the
  current trajectory is kept up to the new one's start, then a bridge segment from the current
  desired state (position, velocity, acceleration) joins the first remaining new point.
ROS-free: times are float seconds, vectors numpy arrays in the controller's joint order.
"""
import math
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

# Result codes, as control_msgs/FollowJointTrajectoryResult.
SUCCESSFUL = 0
INVALID_GOAL = -1
INVALID_JOINTS = -2
OLD_HEADER_TIMESTAMP = -3
PATH_TOLERANCE_VIOLATED = -4
GOAL_TOLERANCE_VIOLATED = -5
ERROR_NAMES = {SUCCESSFUL: "SUCCESSFUL", INVALID_GOAL: "INVALID_GOAL", INVALID_JOINTS: "INVALID_JOINTS",
               OLD_HEADER_TIMESTAMP: "OLD_HEADER_TIMESTAMP", PATH_TOLERANCE_VIOLATED: "PATH_TOLERANCE_VIOLATED",
               GOAL_TOLERANCE_VIOLATED: "GOAL_TOLERANCE_VIOLATED"}


class TrajectoryError(ValueError):
    """A refused trajectory: ``code`` (result code above) and a message naming field and reason."""

    def __init__(self, code, message):
        super().__init__(message)
        self.code = code
        self.message = message


@dataclass
class TrajectoryPoint:
    """As trajectory_msgs/JointTrajectoryPoint; empty velocities/accelerations become None."""
    time_from_start: float
    positions: List[float]
    velocities: Optional[List[float]] = None
    accelerations: Optional[List[float]] = None


@dataclass
class JointTrajectory:
    """As trajectory_msgs/JointTrajectory; ``stamp`` 0 means start at the next control cycle."""
    joint_names: List[str]
    points: List[TrajectoryPoint] = field(default_factory=list)
    stamp: float = 0.0

    @classmethod
    def from_arrays(cls, joint_names, times, positions, velocities=None, accelerations=None, stamp=0.0):
        pts = []
        for k, t in enumerate(times):
            pts.append(TrajectoryPoint(float(t), list(positions[k]),
                                       None if velocities is None else list(velocities[k]),
                                       None if accelerations is None else list(accelerations[k])))
        return cls(list(joint_names), pts, float(stamp))


@dataclass
class Limits:
    """Per-joint limits in the controller's joint order (numpy arrays)."""
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    tolerance: float = 1e-6


def _finite_vector(values, n, field_name, joint_names):
    """Array of ``values`` (length n, all finite) or TrajectoryError naming the bad entry."""
    if len(values) != n:
        raise TrajectoryError(INVALID_GOAL, f"{field_name} has {len(values)} values, expected {n} "
                                            f"(one per joint in joint_names)")
    try:
        a = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise TrajectoryError(INVALID_GOAL, f"{field_name} is not numeric") from None
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        k = int(bad[0])
        raise TrajectoryError(INVALID_GOAL, f"{field_name}[{k}] ({joint_names[k]}) is {a[k]!r}: "
                                            "values must be finite")
    return a


def validate(traj, controller_joints, limits=None):
    """Check ``traj`` and return (permutation, points) in controller order, or raise TrajectoryError.

    Checks (ros_controllers' isValid plus agsim's limit checks): joint names known, unique and
    complete (allow_partial_joints_goal is false in the reference default); every point has one
    position per joint, velocities/accelerations empty or one per joint; all values finite;
    time_from_start finite, >= 0 and strictly increasing; positions within the limits and
    |velocity| within the velocity limits. Returns ``perm`` with ``traj_index = perm[ctrl_index]``
    and a list of (time_from_start, pos, vel or None, acc or None) reordered to controller order.
    """
    names = list(traj.joint_names)
    n = len(controller_joints)
    seen = set()
    for name in names:
        if name in seen:
            raise TrajectoryError(INVALID_JOINTS, f"joint_names: duplicate joint '{name}'")
        seen.add(name)
        if name not in controller_joints:
            raise TrajectoryError(INVALID_JOINTS, f"joint_names: unknown joint '{name}' (controller joints: "
                                                  f"{', '.join(controller_joints)})")
    if traj.points and len(names) != n:
        missing = [j for j in controller_joints if j not in seen]
        raise TrajectoryError(INVALID_JOINTS, f"joint_names: missing joint(s) {', '.join(missing)} "
                                              "(partial goals are not allowed)")
    perm = np.array([names.index(j) for j in controller_joints], dtype=int) if traj.points else np.arange(n)
    out = []
    prev_t = None
    for k, pt in enumerate(traj.points):
        t = pt.time_from_start
        if t is None or not math.isfinite(t):
            raise TrajectoryError(INVALID_GOAL, f"points[{k}].time_from_start is {t!r}: must be finite")
        if t < 0.0:
            raise TrajectoryError(INVALID_GOAL, f"points[{k}].time_from_start is {t} s: must not be negative")
        if prev_t is not None and not t > prev_t:
            raise TrajectoryError(INVALID_GOAL, f"points[{k}].time_from_start ({t} s) is not after points[{k - 1}] "
                                                f"({prev_t} s): times must be strictly increasing")
        prev_t = t
        pos = _finite_vector(pt.positions, len(names), f"points[{k}].positions", names)[perm]
        vel = acc = None
        if pt.velocities is not None and len(pt.velocities):
            vel = _finite_vector(pt.velocities, len(names), f"points[{k}].velocities", names)[perm]
        if pt.accelerations is not None and len(pt.accelerations):
            acc = _finite_vector(pt.accelerations, len(names), f"points[{k}].accelerations", names)[perm]
        if limits is not None:
            tol = limits.tolerance
            bad = np.flatnonzero((pos < limits.lower - tol) | (pos > limits.upper + tol))
            if bad.size:
                i = int(bad[0])
                raise TrajectoryError(INVALID_GOAL, f"points[{k}].positions: {controller_joints[i]} = {pos[i]:.6g} "
                                                    f"is outside its limits [{limits.lower[i]:.6g}, "
                                                    f"{limits.upper[i]:.6g}]")
            if vel is not None:
                bad = np.flatnonzero(np.abs(vel) > limits.velocity + tol)
                if bad.size:
                    i = int(bad[0])
                    raise TrajectoryError(INVALID_GOAL, f"points[{k}].velocities: {controller_joints[i]} = "
                                                        f"{vel[i]:.6g} exceeds its velocity limit "
                                                        f"{limits.velocity[i]:.6g}")
        out.append((t, pos, vel, acc))
    return perm, out


def spline_coefficients(T, p0, p1, v0=None, v1=None, a0=None, a1=None):
    """(n, 6) polynomial coefficients c[:, k] of t**k over a segment of duration ``T``.

    Linear with positions only, cubic with velocities at both ends, quintic with velocities and
    accelerations at both ends (QuinticSplineSegment). ``T`` 0 gives the end state.
    """
    n = p0.shape[0]
    c = np.zeros((n, 6))
    if T <= 0.0:
        c[:, 0] = p1
        return c
    has_vel = v0 is not None and v1 is not None
    has_acc = has_vel and a0 is not None and a1 is not None
    c[:, 0] = p0
    if has_acc:
        T2, T3 = T * T, T * T * T
        c[:, 1] = v0
        c[:, 2] = 0.5 * a0
        c[:, 3] = (20.0 * (p1 - p0) - (8.0 * v1 + 12.0 * v0) * T - (3.0 * a0 - a1) * T2) / (2.0 * T3)
        c[:, 4] = (30.0 * (p0 - p1) + (14.0 * v1 + 16.0 * v0) * T + (3.0 * a0 - 2.0 * a1) * T2) / (2.0 * T3 * T)
        c[:, 5] = (12.0 * (p1 - p0) - 6.0 * (v1 + v0) * T - (a0 - a1) * T2) / (2.0 * T3 * T2)
    elif has_vel:
        c[:, 1] = v0
        c[:, 2] = (3.0 * (p1 - p0) - (2.0 * v0 + v1) * T) / (T * T)
        c[:, 3] = (2.0 * (p0 - p1) + (v0 + v1) * T) / (T * T * T)
    else:
        c[:, 1] = (p1 - p0) / T
    return c


_BASIS = np.zeros((6, 3))   # scratch basis of Segment.sample (constant entries set here)
_BASIS[0, 0] = _BASIS[1, 1] = 1.0
_BASIS[2, 2] = 2.0


class Segment:
    """One spline segment over [start, end] for all joints."""
    __slots__ = ("start", "end", "coefs", "tag", "_p0", "_p1", "_zero")

    def __init__(self, start, end, coefs, tag=None):
        self.start, self.end, self.coefs, self.tag = start, end, coefs, tag
        s = max(end - start, 0.0)
        self._p0 = coefs[:, 0].copy()
        self._p1 = coefs @ np.array([1.0, s, s * s, s ** 3, s ** 4, s ** 5]) if s > 0.0 else self._p0
        self._zero = np.zeros(coefs.shape[0])
        for a in (self._p0, self._p1, self._zero):
            a.flags.writeable = False   # shared by every sample: callers must not modify them

    @classmethod
    def between(cls, t0, state0, t1, state1, tag=None):
        """Segment from state0 = (p, v|None, a|None) at t0 to state1 at t1."""
        p0, v0, a0 = state0
        p1, v1, a1 = state1
        return cls(t0, t1, spline_coefficients(t1 - t0, p0, p1, v0, v1, a0, a1), tag)

    @classmethod
    def hold(cls, t, q, tag=None):
        c = np.zeros((len(q), 6))
        c[:, 0] = q
        return cls(t, t, c, tag)

    def sample(self, t):
        """(position, velocity, acceleration) at absolute time ``t``.

        Inside [start, end) the polynomial's state; before the start the start position, after the
        end the end position, both with zero velocity and acceleration (sampleWithTimeBounds).
        """
        if self.end <= self.start or t < self.start:
            return self._p0, self._zero, self._zero
        if t >= self.end:
            return self._p1, self._zero, self._zero
        c = self.coefs
        s = t - self.start
        s2 = s * s
        s3 = s2 * s
        s4 = s2 * s2
        B = _BASIS    # rows: powers of s; columns: position, velocity, acceleration
        B[1, 0], B[2, 0], B[3, 0], B[4, 0], B[5, 0] = s, s2, s3, s4, s4 * s
        B[2, 1], B[3, 1], B[4, 1], B[5, 1] = 2.0 * s, 3.0 * s2, 4.0 * s3, 5.0 * s4
        B[3, 2], B[4, 2], B[5, 2] = 6.0 * s, 12.0 * s2, 20.0 * s3
        r = c @ B
        return r[:, 0], r[:, 1], r[:, 2]


class Trajectory:
    """A time-ordered list of contiguous segments, sampled with a forward-moving cursor."""

    def __init__(self, segments):
        if not segments:
            raise ValueError("a trajectory needs at least one segment")
        self.segments = list(segments)
        self._k = 0

    @classmethod
    def hold(cls, t, q):
        return cls([Segment.hold(t, np.asarray(q, dtype=float))])

    @property
    def start(self):
        return self.segments[0].start

    @property
    def end(self):
        return self.segments[-1].end

    def find(self, t):
        """Index of the segment active at ``t``: the last one whose start is <= t (first if none)."""
        segs = self.segments
        k = self._k
        if k >= len(segs) or segs[k].start > t:
            k = 0
        while k + 1 < len(segs) and segs[k + 1].start <= t:
            k += 1
        self._k = k
        return k

    def sample(self, t):
        """Desired (position, velocity, acceleration) at ``t`` from the segment active then."""
        return self.segments[self.find(t)].sample(t)


def build(current, now, perm_points, stamp, tag=None):
    """New Trajectory from validated points (``validate()``'s output) joined onto ``current``.

    ``stamp`` 0 = now. Points whose absolute time is before ``now`` are dropped (their count is
    returned). Raises TrajectoryError(OLD_HEADER_TIMESTAMP) when every point is in the past.
    Segments of ``current`` active before the new start are kept; the bridge segment starts at
    max(start, now) from ``current``'s desired state there. Returns
    (trajectory, bridge_start_time, end_time, dropped).
    """
    start = now if stamp == 0.0 else stamp
    keep = [p for p in perm_points if start + p[0] >= now]
    dropped = len(perm_points) - len(keep)
    if not keep:
        last = start + perm_points[-1][0]
        raise TrajectoryError(OLD_HEADER_TIMESTAMP, f"all {len(perm_points)} trajectory point(s) occur before the "
                                                    f"current time; the last one is {now - last:.3f} s in the past "
                                                    "(header.stamp + time_from_start)")
    bridge_time = max(start, now)
    k = current.find(now)
    segments = [s for s in current.segments[k:] if s.start < bridge_time]
    bridge_state = current.sample(bridge_time)
    t0, p0, v0, a0 = keep[0]
    segments.append(Segment.between(bridge_time, bridge_state, start + t0, (p0, v0, a0), tag))
    for (ta, pa, va, aa), (tb, pb, vb, ab) in zip(keep[:-1], keep[1:]):
        segments.append(Segment.between(start + ta, (pa, va, aa), start + tb, (pb, vb, ab), tag))
    return Trajectory(segments), bridge_time, start + keep[-1][0], dropped


# ---- exact extrema of spline segments (agsim_aico.timing; owned by the agsim_aico helper) ----------
def segment_extrema(coefs, durations, derivative=0):
    """Exact (min, max) over each segment of the ``derivative``-th derivative (0 position, 1 velocity,
    2 acceleration) of the polynomials ``coefs`` (K, n, 6) (spline_coefficients of K segments) over
    [0, durations[k]]: the endpoints and the real roots inside of the next derivative (eigenvalues of
    its companion matrix, in the normalised time s = t / T). Returns two (K, n) arrays."""
    C = np.asarray(coefs, float)
    T = np.asarray(durations, float).reshape(-1, 1, 1)
    K, n, _ = C.shape
    c = C * T ** np.arange(6)                      # coefficients in s = t / T, s in [0, 1]
    for _ in range(derivative):
        c = c[..., 1:] * np.arange(1, c.shape[-1])
    scale = T[..., 0] ** -derivative
    d = c[..., 1:] * np.arange(1, c.shape[-1])     # derivative of the polynomial whose extrema we want
    cand = [np.zeros((K, n)), np.ones((K, n))]
    deg = d.shape[-1] - 1
    if deg >= 1:
        big = np.max(np.abs(d), axis=-1)
        lead = d[..., -1].copy()
        tiny = np.abs(lead) < 1e-12 * big          # degree drop: a tiny leading term puts a root far outside
        lead[tiny] = np.where(lead[tiny] < 0, -1.0, 1.0) * 1e-12 * np.maximum(big[tiny], 1e-300)
        comp = np.zeros((K, n, deg, deg))
        comp[..., 1:, :-1] = np.eye(deg - 1) if deg > 1 else 0.0
        live = big > 0
        comp[..., :, -1] = -d[..., :deg] / np.where(live, lead, 1.0)[..., None]
        roots = np.zeros((K, n, deg), complex)
        if live.any():
            roots[live] = np.linalg.eigvals(comp[live])
        ok = live[..., None] & (np.abs(roots.imag) < 1e-9) & (roots.real > 0.0) & (roots.real < 1.0)
        for i in range(deg):
            cand.append(np.where(ok[..., i], roots[..., i].real, 0.0))
    S = np.stack(cand, -1)                         # (K, n, m) candidate s
    vals = np.zeros(S.shape)
    for k in range(c.shape[-1] - 1, -1, -1):        # Horner
        vals = vals * S + c[..., k:k + 1]
    vals = vals * scale[..., None]
    return vals.min(-1), vals.max(-1)
# ---- end of the exact-extrema block -------------------------------------------------------------
