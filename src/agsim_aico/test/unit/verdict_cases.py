"""The population of plans of the one-verdict property test (issue 19), ROS-free; shared by the unit test
(test_one_verdict.py) and the rostest (test_one_verdict_node). Each case: (name, start q0, times, X, V, A,
obstacles as agsim_motion.obstacles.Obstacle, the one type). Kinds:
- "aico": plan_reach's plans (the node's planner), from the thesis start and from random starts;
- "spline": random smooth joint paths timed by agsim_aico.timing.retime_for_robot;
- "raw": random waypoints with finite-difference velocities and no accelerations (some over the limits);
- "perturbed": copies of the above made faster (time scaled by 0.5-0.9: accelerations over), shifted past a
  position limit, with a jump, started away from q0, or timed by the first landing's trapezoid ramp
  (A[0] != 0: PASS from its first point, FAIL from the robot's start);
- "obstacle": random joint-space paths with a box (a long thin one) or a cylinder on the path's mid end-effector
  position (collision) or above it, axis-aligned or rotated (``ROTATED``): the collision world sees any pose.
"""
import numpy as np

from agsim_aico import timing

#: the obstacles' orientations besides the identity: quaternions (x, y, z, w), 45 deg about z and about x
ROTATED = [(0.0, 0.0, np.sin(np.pi / 8), np.cos(np.pi / 8)), (np.sin(np.pi / 8), 0.0, 0.0, np.cos(np.pi / 8))]


def _start(robot):
    return np.asarray(robot.config.named_states["thesis_start"], float)


def aico_cases(robot, count, seed=11):
    from agsim_aico import population as pop
    from agsim_aico.planner import plan_reach
    goals, _ = pop.goals(robot, seed, count, box=pop.BOX_DEEP, z_below=(pop.TANK_RIM_Z, 0.25))
    starts = pop.sample_configurations(robot, np.random.default_rng(seed + 1), count, pop.BOX_DEEP)
    out = []
    for i, g in enumerate(goals):
        q0 = _start(robot) if i % 2 == 0 else starts[i]
        p = plan_reach(robot, g, q0=q0)
        out.append((f"aico{i}", q0, p.times, p.positions, p.velocities, p.accelerations, [], p))
    return out


def _random_path(robot, rng, q0, points):
    lo, hi = np.asarray(robot.lower, float), np.asarray(robot.upper, float)
    span = hi - lo
    target = np.clip(q0 + rng.uniform(-0.15, 0.15, robot.n) * span, lo + 0.02 * span, hi - 0.02 * span)
    s = np.linspace(0.0, 1.0, points)[:, None]
    wiggle = np.sin(np.pi * s) * rng.uniform(-0.03, 0.03, robot.n) * span
    return np.clip(q0 + s * (target - q0) + wiggle, lo, hi)


def spline_cases(robot, rng, count):
    out = []
    for i in range(count):
        q0 = _start(robot) if i % 2 == 0 else _free(robot, rng)
        X = _random_path(robot, rng, q0, int(rng.integers(8, 25)))
        t, V, A = timing.retime_for_robot(robot, X, float(rng.uniform(0.1, 0.3)))
        out.append((f"spline{i}", q0, t, X, V, A, [], None))
    return out


def raw_cases(robot, rng, count):
    out = []
    for i in range(count):
        q0 = _start(robot) if i % 2 == 0 else _free(robot, rng)
        X = _random_path(robot, rng, q0, int(rng.integers(3, 12)))
        t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.1, 0.6, len(X) - 1))])
        V = np.gradient(X, t, axis=0)
        V[0] = V[-1] = 0.0
        out.append((f"raw{i}", q0, t, X, V, None, [], None))
    return out


