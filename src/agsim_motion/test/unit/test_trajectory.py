"""Sampling (closed-form spline values, boundary conditions), building and validation messages."""
import math

import numpy as np
import pytest

from agsim_motion import trajectory as tj
from agsim_motion.trajectory import JointTrajectory, Limits, Segment, Trajectory, TrajectoryError, TrajectoryPoint

NAMES = ["a", "b"]
LIM = Limits(np.array([-1.0, -2.0]), np.array([1.0, 2.0]), np.array([1.0, 2.0]))


def seg(t0, s0, t1, s1):
    return Segment.between(t0, tuple(None if x is None else np.asarray(x, float) for x in s0), t1,
                           tuple(None if x is None else np.asarray(x, float) for x in s1))


def test_linear_segment():
    s = seg(1.0, ([0.0, 1.0], None, None), 3.0, ([1.0, -1.0], None, None))
    p, v, a = s.sample(2.0)
    np.testing.assert_allclose(p, [0.5, 0.0])
    np.testing.assert_allclose(v, [0.5, -1.0])
    np.testing.assert_allclose(a, [0.0, 0.0])


def test_cubic_segment_boundaries_and_midpoint():
    p0, p1, v0, v1, T = 0.2, 1.0, 0.5, -0.3, 2.0
    s = seg(0.0, ([p0], [v0], None), T, ([p1], [v1], None))
    p, v, _ = s.sample(0.0)
    assert p[0] == pytest.approx(p0) and v[0] == pytest.approx(v0)
    p, v, _ = s.sample(T - 1e-9)
    assert p[0] == pytest.approx(p1, abs=1e-8) and v[0] == pytest.approx(v1, abs=1e-7)
    # Hermite midpoint: (p0 + p1)/2 + T (v0 - v1)/8
    p, _, _ = s.sample(T / 2)
    assert p[0] == pytest.approx((p0 + p1) / 2 + T * (v0 - v1) / 8)


def test_quintic_segment_boundaries():
    p0, v0, a0, p1, v1, a1, T = 0.1, 0.2, -1.0, 0.7, -0.4, 0.5, 1.5
    s = seg(2.0, ([p0], [v0], [a0]), 2.0 + T, ([p1], [v1], [a1]))
    p, v, a = s.sample(2.0)
    np.testing.assert_allclose([p[0], v[0], a[0]], [p0, v0, a0], atol=1e-12)
    p, v, a = s.sample(2.0 + T - 1e-9)
    np.testing.assert_allclose([p[0], v[0], a[0]], [p1, v1, a1], atol=1e-6)


def test_quintic_rest_to_rest_is_min_jerk():
    s = seg(0.0, ([0.0], [0.0], [0.0]), 2.0, ([1.0], [0.0], [0.0]))
    for t in (0.3, 1.0, 1.7):
        x = t / 2.0
        assert s.sample(t)[0][0] == pytest.approx(10 * x**3 - 15 * x**4 + 6 * x**5)


def test_outside_span_zero_velocity():
    s = seg(1.0, ([0.0], [1.0], None), 2.0, ([1.0], [1.0], None))
    p, v, a = s.sample(0.5)
    assert p[0] == 0.0 and v[0] == 0.0 and a[0] == 0.0
    p, v, a = s.sample(5.0)
    assert p[0] == pytest.approx(1.0) and v[0] == 0.0


def pts(*rows):
    return [TrajectoryPoint(*r) for r in rows]


def test_reorder_by_name():
    t = JointTrajectory(["b", "a"], pts((1.0, [0.5, 0.25], [0.1, 0.2])))
    prep = tj.validate(t, NAMES, LIM)
    np.testing.assert_allclose(prep.pos[0], [0.25, 0.5])
    np.testing.assert_allclose(prep.vel[0], [0.2, 0.1])


@pytest.mark.parametrize("names, points, code, words", [
    (["a", "c"], pts((1.0, [0, 0])), tj.INVALID_JOINTS, "unknown joint 'c'"),
    (["a", "a"], pts((1.0, [0, 0])), tj.INVALID_JOINTS, "duplicate joint 'a'"),
    (["a"], pts((1.0, [0])), tj.INVALID_JOINTS, "missing joint(s) b"),
    (["a"], [], tj.INVALID_JOINTS, "missing joint(s) b"),
    ([], [], tj.INVALID_JOINTS, "joint_names is empty"),
    (NAMES, pts((1.0, [])), tj.INVALID_GOAL, "points[0].positions has 0 values"),
    (NAMES, pts((1.0, [0.0])), tj.INVALID_GOAL, "points[0].positions has 1 values, expected 2"),
    (NAMES, pts((1.0, [0, 0], [0.0])), tj.INVALID_GOAL, "points[0].velocities has 1 values"),
    (NAMES, pts((1.0, [0, math.nan])), tj.INVALID_GOAL, "points[0].positions[1] (b) is nan"),
    (NAMES, pts((1.0, [0, 0], [math.inf, 0])), tj.INVALID_GOAL, "points[0].velocities[0] (a) is inf"),
    (NAMES, pts((1.0, [0, 0]), (1.0, [0, 0])), tj.INVALID_GOAL, "points[1].time_from_start (1.0 s) is not after"),
    (NAMES, pts((1.0, [0, 0]), (0.5, [0, 0])), tj.INVALID_GOAL, "strictly increasing"),
    (NAMES, pts((math.nan, [0, 0])), tj.INVALID_GOAL, "points[0].time_from_start is nan"),
    (NAMES, pts((1.0, [1.5, 0])), tj.INVALID_GOAL, "a = 1.5 is outside its limits [-1, 1]"),
    (NAMES, pts((1.0, [0, 0], [0, 2.5])), tj.INVALID_GOAL, "b = 2.5 exceeds its velocity limit 2"),
])
def test_validation_messages(names, points, code, words):
    with pytest.raises(TrajectoryError) as e:
        tj.validate(JointTrajectory(names, points), NAMES, LIM)
    assert e.value.code == code
    assert words in e.value.message


