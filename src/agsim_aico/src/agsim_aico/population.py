"""Random reachable goals for the population benchmark and tests (issue 11).

A goal is the end-effector position (FK) of a random in-limit, collision-free configuration (its
witness): so a configuration that reaches it exists. Boxes are in world coordinates (m).
"""
import numpy as np

#: the issue's box over the tank, and the same with z down to 1.15 m (into the water below the rim)
BOX_OVER = ((0.2, 3.5), (-2.6, -1.5), (1.35, 1.9))
BOX_DEEP = ((0.2, 3.5), (-2.6, -1.5), (1.15, 1.9))
TANK_RIM_Z = 1.286


def collision_checker(robot, clearance=0.0):
    """The validator's collision world of the robot (agsim_motion.world, allowed pairs from the config, no
    padding): ``check(q)`` lists the pairs closer than ``clearance``."""
    import functools
    import types
    from agsim_motion.world import world_for_model
    world = world_for_model(robot, padding=0.0)
    return types.SimpleNamespace(check=functools.partial(world.check, clearance=clearance))


def sample_configurations(robot, rng, count, box=BOX_OVER, checker=None, z_below=None, max_tries=200000):
    """``count`` collision-free in-limit configurations whose EE lies in ``box`` ((lo, hi) per axis).

    ``z_below``: (z, fraction): at least this fraction of them has the EE below z (drawn first).
    """
    checker = checker or collision_checker(robot)
    lo, hi = np.asarray(robot.lower, float), np.asarray(robot.upper, float)
    b = np.asarray(box, float)
    need_low = 0 if z_below is None else int(np.ceil(z_below[1] * count))
    out = []
    for _ in range(max_tries):
        if len(out) >= count:
            break
        q = rng.uniform(lo, hi)
        p = np.asarray(robot.fk(q), float)
        if np.any(p < b[:, 0]) or np.any(p > b[:, 1]):
            continue
        if len(out) < need_low and p[2] >= z_below[0]:
            continue
        if checker.check(q):
            continue
        out.append(q)
    if len(out) < count:
        raise RuntimeError(f"only {len(out)} of {count} configurations found in {max_tries} draws")
    return np.array(out)


def goals(robot, seed, count, box=BOX_OVER, z_below=None, checker=None):
    """(goals (count, 3), witnesses (count, n)) drawn with ``seed``."""
    Q = sample_configurations(robot, np.random.default_rng(seed), count, box, checker, z_below)
    return np.array([robot.fk(q) for q in Q], float), Q
