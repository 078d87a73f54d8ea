"""Trajectory representation, validation and sampling with ros_controllers' JTC semantics (one home:
the controller, the compiled loop, the validator, AICO's timing and the planner use this segment).

Reference: joint_trajectory_controller (ros_controllers, noetic), ``quintic_spline_segment.h``,
``init_joint_trajectory.h`` and ``stop_trajectory_builder.h``:
- a segment joins two waypoints; it is linear when only positions are given at both ends, cubic
  when velocities are, quintic when velocities and accelerations are;
- outside a segment's span, sampling returns the boundary position with zero velocity and
  acceleration (so after the last point the controller holds the last position);
- header stamp 0 means "start at the next update"; points at or before that time are dropped (a
  first point at time_from_start 0 with stamp 0 silently, so desired stays continuous), whether
  the past comes from the stamp or from a negative time_from_start; the current trajectory is kept
  up to the new one's start, then a bridge segment from the current desired state (position,
  velocity, acceleration) joins the first remaining new point;
- a stop either holds a position or (stop_trajectory_duration > 0) ramps the desired velocity to 0.
Checking a message and computing its segments (``validate``) needs no current state, so a node
does it outside its control loop; ``build`` then only joins arrays (fast for 10^5 points).
ROS-free: times are float seconds, vectors numpy arrays in the controller's joint order. The segment
(coefficients, evaluation, the sampling rule, exact extrema) is C++, ``agsim_motion/quintic_segment.hpp``
and ``segment_extrema.hpp``, through ``agsim_motion._trajectory``; messages: ``agsim_motion.msg``.
"""
import math
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from agsim_motion import _trajectory as _tr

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

    @classmethod
    def from_config(cls, joint_limits, joint_names):
        """From agsim_description's ``joint_limits`` (min_position, max_position, max_velocity per joint)."""
        return cls(np.array([joint_limits[j]["min_position"] for j in joint_names], dtype=float),
                   np.array([joint_limits[j]["max_position"] for j in joint_names], dtype=float),
                   np.array([joint_limits[j]["max_velocity"] for j in joint_names], dtype=float))


# ---------------------------------------------------------------------------------------------- splines
# The segment itself (coefficients, evaluation, the sampling rule, exact extrema) is compiled, one home:
# include/agsim_motion/quintic_segment.hpp and segment_extrema.hpp, bound as agsim_motion._trajectory.
def _arg(x):
    return _NONE if x is None else x


_NONE = np.empty(0)


def _coefs(T, p0, p1, v0=None, v1=None, a0=None, a1=None):
    """(m, n, 6) coefficients of t**k for m segments of durations T (m,), ends (m, n) (QuinticSplineSegment).

    Linear without velocities, cubic with velocities, quintic with velocities and accelerations (a kind
    needs its values at both ends); a segment of duration <= 0 is its end state.
    """
    return _tr.coefficients(np.asarray(T, dtype=float).reshape(-1), p0, p1, _arg(v0), _arg(v1), _arg(a0), _arg(a1))


def spline_coefficients(T, p0, p1, v0=None, v1=None, a0=None, a1=None):
    """Polynomial coefficients c[..., k] of t**k: (n, 6) over one segment of duration ``T`` (ends (n,)), or
    (K, n, 6) over K segments when ``T`` is (K,) and the ends (K, n)."""
    T = np.asarray(T, dtype=float)
    if T.ndim == 0:
        def row(x):
            return _NONE if x is None else np.asarray(x, dtype=float).reshape(1, -1)
        return _tr.coefficients(T.reshape(1), row(p0), row(p1), row(v0), row(v1), row(a0), row(a1))[0]
    return _coefs(T, p0, p1, v0, v1, a0, a1)


def _eval(c, s):
    """Position, velocity, acceleration (k, n) of coefficients c (k, n, 6) at local times s (k,)."""
    return _tr.evaluate(c, s)


class Segment:
    """One spline segment over [start, end] for all joints (a view used by tests and helpers)."""
    __slots__ = ("start", "end", "coefs")

    def __init__(self, start, end, coefs):
        self.start, self.end, self.coefs = float(start), float(end), coefs

    @classmethod
    def between(cls, t0, state0, t1, state1):
        """Segment from state0 = (p, v|None, a|None) at t0 to state1 at t1."""
        p0, v0, a0 = state0
        p1, v1, a1 = state1
        return cls(t0, t1, spline_coefficients(t1 - t0, p0, p1, v0, v1, a0, a1))

    def sample(self, t):
        return Trajectory([self.start], [self.end], self.coefs[None]).sample(t)