def valid(t):
    return tj.validate(t, NAMES, LIM)


def test_build_bridges_from_current_desired_state():
    cur = Trajectory.hold(0.0, np.array([0.0, 0.0]))
    t1 = JointTrajectory(NAMES, pts((2.0, [1.0, 1.0], [0.0, 0.0], [0.0, 0.0])))
    traj, bridge_t, end, dropped = tj.build(cur, 0.0, valid(t1), 0.0)
    assert (bridge_t, end, dropped) == (0.0, 2.0, 0)
    # bridge is quintic from rest at 0 to rest at 1 over 2 s: midpoint 0.5 with max velocity 15/16
    p, v, _ = traj.sample(1.0)
    np.testing.assert_allclose(p, [0.5, 0.5])
    np.testing.assert_allclose(v, [15.0 / 16.0, 15.0 / 16.0])
    # a new trajectory at t = 1 starts from the current desired state (continuous position, velocity)
    t2 = JointTrajectory(NAMES, pts((1.0, [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])))
    new, bridge_t, end, _ = tj.build(traj, 1.0, valid(t2), 0.0)
    assert bridge_t == 1.0 and end == 2.0
    p, v, _ = new.sample(1.0)
    np.testing.assert_allclose(p, [0.5, 0.5])
    np.testing.assert_allclose(v, [15.0 / 16.0] * 2)


def test_future_stamp_keeps_current_until_start_and_past_points_dropped():
    cur = Trajectory.hold(0.0, np.array([0.2, 0.2]))
    t = JointTrajectory(NAMES, pts((0.5, [0.0, 0.0]), (1.0, [1.0, 1.0])), stamp=3.0)
    traj, bridge_t, end, dropped = tj.build(cur, 1.0, valid(t), t.stamp)
    assert bridge_t == 3.0 and end == 4.0 and dropped == 0
    np.testing.assert_allclose(traj.sample(2.0)[0], [0.2, 0.2])   # still holding
    np.testing.assert_allclose(traj.sample(3.5)[0], [0.0, 0.0])   # first point reached
    np.testing.assert_allclose(traj.sample(4.5)[0], [1.0, 1.0])   # holds the last point
    # stamp in the past: points before now are dropped
    t = JointTrajectory(NAMES, pts((0.5, [0.0, 0.0]), (2.0, [1.0, 1.0])), stamp=0.5)
    traj, bridge_t, end, dropped = tj.build(cur, 1.5, valid(t), t.stamp)
    assert dropped == 1 and bridge_t == 1.5 and end == 2.5
    with pytest.raises(TrajectoryError) as e:
        tj.build(cur, 10.0, valid(t), t.stamp)
    assert e.value.code == tj.OLD_HEADER_TIMESTAMP and "in the past" in e.value.message


def test_first_point_at_zero_is_dropped_so_desired_is_continuous():
    cur = Trajectory.hold(0.0, np.array([0.2, -0.1]))
    t = JointTrajectory(NAMES, pts((0.0, [0.9, 0.9], [0, 0], [0, 0]), (1.0, [0.5, 0.5], [0, 0], [0, 0])))
    traj, bridge_t, end, dropped = tj.build(cur, 3.0, valid(t))
    assert dropped == 1 and bridge_t == 3.0 and end == 4.0
    np.testing.assert_allclose(traj.sample(3.0)[0], [0.2, -0.1])      # no jump to the dropped point
    np.testing.assert_allclose(traj.sample(4.0)[0], [0.5, 0.5])


def test_negative_time_from_start_lies_in_the_past():
    cur = Trajectory.hold(0.0, np.zeros(2))
    t = JointTrajectory(NAMES, pts((-0.5, [0.9, 0.9]), (-0.1, [0.8, 0.8]), (1.0, [0.5, 0.5])))
    traj, bridge_t, end, dropped = tj.build(cur, 2.0, valid(t))
    assert dropped == 2 and end == 3.0
    np.testing.assert_allclose(traj.sample(2.5)[0], [0.25, 0.25])    # linear bridge from the hold
    with pytest.raises(TrajectoryError) as e:
        tj.build(cur, 2.0, valid(JointTrajectory(NAMES, pts((-1.0, [0, 0]), (0.0, [0, 0])))))
    assert e.value.code == tj.OLD_HEADER_TIMESTAMP


