"""ROS-free checks of planning requests (used by the rospy node): each returns an error message or None."""
import numpy as np

from agsim_aico.kinematics import ChainKinematics

ARM_REACH = 0.36 + 0.36 + 0.36 + 0.155  # SIA10D: link lengths from joint_s to the flange (m)


def finite_vector(name, values, n=None, positive=False):
    v = np.asarray(values, float).ravel()
    if n is not None and v.size != n:
        return f"{name}: expected {n} values, got {v.size}"
    if not np.all(np.isfinite(v)):
        return f"{name}: values must be finite, got {v.tolist()}"
    if positive and np.any(v <= 0):
        return f"{name}: values must be > 0, got {v.tolist()}"
    return None


def workspace_distance(robot, p):
    """Distance (m) of point p beyond what the arm can reach from any gantry position (0 if within reach)."""
    kin = ChainKinematics(robot.chain)
    s_index = kin.names.index("xystagelink_s")
    q = np.array(robot.config.named_states["thesis_start"], float)
    corners = []
    for x in (robot.lower[0], robot.upper[0]):
        for y in (robot.lower[1], robot.upper[1]):
            qc = q.copy()
            qc[0], qc[1] = x, y
            corners.append(qc)
    P, _ = kin.points_jac(np.array(corners), [s_index])
    P = P[:, 0]
    lo, hi = P.min(0), P.max(0)
    d = np.linalg.norm(np.maximum(0, np.maximum(lo - p, p - hi)))
    return float(max(0.0, d - ARM_REACH))


def joint_start_error(robot, q):
    err = finite_vector("start", q, robot.n)
    if err:
        return err
    q = np.asarray(q, float)
    if np.any(q < robot.lower - 1e-6) or np.any(q > robot.upper + 1e-6):
        bad = [robot.joint_names[i] for i in np.where((q < robot.lower - 1e-6) | (q > robot.upper + 1e-6))[0]]
        return f"start: joints {bad} outside their limits"
    return None
