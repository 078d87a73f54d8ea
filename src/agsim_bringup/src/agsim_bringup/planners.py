"""The demo's two planning clients: AICO (aico_node's services, the library in-process as a fallback) and
RRT (the planning node's PlanToPosition / PlanCartesianPath). Both return a Plan (agsim_bringup.plan)."""

from agsim_bringup import aico_client, ros_io
from agsim_bringup.plan import Plan, aico_library_plan


class AicoPlanner:
    def __init__(self, stack, robot, log):
        self.stack, self.robot, self.log = stack, robot, log

    def plan(self, exp):
        """The node's plan of ``exp`` (from the catalogue's start); without the node (or where its
        services cannot express the problem) the same problem with the library, never with obstacles
        (the library does not see the node's world)."""
        note = None
        services = self.stack.aico_srv
        if services:
            try:
                p = aico_client.plan(services, exp, self.stack.names, exp.start)
                if exp.obstacles and not p.extras.get("node_success"):   # never execute a plan judged unsafe
                    raise RuntimeError(f"AICO node: {p.status}")
                # the service returns no cost history: the same problem in-process (not with obstacles: not the same)
                if not p.cost_history and not exp.obstacles:
                    try:
                        lib = aico_library_plan(exp, self.robot)
                        p.cost_history = lib.cost_history
                        p.extras["cost_history_source"] = lib.source
                    except Exception as e:   # noqa: BLE001
                        p.extras["cost_history_source"] = f"none ({e})"
                return p
            except aico_client.NotSupported as e:
                note = f"AICO node cannot take this problem ({e})"
            except RuntimeError as e:
                note = f"AICO node failed ({e})"
            if exp.obstacles:   # the in-process fallback does not see the node's world
                raise RuntimeError(note)
            self.log(f"  {note}; using the agsim_aico library in-process")
        p = aico_library_plan(exp, self.robot)
        if note:
            p.extras["node_error"] = note
        return p


class RrtPlanner:
    def __init__(self, stack, planner="RRTConnect", seed=7, allowed_time=5.0):
        self.stack, self.planner, self.seed, self.allowed_time = stack, planner, int(seed), float(allowed_time)

    def plan(self, exp, raw=False):
        """RRT through the planning node; ``raw``: the planner's path without simplification (the feasible path)."""
        t = "agsim_msgs/PlanToPosition" if exp.kind == "reach" else "agsim_msgs/PlanCartesianPath"
        services = self.stack.planning
        if t not in services:
            raise RuntimeError(f"no {t} service (planning_node missing)")
        names = self.stack.names
        _, Req = ros_io.service_proxy(services[t], t)
        req = Req()
        req.start_state = ros_io.joint_state_msg(names, exp.start)
        req.planner = self.planner
        req.allowed_planning_time = self.allowed_time
        req.seed = self.seed
        req.skip_simplification = bool(raw)
        if exp.kind == "reach":
            req.goal_position.x, req.goal_position.y, req.goal_position.z = (float(v) for v in exp.goal)
        else:
            from geometry_msgs.msg import Point
            req.waypoints = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in exp.reference[1:]]
            req.eef_step = 0.01
            req.min_fraction = 0.9
        res, wall = ros_io.call_service(services[t], t, req)
        if not res.success:
            raise RuntimeError(f"RRT planning failed: {res.message}")
        label = f"planning_node {services[t]} ({req.planner}{', not simplified' if raw else ''})"
        plan = Plan("rrt_raw" if raw else "rrt", label, list(names), *ros_io.trajectory_in_order(res.trajectory, names),
                    wall, float(res.planning_time), [], float("nan"), True, res.message)
        plan.extras = {"ee_path_length_node": res.ee_path_length, "joint_path_length": res.joint_path_length}
        if hasattr(res, "fraction"):
            plan.extras["fraction"] = res.fraction
        if hasattr(res, "goal_position_error"):
            plan.extras["goal_position_error"] = res.goal_position_error
        return plan
