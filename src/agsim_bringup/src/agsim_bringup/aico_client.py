"""Client of the AICO node's plan services (agsim_msgs/PlanReach, agsim_msgs/PlanTracking), found by type."""
import numpy as np

from agsim_bringup import ros_io
from agsim_bringup.plan import Plan

REACH, TRACK = "agsim_msgs/PlanReach", "agsim_msgs/PlanTracking"


class NotSupported(Exception):
    """The node's services cannot express this problem (the caller falls back to the library)."""


def request(exp, start=None):
    """The node's request (agsim_msgs/PlanReach or PlanTracking) for catalogue experiment ``exp`` from
    ``start`` (default: the experiment's start); not executed by the node."""
    from geometry_msgs.msg import Point
    if exp.kind == "reach":
        from agsim_msgs.srv import PlanReachRequest as Req
    else:
        from agsim_msgs.srv import PlanTrackingRequest as Req
    start = exp.start if start is None else start
    req = Req()
    req.h = float(exp.h)
    req.H_diag = [] if exp.H is None else [float(v) for v in exp.H]
    req.start = [float(v) for v in start]
    req.execute = False
    req.per_step = True   # the catalogue's weights are the thesis' per-step ones (5.1.3)
    if exp.kind == "reach":
        req.goal = Point(x=float(exp.goal[0]), y=float(exp.goal[1]), z=float(exp.goal[2]))
        req.T = int(exp.T)
        req.rho_path = float(exp.rho_path)
        req.rho_final = float(exp.rho_final)
    else:
        req.reference = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in exp.reference]
        req.rho = float(exp.rho_track)
    return req


def plan(services, exp, joint_names, start):
    """Plan ``exp`` with the AICO node (not executed by the node: the demo executes and records it)."""
    t = REACH if exp.kind == "reach" else TRACK
    if t not in services:
        raise NotSupported(f"no {t} service among {sorted(services)}")
    res, wall = ros_io.call_service(services[t], t, request(exp, start))
    if not res.success and not len(res.trajectory.points):
        raise RuntimeError(f"AICO node: {res.status}: {res.message}")
    tt, q, qd, qdd = ros_io.trajectory_in_order(res.trajectory, joint_names)
    p = Plan("aico", f"aico_node {services[t]}", list(joint_names), tt, q, qd, qdd, wall, float(res.solve_time), [],
             float(res.cost), res.status == "converged", f"{res.status} ({res.message}); sweeps {res.sweeps}")
    p.extras = {"sweeps": int(res.sweeps), "node_success": bool(res.success)}
    if exp.kind == "reach":
        p.extras["node_final_ee_error"] = float(res.final_ee_error)
    else:
        p.extras["node_rms_tracking_error"] = float(res.rms_tracking_error)
        p.extras["node_max_tracking_error"] = float(res.max_tracking_error)
    if not np.all(np.isfinite(p.q)):
        raise RuntimeError("AICO node returned a non-finite trajectory")
    return p