class Trajectory:
    """Contiguous segments (starts, ends (m,); coefficients (m, n, 6)), sampled with a moving cursor.

    At time t the active segment is the last one whose start is <= t (the first before any). The
    coefficients are stored in two blocks, ``coefs`` (the head) and an optional ``tail`` = (coefs,
    end positions), so that joining a long prepared trajectory references its arrays instead of
    copying them. ``p1``: the head's end positions when known.
    """

    def __init__(self, starts, ends, coefs, p1=None, tail=None):
        self.starts = np.asarray(starts, dtype=float)
        self.ends = np.asarray(ends, dtype=float)
        if self.starts.size == 0:
            raise ValueError("a trajectory needs at least one segment")
        hc = np.asarray(coefs, dtype=float)
        self._nh = nh = hc.shape[0]
        if p1 is None:
            p1 = _eval(hc, np.maximum(self.ends[:nh] - self.starts[:nh], 0.0))[0]
        self._blocks = [(hc, hc[:, :, 0], np.asarray(p1, dtype=float))]
        if tail is not None:
            tc, tp1 = tail
            self._blocks.append((tc, tc[:, :, 0], tp1))
        if self.starts.size != nh + (0 if tail is None else tail[0].shape[0]):
            raise ValueError("starts / ends and coefficients differ in length")
        self._k = 0

    def blocks(self):
        """The coefficient blocks in segment order, each (coefs (m_b, n, 6), start positions (m_b, n), end
        positions (m_b, n)): the head, then the tail when there is one (arrays shared, not copied)."""
        return list(self._blocks)

    @property
    def head_size(self):
        """Number of segments in the first block (the rest are in the tail)."""
        return self._nh

    @property
    def coefs(self):
        """All coefficients (m, n, 6) (a copy when the trajectory has a tail)."""
        return self._blocks[0][0] if len(self._blocks) == 1 else np.concatenate([b[0] for b in self._blocks])

    def segment_arrays(self, i0, i1):
        """(starts, ends (i1 - i0,), coefficients (i1 - i0, n, 6), end positions (i1 - i0, n)) of segments
        i0 <= k < i1, contiguous float arrays: views of the stored blocks, copied only where the range spans
        the head and the tail (what the compiled loop reads)."""
        m = self.starts.size
        i0, i1 = max(int(i0), 0), min(int(i1), m)
        if i1 <= i0:
            raise ValueError(f"segment range [{i0}, {i1}) is empty (the trajectory has {m} segments)")
        nh = self._nh
        parts = []
        if i0 < nh:
            parts.append((self._blocks[0], i0, min(i1, nh)))
        if i1 > nh:
            parts.append((self._blocks[1], max(i0, nh) - nh, i1 - nh))
        if len(parts) == 1:
            (c, _, p1), lo, hi = parts[0]
            c, p1 = c[lo:hi], p1[lo:hi]
        else:
            c = np.concatenate([b[0][lo:hi] for b, lo, hi in parts])
            p1 = np.concatenate([b[2][lo:hi] for b, lo, hi in parts])
        return (np.ascontiguousarray(self.starts[i0:i1], dtype=float),
                np.ascontiguousarray(self.ends[i0:i1], dtype=float),
                np.ascontiguousarray(c, dtype=float), np.ascontiguousarray(p1, dtype=float))

    def _seg(self, k):
        """(coefs (n, 6), start position, end position) of segment k."""
        if k < self._nh:
            c, p0, p1 = self._blocks[0]
        else:
            c, p0, p1 = self._blocks[1]
            k -= self._nh
        return c[k], p0[k], p1[k]

    def take(self, ks):
        """(coefs, start positions, end positions) of segments ``ks`` (arrays, copies)."""
        ks = np.asarray(ks, dtype=int)
        c, p0, p1 = self._blocks[0]
        if len(self._blocks) == 1:
            return c[ks], p0[ks], p1[ks]
        head = ks < self._nh
        tc, tp0, tp1 = self._blocks[1]
        n = c.shape[1]
        oc, o0, o1 = np.empty((ks.size, n, 6)), np.empty((ks.size, n)), np.empty((ks.size, n))
        oc[head], o0[head], o1[head] = c[ks[head]], p0[ks[head]], p1[ks[head]]
        kt = ks[~head] - self._nh
        oc[~head], o0[~head], o1[~head] = tc[kt], tp0[kt], tp1[kt]
        return oc, o0, o1

    @classmethod
    def hold(cls, t, q):
        q = np.asarray(q, dtype=float)
        c = np.zeros((1, q.size, 6))
        c[0, :, 0] = q
        return cls([t], [t], c)

    @classmethod
    def stop_ramp(cls, t, p, v, duration):
        """From (p, v, 0) at t to rest at t + duration (StopTrajectoryBuilder): the end position is the
        midpoint of the quintic from (p, v, 0) to (p, -v, 0) over 2 * duration, where its velocity is 0."""
        p, v = np.asarray(p, dtype=float), np.asarray(v, dtype=float)
        z = np.zeros_like(p)
        mid = _eval(spline_coefficients(2.0 * duration, p, p, v, -v, z, z)[None], np.array([duration]))[0][0]
        return cls([t], [t + duration], spline_coefficients(duration, p, mid, v, z, z, z)[None])

    @property
    def start(self):
        return float(self.starts[0])

    @property
    def end(self):
        return float(self.ends[-1])

    def __len__(self):
        return self.starts.size

    def segment(self, k):
        return Segment(self.starts[k], self.ends[k], self._seg(k)[0])

    def find(self, t):
        """Index of the segment active at ``t``."""
        st = self.starts
        k = self._k
        m = st.size
        if k < m and st[k] <= t and (k + 1 == m or st[k + 1] > t):
            return k
        if k + 1 < m and st[k + 1] <= t and (k + 2 == m or st[k + 2] > t):
            self._k = k + 1
            return k + 1
        k = max(int(np.searchsorted(st, t, side="right")) - 1, 0)
        self._k = k
        return k

    def sample(self, t):
        """Desired (position, velocity, acceleration) at ``t`` (new arrays): the controller's rule, at rest
        outside the active segment's span."""
        k = self.find(t)
        c, _, p1 = self._seg(k)
        return _tr.sample_segment(self.starts[k], self.ends[k], c, p1, float(t))

    def sample_many(self, ts):
        """Vectorised ``sample``: (position, velocity, acceleration), each (len(ts), n)."""
        return _tr.sample_many(self.starts, self.ends, self._blocks, np.asarray(ts, dtype=float).reshape(-1))