def perturbed_cases(robot, rng, base, count):
    lo, hi = np.asarray(robot.lower, float), np.asarray(robot.upper, float)
    out = []
    for i in range(count):
        name, q0, t, X, V, A, obs, _ = base[i % len(base)]
        kind = i % 5
        X, V = X.copy(), V.copy()
        A = None if A is None else A.copy()
        if kind == 0:                                   # faster: accelerations and velocities over the limits
            k = float(rng.uniform(0.4, 0.9))
            t, V, A = t * k, V / k, None if A is None else A / k ** 2
        elif kind == 1:                                 # past a position limit
            j = int(rng.integers(robot.n))
            X[len(X) // 2:, j] = np.minimum(X[len(X) // 2:, j] + 0.05 * (hi[j] - lo[j]), hi[j] + 0.01)
        elif kind == 2:                                 # a jump between two points
            j = int(rng.integers(robot.n))
            X[len(X) // 2, j] += 1.2 * np.sign(0.5 * (lo[j] + hi[j]) - X[len(X) // 2, j])
            X[:, j] = np.clip(X[:, j], lo[j], hi[j])
        elif kind == 3:                                 # the first point away from the robot's start
            q0 = q0.copy()
            q0[int(rng.integers(robot.n))] += 0.01
        else:                                           # the first landing's trapezoid timing (A[0] != 0)
            t, V, A = trapezoid_retime(robot, X, 0.1)
        out.append((f"{name}-perturbed{kind}", q0, t, X, V, A, obs, None))
    return out


def trapezoid_retime(robot, X, h):
    """The first landing's trapezoid timing (A[0] != 0), kept only as the baseline of bench/bench_timing.py."""
    import importlib.util
    import os
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, os.pardir, "bench", "bench_timing.py")
    spec = importlib.util.spec_from_file_location("agsim_aico_bench_timing", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.trapezoid_retime(robot, X, h)


def _free(robot, rng):
    from agsim_aico import population as pop
    return pop.sample_configurations(robot, rng, 1, pop.BOX_OVER)[0]


def obstacle_cases(robot, rng, count):
    from agsim_motion.obstacles import Obstacle
    poses = [(0.0, 0.0, 0.0, 1.0)] + ROTATED
    out = []
    for i in range(count):
        q0 = _start(robot) if i % 2 == 0 else _free(robot, rng)
        X = _random_path(robot, rng, q0, 12)
        t, V, A = timing.retime_for_robot(robot, X, 0.2)
        mid = np.asarray(robot.fk(X[len(X) // 2]), float)
        offset = np.zeros(3) if i % 3 else np.array([0.0, 0.0, 0.6])   # on the path, or above the tool
        c = tuple(float(x) for x in mid + offset)
        quat = poses[i % len(poses)]
        obs = (Obstacle("box", (0.4, 0.04, 0.1), c, quat, f"box{i}") if i % 2 == 0
               else Obstacle("cylinder", (0.3, 0.05), c, quat, f"cyl{i}"))
        rot = "-rotated" if obs.rotated else ""
        out.append((f"obstacle{i}-{obs.kind}{rot}", q0, t, X, V, A, [obs], None))
    return out


def population(robot, seed=19, aico=20, splines=40, raw=40, perturbed=70, obstacles=30):
    """The 200 cases (default counts): AICO reaches, random splines, raw plans, perturbed copies, obstacles."""
    rng = np.random.default_rng(seed)
    a = aico_cases(robot, aico) if aico else []
    s = spline_cases(robot, rng, splines)
    r = raw_cases(robot, rng, raw)
    p = perturbed_cases(robot, rng, a + s + r, perturbed)
    return a + s + r + p + obstacle_cases(robot, rng, obstacles)


def obstacle_spec(o):
    """The CLI's --obstacle text (agsim_motion.obstacles.SYNTAX) of an Obstacle."""
    size = (o.dimensions[1], o.dimensions[0]) if o.kind == "cylinder" else tuple(o.dimensions)  # r, length
    rot = ":quat=" + ",".join(repr(float(x)) for x in o.orientation) if o.rotated else ""
    return f"{o.kind}:" + ",".join(repr(float(x)) for x in tuple(o.position) + tuple(size)) + rot + f"@{o.name}"


def write_csv(path, joint_names, t, X, V, A):
    cols = ["time"] + list(joint_names) + [f"{j}.velocity" for j in joint_names]
    if A is not None:
        cols += [f"{j}.acceleration" for j in joint_names]
    with open(path, "w", encoding="utf-8") as f:
        f.write(",".join(cols) + "\n")
        for k in range(len(t)):
            row = [t[k], *X[k], *V[k]] + ([] if A is None else list(A[k]))
            f.write(",".join(repr(float(x)) for x in row) + "\n")


def to_msg(joint_names, t, X, V, A):
    """The plan as a trajectory_msgs/JointTrajectory (the node's form)."""
    import genpy
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    msg = JointTrajectory(joint_names=list(joint_names))
    for k in range(len(t)):
        p = JointTrajectoryPoint(positions=list(map(float, X[k])), velocities=list(map(float, V[k])),
                                 time_from_start=genpy.Duration.from_sec(float(t[k])))
        if A is not None:
            p.accelerations = list(map(float, A[k]))
        msg.points.append(p)
    return msg
