"""Reach planning as aico_node offers it, ROS-free: solve, restart from IK seeds when the cold start
ends in a local minimum, retime, and judge the plan (success = reached within tolerance and every
limit respected).

>>> plan = plan_reach(robot, goal)                 # physical-unit costs (arm.reach)
>>> plan.success, plan.status, plan.message, plan.final_ee_error
>>> plan.times, plan.positions, plan.velocities, plan.accelerations   # the JointTrajectory to send

Restarts: AICO is a local method. From the thesis start (joint_s on its upper limit) a goal low in the
tank can need joint_s on the other side, and the cold solve settles with the limit blocking it. Then
AICO is warm-started from straight joint-space paths to inverse-kinematics solutions of the goal
(damped least squares projected onto the limits, from fixed seeds), like a sampling planner's seed,
and the best plan that reaches is kept.
"""
import time
from dataclasses import dataclass, field

import numpy as np

from agsim_aico import arm
from agsim_aico.defaults import ARM_OPTIONS
from agsim_aico.requests import REACH_TOLERANCE, judge_plan
from agsim_aico.solver import AICO, solve_hard
from agsim_aico.timing import retime_for_robot

#: solver options of the user-facing planner: the production defaults (agsim_aico.defaults), and alpha
#: recovers after a good sweep (with obstacles a few rising sweeps would otherwise leave alpha too small)
OPTIONS = dict(ARM_OPTIONS, alpha_recovery=1.5)
RESTARTS = 8
IK_SEED = 0


@dataclass
class ReachPlan:
    """A judged plan: ``success`` iff reached within ``tolerance`` and every limit respected."""

    success: bool
    status: str
    message: str
    final_ee_error: float
    result: object = None
    times: np.ndarray = None
    positions: np.ndarray = None
    velocities: np.ndarray = None
    accelerations: np.ndarray = None
    attempts: int = 0
    sweeps: int = 0                 # over all attempts
    solve_time: float = 0.0         # s, over all attempts, retiming and checks included
    checks: dict = field(default_factory=dict)


def ik(robot, goal, q_seed, iterations=100, damping=1e-2, tol=1e-5):
    """Position IK of the robot model (agsim_description.RobotModel.ik: damped least squares within the
    joint limits); (q, error)."""
    return robot.ik(goal, q_seed, iterations=iterations, damping=damping, tol=tol)


def ik_seeds(robot, goal, q0, count, seed=IK_SEED):
    """Up to ``count`` IK solutions of ``goal`` (within 1 mm) from fixed random seeds, nearest to q0 first."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(4 * count):
        start = rng.uniform(robot.lower, robot.upper)  # not q0: its IK solution is the cold start's basin
        q, e = ik(robot, goal, start)
        if e < 1e-3:
            out.append(q)
        if len(out) >= count:
            break
    return sorted(out, key=lambda q: float(np.linalg.norm(q - q0)))


def plan_reach(robot, goal, q0=None, duration=arm.T_DEFAULT * arm.H_STEP_DEFAULT, h=arm.H_STEP_DEFAULT, H=None,
               path_weight=arm.PATH_WEIGHT, goal_weight=arm.GOAL_WEIGHT, tolerance=REACH_TOLERANCE,
               time_budget=None, restarts=RESTARTS, validate=True, problem=None, obstacles=(),
               clearance=arm.CLEARANCE, **options):
    """Plan a reach (``arm.reach``, or a given ``problem``), restart from IK seeds if needed, retime, judge.

    ``obstacles`` (agsim_aico.obstacles.Obstacle): the arm's links keep ``clearance`` (m) from them, a
    hard requirement (solver.solve_hard raises the collision precision until it holds; a plan that
    still enters the margin is not_converged, reason collision)."""
    t0 = time.perf_counter()
    goal = np.asarray(goal, float)
    obstacles = list(obstacles)
    prob = problem or arm.reach(robot, goal, duration, h, H=H, path_weight=path_weight, goal_weight=goal_weight,
                                q0=q0, obstacles=obstacles, clearance=clearance)
    opts = {**OPTIONS, **options}
    hard = "collision" in [c.name for c in prob.constraints]

    def remaining():
        return None if time_budget is None else max(1e-3, time_budget - (time.perf_counter() - t0))

    def run(init=None):
        if hard:
            prob.arm_collision.eps = clearance + arm.COLLISION_BUFFER  # each attempt starts from the builder's

            def inflate(p, shortfall):
                p.arm_collision.eps += 1.5 * shortfall
            return solve_hard(prob, "collision", inflate, init=init, **opts, time_budget=remaining())
        return AICO(prob, **opts, time_budget=remaining()).solve(init)

    def err(res):
        return float(np.linalg.norm(np.asarray(robot.fk(res.trajectory[-1])) - goal))

    res = run()
    best, attempts, sweeps = res, 1, res.sweeps
    if err(res) > tolerance or not res.converged:
        for q in ik_seeds(robot, goal, prob.x0, restarts):
            if time_budget is not None and time.perf_counter() - t0 > time_budget:
                break
            init = np.linspace(prob.x0, q, prob.T + 1)
            r = run(init)
            attempts, sweeps = attempts + 1, sweeps + r.sweeps
            if (err(r) <= tolerance, r.converged, -r.cost) > (err(best) <= tolerance, best.converged, -best.cost):
                best = r
            if err(best) <= tolerance and best.converged:
                break
    X = best.trajectory
    t, V, A = retime_for_robot(robot, X, prob.model.h)
    success, status, message, checks = judge_plan(robot, best, goal, t, X, V, A, tolerance, validate=validate,
                                                  obstacles=list(obstacles), start=prob.x0)   # the one type, any pose
    if hard:
        checks["clearance"] = float(np.min(prob.arm_collision.distances(X)))
    if attempts > 1:
        message += f"; {attempts} attempts (cold start, then warm starts from IK seeds)"
    return ReachPlan(success, status, message, err(best), best, t, X, V, A, attempts, sweeps,
                     time.perf_counter() - t0, checks)