# ---------------------------------------------------------------------------------------------- messages
@dataclass
class Prepared:
    """A checked trajectory in controller order, independent of the current state (``validate``).

    times: time_from_start (m,); pos (m, n) (NaN in joints the message does not name); vel, acc:
    (m, n) or None; ``given``: (n,) joints named; ``coefs``: (m - 1, n, 6) of the segments between
    consecutive points (only for the named joints); ``stamp``: header stamp (0 = next update).
    """
    joint_names: List[str]
    times: np.ndarray
    pos: np.ndarray
    vel: Optional[np.ndarray]
    acc: Optional[np.ndarray]
    given: np.ndarray
    perm: np.ndarray
    coefs: np.ndarray
    stamp: float = 0.0

    @property
    def n_points(self):
        return self.times.size

    @property
    def partial(self):
        return not bool(self.given.all())


def _check_joint_names(names, controller_joints, allow_partial):
    seen = set()
    for name in names:
        if name in seen:
            raise TrajectoryError(INVALID_JOINTS, f"joint_names: duplicate joint '{name}'")
        seen.add(name)
        if name not in controller_joints:
            raise TrajectoryError(INVALID_JOINTS, f"joint_names: unknown joint '{name}' (controller joints: "
                                                  f"{', '.join(controller_joints)})")
    if not names:
        raise TrajectoryError(INVALID_JOINTS, "joint_names is empty: name the controller joints "
                                              f"({', '.join(controller_joints)})")
    if not allow_partial and len(names) != len(controller_joints):
        missing = [j for j in controller_joints if j not in seen]
        raise TrajectoryError(INVALID_JOINTS, f"joint_names: missing joint(s) {', '.join(missing)} "
                                              "(allow_partial_joints_goal is false)")