def test_stop_ramp_reaches_rest_with_continuous_velocity():
    p, v, T = np.array([0.0, 1.0]), np.array([0.8, -0.4]), 0.5
    r = Trajectory.stop_ramp(2.0, p, v, T)
    q0, v0, a0 = r.sample(2.0)
    np.testing.assert_allclose(q0, p)
    np.testing.assert_allclose(v0, v)
    np.testing.assert_allclose(a0, 0.0, atol=1e-12)
    q1, v1, _ = r.sample(2.0 + T - 1e-9)
    np.testing.assert_allclose(v1, 0.0, atol=1e-6)
    # closed form of the peer's construction: the midpoint of (p, v) -> (p, -v) over 2T is p + 5 v T / 8
    np.testing.assert_allclose(q1, p + 5.0 * v * T / 8.0, atol=1e-9)
    ts = np.linspace(2.0, 2.0 + T, 200)
    vel = r.sample_many(ts)[1]
    assert (np.sign(vel[:-1]) * np.sign(v) >= 0).all()               # decelerates without reversing


def test_sample_many_matches_sample():
    t = JointTrajectory(NAMES, pts((0.5, [0.1, 0.2], [0.3, 0], [0, 1]), (1.2, [0.4, -0.2], [0, 0.1], [0, 0]),
                                   (2.0, [0.0, 0.0], [0, 0], [0, 0])))
    traj, _, _, _ = tj.build(Trajectory.hold(0.0, np.zeros(2)), 0.0, valid(t))
    ts = np.array([-1.0, 0.0, 0.25, 0.5, 0.9, 1.2, 1.7, 2.0, 3.0])
    P, V, A = traj.sample_many(ts)
    for k, x in enumerate(ts):
        p, v, a = traj.sample(x)
        np.testing.assert_allclose(P[k], p, atol=1e-12)
        np.testing.assert_allclose(V[k], v, atol=1e-12)
        np.testing.assert_allclose(A[k], a, atol=1e-12)


def test_partial_joints_follow_the_current_trajectory():
    cur = Trajectory.hold(0.0, np.array([0.3, 0.7]))
    prep = tj.validate(JointTrajectory(["b"], pts((1.0, [0.1]), (2.0, [0.2]))), NAMES, LIM, allow_partial=True)
    assert prep.partial
    traj, _, end, _ = tj.build(cur, 0.0, prep)
    for x in (0.5, 1.5, 2.5):
        assert traj.sample(x)[0][0] == pytest.approx(0.3)
    assert traj.sample(1.5)[0][1] == pytest.approx(0.15)


def test_large_trajectory_is_checked_and_joined_exactly():
    m = 100_000
    times = np.linspace(0.001, 100.0, m)
    P = np.column_stack([0.5 * np.sin(times), 0.5 * np.cos(times)])
    V = np.column_stack([0.5 * np.cos(times), -0.5 * np.sin(times)])
    prep = tj.from_arrays(NAMES, times, P, V, limits=LIM)
    assert prep.coefs.shape == (m - 1, 2, 6)
    traj, _, end, dropped = tj.build(Trajectory.hold(0.0, P[0]), 0.0, prep)
    assert dropped == 0 and end == pytest.approx(100.0) and len(traj) == m
    for k in (1, 777, 54321, m - 1):
        np.testing.assert_allclose(traj.sample(times[k])[0], P[k], atol=1e-9)


def test_sliced_checking_equals_one_pass(monkeypatch):
    """Long trajectories are converted and their segments built in slices of tj.CHUNK points (so the
    physics thread runs in between): the result equals one pass, across slice borders and mixed segment
    kinds (linear, cubic, quintic: some points give no velocities or accelerations)."""
    rng = np.random.default_rng(3)
    m = 50
    times = np.cumsum(rng.uniform(0.05, 0.2, m))
    pts = []
    for k in range(m):
        kind = k % 3
        pts.append(TrajectoryPoint(float(times[k]), list(rng.uniform(-0.5, 0.5, 2)),
                                   None if kind == 0 else list(rng.uniform(-0.5, 0.5, 2)),
                                   None if kind < 2 else list(rng.uniform(-0.5, 0.5, 2))))
    traj = JointTrajectory(NAMES, pts)
    monkeypatch.setattr(tj, "CHUNK", 10 ** 9)
    one = tj.validate(traj, NAMES, LIM)
    monkeypatch.setattr(tj, "CHUNK", 7)
    sliced = tj.validate(traj, NAMES, LIM)
    np.testing.assert_array_equal(sliced.coefs, one.coefs)
    np.testing.assert_array_equal(sliced.pos, one.pos)
    np.testing.assert_array_equal(np.nan_to_num(sliced.vel, nan=9.0), np.nan_to_num(one.vel, nan=9.0))