#: points per numpy pass when a trajectory is checked and built: a 100 000-point goal is handled in slices
#: of ~1 ms, so the GIL is free between them and the physics loop (another thread) keeps its period
CHUNK = 4096


def _matrix(points, attr, n, names, optional):
    """(m, n) array of one field of every point (rows of NaN where an optional field is empty)."""
    rows = [getattr(p, attr) for p in points]
    lens = set(map(len, (r for r in rows if r is not None)))
    if None not in rows and lens == {n}:       # the common case: every point complete, one array op
        try:
            a = np.empty((len(rows), n))
            for i in range(0, len(rows), CHUNK):   # in slices: other threads run in between
                a[i:i + CHUNK] = rows[i:i + CHUNK]
        except (TypeError, ValueError):
            raise TrajectoryError(INVALID_GOAL, f"points[].{attr} is not numeric") from None
        bad = ~np.isfinite(a)
        if bad.any():
            k, j = (int(x) for x in np.argwhere(bad)[0])
            raise TrajectoryError(INVALID_GOAL, f"points[{k}].{attr}[{j}] ({names[j]}) is {a[k, j]!r}: "
                                                "values must be finite")
        return a
    empty = [r is None or len(r) == 0 for r in rows]
    if optional and all(empty):
        return None
    for k, r in enumerate(rows):
        if (r is None or len(r) == 0) and optional:
            continue
        if r is None or len(r) != n:
            raise TrajectoryError(INVALID_GOAL, f"points[{k}].{attr} has {0 if r is None else len(r)} values, "
                                                f"expected {n} (one per joint in joint_names)")
    try:
        a = np.full((len(rows), n), np.nan)
        for k, r in enumerate(rows):
            if not empty[k]:
                a[k] = r
    except (TypeError, ValueError):
        raise TrajectoryError(INVALID_GOAL, f"points[].{attr} is not numeric") from None
    bad = ~np.isfinite(a) & ~np.asarray(empty)[:, None]
    if bad.any():
        k, j = (int(x) for x in np.argwhere(bad)[0])
        raise TrajectoryError(INVALID_GOAL, f"points[{k}].{attr}[{j}] ({names[j]}) is {a[k, j]!r}: "
                                            "values must be finite")
    return a


def validate(traj, controller_joints, limits=None, allow_partial=False):
    """Check ``traj`` and return a ``Prepared`` trajectory in controller order, or raise TrajectoryError.

    Checks (ros_controllers' goalCB / initJointTrajectory plus agsim's limit checks): joint names
    known and unique, and all of the controller's unless ``allow_partial`` (INVALID_JOINTS, also for
    a trajectory without points); every point has one position per named joint, velocities and
    accelerations empty or one per joint; all values finite; time_from_start finite and strictly
    increasing (negative values are allowed: those points lie in the past and are dropped); positions
    within the limits and |velocity| within the velocity limits (INVALID_GOAL).
    """
    names = list(traj.joint_names)
    ctrl = list(controller_joints)
    n = len(ctrl)
    _check_joint_names(names, ctrl, allow_partial)
    idx = {j: i for i, j in enumerate(names)}
    perm = np.array([idx.get(j, -1) for j in ctrl], dtype=int)
    given = perm >= 0
    points = traj.points
    m = len(points)
    if m == 0:
        z = np.zeros((0, n))
        return Prepared(ctrl, np.zeros(0), z, None, None, given, perm, np.zeros((0, n, 6)), float(traj.stamp))
    try:
        times = np.fromiter((pt.time_from_start for pt in points), float, m)
    except (TypeError, ValueError):
        times = np.full(m, np.nan)
    if not np.isfinite(times).all():
        k = int(np.flatnonzero(~np.isfinite(times))[0])
        t = points[k].time_from_start
        if t is not None and isinstance(t, float) and math.isfinite(t):     # (a later entry failed to convert)
            k = next(i for i, pt in enumerate(points) if not isinstance(pt.time_from_start, (int, float))
                     or not math.isfinite(pt.time_from_start))
            t = points[k].time_from_start
        raise TrajectoryError(INVALID_GOAL, f"points[{k}].time_from_start is {t!r}: must be finite")
    if m > 1:
        d = np.diff(times)
        if not (d > 0.0).all():
            k = int(np.flatnonzero(~(d > 0.0))[0]) + 1
            raise TrajectoryError(INVALID_GOAL, f"points[{k}].time_from_start ({times[k]} s) is not after "
                                                f"points[{k - 1}] ({times[k - 1]} s): times must be strictly "
                                                "increasing")
    out = []
    for attr, optional in (("positions", False), ("velocities", True), ("accelerations", True)):
        a = _matrix(points, attr, len(names), names, optional)
        if a is not None:
            full = np.full((m, n), np.nan)
            full[:, given] = a[:, perm[given]]
            a = full
        out.append(a)
    pos, vel, acc = out
    if limits is not None:
        tol = limits.tolerance
        g = np.flatnonzero(given)
        bad = (pos[:, g] < limits.lower[g] - tol) | (pos[:, g] > limits.upper[g] + tol)
        if bad.any():
            k, jj = (int(x) for x in np.argwhere(bad)[0])
            i = int(g[jj])
            raise TrajectoryError(INVALID_GOAL, f"points[{k}].positions: {ctrl[i]} = {pos[k, i]:.6g} is outside its "
                                                f"limits [{limits.lower[i]:.6g}, {limits.upper[i]:.6g}]")
        if vel is not None:
            bad = np.abs(vel[:, g]) > limits.velocity[g] + tol
            if bad.any():
                k, jj = (int(x) for x in np.argwhere(bad)[0])
                i = int(g[jj])
                raise TrajectoryError(INVALID_GOAL, f"points[{k}].velocities: {ctrl[i]} = {vel[k, i]:.6g} exceeds "
                                                    f"its velocity limit {limits.velocity[i]:.6g}")
    coefs = _segment_coefs(times, pos, vel, acc, given)
    return Prepared(ctrl, times, pos, vel, acc, given, perm, coefs, float(traj.stamp))


def _rows_given(a, given):
    """(m,) bool: the point has this field (rows of an optional field are NaN where it is empty)."""
    return np.zeros(0, dtype=bool) if a is None else ~np.isnan(a[:, given]).any(axis=1)


def _segment_coefs(times, pos, vel, acc, given=None):
    """Coefficients of the segments between consecutive points; each segment is linear, cubic or quintic
    by what both of its points give (velocities; velocities and accelerations), as QuinticSplineSegment.
    Long trajectories are done in slices of CHUNK segments."""
    n = pos.shape[1]
    if times.size < 2:
        return np.zeros((0, n, 6))
    m = times.size - 1
    if m > CHUNK:
        out = np.empty((m, n, 6))
        for i in range(0, m, CHUNK):
            j = min(m, i + CHUNK) + 1
            out[i:j - 1] = _segment_coefs(times[i:j], pos[i:j], None if vel is None else vel[i:j],
                                          None if acc is None else acc[i:j], given)
        return out
    given = np.ones(n, dtype=bool) if given is None else given
    T, p0, p1 = np.diff(times), pos[:-1], pos[1:]
    out = _coefs(T, p0, p1)
    if vel is None:
        return out
    hv = _rows_given(vel, given)
    hv = hv[:-1] & hv[1:]
    v = np.nan_to_num(vel)
    if hv.any():
        out = np.where(hv[:, None, None], _coefs(T, p0, p1, v[:-1], v[1:]), out)
    if acc is not None:
        ha = _rows_given(acc, given)
        ha = hv & ha[:-1] & ha[1:]
        if ha.any():
            a = np.nan_to_num(acc)
            out = np.where(ha[:, None, None], _coefs(T, p0, p1, v[:-1], v[1:], a[:-1], a[1:]), out)
    return out


def from_arrays(joint_names, times, positions, velocities=None, accelerations=None, stamp=0.0, limits=None):
    """``validate`` of a plan given as arrays (columns in ``joint_names`` order)."""
    return validate(JointTrajectory.from_arrays(joint_names, times, positions, velocities, accelerations, stamp),
                    joint_names, limits)


def prepared(times, positions, velocities=None, accelerations=None, stamp=0.0):
    """A ``Prepared`` trajectory of every joint straight from arrays that are known to be finite with
    strictly increasing times (a checked plan: the validator's re-sampling), without the message round
    trip of ``from_arrays``; a velocity / acceleration array counts only when complete (no NaN)."""
    times = np.asarray(times, dtype=float)
    pos = np.asarray(positions, dtype=float)
    m, n = pos.shape
    vel = None if velocities is None else np.asarray(velocities, dtype=float)
    acc = None if vel is None or accelerations is None else np.asarray(accelerations, dtype=float)
    given = np.ones(n, dtype=bool)
    return Prepared([f"j{i}" for i in range(n)], times, pos, vel, acc, given, np.arange(n),
                    _segment_coefs(times, pos, vel, acc, given), float(stamp))


def build(current, now, prep, stamp=None):
    """New Trajectory from ``prep`` (``validate()``'s output) joined onto ``current`` at time ``now``.

    ``now`` is the time of the next update. Start = stamp, or ``now`` when the stamp is 0; points at
    or before ``now`` are dropped (their count is returned). Raises TrajectoryError
    (OLD_HEADER_TIMESTAMP) when every point is in the past. Segments of ``current`` active before
    the new start are kept; the bridge segment starts at max(start, now) from ``current``'s desired
    state there. Joints the trajectory does not name follow ``current`` (sampled at the new points).
    Returns (trajectory, bridge_start_time, end_time, dropped).
    """
    stamp = prep.stamp if stamp is None else stamp
    start = now if stamp == 0.0 else stamp
    abs_t = start + prep.times
    first = int(np.searchsorted(abs_t, now, side="right"))
    m = prep.n_points
    if first >= m:
        last = float(abs_t[-1]) if m else now
        raise TrajectoryError(OLD_HEADER_TIMESTAMP, f"all {m} trajectory point(s) occur before the current time; "
                                                    f"the last one is {now - last:.3f} s in the past "
                                                    "(header.stamp + time_from_start)")
    pos, vel, acc, coefs = prep.pos[first:], prep.vel, prep.acc, prep.coefs[first:]
    vel = None if vel is None else vel[first:]
    acc = None if acc is None else acc[first:]
    if prep.partial:   # joints not named keep following the current trajectory
        miss = ~prep.given
        cp, cv, ca = current.sample_many(abs_t[first:])
        pos = pos.copy()
        pos[:, miss] = cp[:, miss]
        if vel is not None:
            vel = vel.copy()
            vel[:, miss] = cv[:, miss]
        if acc is not None:
            acc = acc.copy()
            acc[:, miss] = ca[:, miss]
        coefs = _segment_coefs(abs_t[first:], pos, vel, acc)
    bridge_time = max(start, now)
    k = current.find(now)
    keep = np.arange(k, k + int(np.count_nonzero(current.starts[k:] < bridge_time)))
    p0, v0, a0 = (x.copy() for x in current.sample(bridge_time))
    t_first = float(abs_t[first])
    v1 = None if vel is None or np.isnan(vel[0]).any() else vel[:1]
    a1 = None if v1 is None or acc is None or np.isnan(acc[0]).any() else acc[:1]
    bridge = _coefs(np.array([t_first - bridge_time]), p0[None], pos[:1], v0[None], v1, a0[None], a1)
    starts = np.concatenate([current.starts[keep], [bridge_time], abs_t[first:-1]])
    ends = np.concatenate([current.ends[keep], [t_first], abs_t[first + 1:]])
    kc, _, kp1 = current.take(keep)
    head = np.concatenate([kc, bridge])
    head_p1 = np.concatenate([kp1, pos[:1]])
    # the new segments are referenced, not copied: their end positions are the points' positions
    return (Trajectory(starts, ends, head, head_p1, (coefs, pos[1:])), bridge_time, float(abs_t[-1]), first)


# ---- exact extrema of spline segments (used by agsim_aico.timing) ---------------------------------
def segment_extrema(coefs, durations, derivative=0):
    """Exact (min, max) over each segment of the ``derivative``-th derivative (0 position, 1 velocity,
    2 acceleration, 3 jerk) of the polynomials ``coefs`` (K, n, 6) (spline_coefficients of K segments) over
    [0, durations[k]]: the endpoints and the real roots inside of the next derivative
    (segment_extrema.hpp, eqs. E1-E3). Returns two (K, n) arrays."""
    return _tr.extrema(coefs, np.asarray(durations, dtype=float).reshape(-1), int(derivative))
