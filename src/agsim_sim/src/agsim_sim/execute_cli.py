"""Command lines on the executor: ``rosrun agsim_sim execute PLAN`` and ``rosrun agsim_planning plan_and_go``.

Exit codes: 0 success, 1 failure (planning or execution; the outcome says why), 2 unreadable input or bad
arguments. PLAN takes the formats of ``rosrun agsim_sim validate`` (its plan reader).
"""
import argparse
import json
import sys

EPILOG = """\
PLAN formats (as validate): plan.yaml (rostopic echo of a JointTrajectory or FollowJointTrajectory goal),
plan.csv (time,<joint>...), file.bag:/topic.
Controllers: ~controller_list or /controller_list on the parameter server (MoveIt's format), or --controllers
FILE.yaml; default the simulator's /arm_gantry_controller/follow_joint_trajectory for all 9 joints.
exit code: 0 success, 1 failure, 2 unreadable input or bad arguments
"""


def _common(ap):
    ap.add_argument("--controllers", metavar="YAML", help="controller_list file (a list, or {controller_list: [...]})")
    ap.add_argument("--goal-time", type=float, default=0.0, metavar="S", help="goal_time_tolerance (s, default 0)")
    ap.add_argument("--timeout-factor", type=float, metavar="F", help="wall limit = duration x F + goal time + margin")
    ap.add_argument("--margin", type=float, metavar="S", help="wall-clock margin (s, default 10)")
    ap.add_argument("--no-path-tolerance", action="store_true", help="remove the controllers' path tolerances")
    ap.add_argument("--json", metavar="OUT", help="write the outcome as JSON ('-' for stdout)")
    ap.add_argument("-q", "--quiet", action="store_true", help="print only the summary line")


def _controllers(path):
    import yaml
    from agsim_sim.executor import parse_controller_list
    with open(path, encoding="utf-8") as f:
        data = yaml.safe_load(f)
    if isinstance(data, dict):
        data = data.get("controller_list")
    return parse_controller_list(data, f"{path}: controller_list")


def _ros_up(name):
    import rosgraph
    import rospy
    if not rosgraph.is_master_online():
        print(f"{name}: no ROS master at {rosgraph.get_master_uri()}", file=sys.stderr)
        return False
    rospy.init_node(name, anonymous=True, disable_signals=False)
    return True


def _run(a, name, trajectory, extra=None):
    """Execute ``trajectory`` with the options ``a``; prints the outcome; returns the exit code."""
    from agsim_sim.executor import Executor
    controllers = None
    if a.controllers:
        try:
            controllers = _controllers(a.controllers)
        except (OSError, ValueError) as e:
            print(f"{name}: --controllers: {e}", file=sys.stderr)
            return 2
    ex = Executor(controllers=controllers, timeout_factor=a.timeout_factor, margin=a.margin)
    tol = {j: -1.0 for j in trajectory.joint_names} if a.no_path_tolerance else None
    if not a.quiet:
        dur = trajectory.points[-1].time_from_start.to_sec() if trajectory.points else 0.0
        print(f"{name}: executing {len(trajectory.points)} points ({dur:.2f} s) on "
              + ", ".join(c.action for c in ex.controllers), flush=True)
    out = ex.execute(trajectory, path_tolerance=tol, goal_time_tolerance=a.goal_time)
    print(out.summary())
    if a.json:
        d = dict(out.to_dict(), **(extra or {}))
        text = json.dumps(d, indent=1, default=float)
        if a.json == "-":
            print(text)
        else:
            with open(a.json, "w", encoding="utf-8") as f:
                f.write(text + "\n")
    return 0 if out.success else 1


def main(argv=None):
    """``rosrun agsim_sim execute PLAN``."""
    argv = [x for x in (sys.argv[1:] if argv is None else argv) if ":=" not in x]
    ap = argparse.ArgumentParser(prog="execute", description="Execute a joint plan on control_msgs/"
                                 "FollowJointTrajectory servers (agsim_sim.executor) and report the outcome.",
                                 epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("plan", help="plan file (.yaml, .csv, file.bag:/topic)")
    _common(ap)
    a = ap.parse_args(argv)
    from agsim_sim.executor import trajectory_from_plan
    from agsim_sim.validate.plan import PlanError, load_plan
    from agsim_sim.validate.validator import default_model
    try:
        plan = load_plan(a.plan, default_model().joint_names)
    except PlanError as e:
        print(f"execute: {e}", file=sys.stderr)
        return 2
    if not _ros_up("agsim_execute"):
        return 1
    return _run(a, "execute", trajectory_from_plan(plan))


def _floats(text, n, what):
    try:
        v = [float(x) for x in text.split(",")]
    except ValueError:
        v = []
    if len(v) != n:
        raise argparse.ArgumentTypeError(f"{what}: expected {n} comma-separated numbers, got {text!r}")
    return v


def plan_and_go_main(argv=None):
    """``rosrun agsim_planning plan_and_go``: plan with agsim_planner's services, then execute the plan."""
    argv = [x for x in (sys.argv[1:] if argv is None else argv) if ":=" not in x]
    ap = argparse.ArgumentParser(prog="plan_and_go", description="Plan with the OMPL planner node (it only plans) "
                                 "and execute the trajectory through agsim_sim.executor: one call.",
                                 epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    goal = ap.add_mutually_exclusive_group(required=True)
    goal.add_argument("--position", metavar="X,Y,Z", type=lambda s: _floats(s, 3, "--position"),
                      help="end-effector goal in world (m)")
    goal.add_argument("--joints", metavar="Q1,...,Q9", type=lambda s: _floats(s, 9, "--joints"),
                      help="joint goal in the robot's order")
    ap.add_argument("--planner", default="RRTConnect", help="RRTConnect (default), RRT, RRTstar, PRM")
    ap.add_argument("--planning-time", type=float, default=5.0, metavar="S")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--ns", default="/agsim_planner", help="the planner node's namespace")
    ap.add_argument("--no-validate", action="store_true", help="execute without the validator's verdict "
                    "(default: /sim/validate_trajectory judges the plan from the current state; FAIL is not executed)")
    _common(ap)
    a = ap.parse_args(argv)
    if not _ros_up("agsim_plan_and_go"):
        return 1
    import rospy
    from agsim_msgs.srv import PlanToJointGoal, PlanToPosition
    from geometry_msgs.msg import Point
    srv, typ = ("plan_to_position", PlanToPosition) if a.position else ("plan_to_joint_goal", PlanToJointGoal)
    name = f"{a.ns.rstrip('/')}/{srv}"
    try:
        rospy.wait_for_service(name, timeout=10.0)
        kw = dict(planner=a.planner, allowed_planning_time=a.planning_time, seed=a.seed)
        if a.position:
            res = rospy.ServiceProxy(name, typ)(goal_position=Point(*a.position), **kw)
        else:
            res = rospy.ServiceProxy(name, typ)(goal_positions=a.joints, **kw)
    except (rospy.ROSException, rospy.ServiceException) as e:
        print(f"plan_and_go: {name}: {e}", file=sys.stderr)
        return 1
    if not res.success:
        print(f"plan_and_go: planning failed: {res.message}")
        return 1
    if not a.quiet:
        print(f"plan_and_go: planned in {res.planning_time:.3f} s ({res.message})", flush=True)
    extra = {"planning_time": res.planning_time, "plan_message": res.message}
    if not a.no_validate:
        verdict, reasons, start = validate_before_going(res.trajectory)
        extra["validator"] = {"verdict": verdict, "reasons": reasons, "start": start}
        print(f"plan_and_go: validator {verdict} (from the {start})" + "".join(f"\n  - {r}" for r in reasons),
              flush=True)
        if verdict != "PASS":
            print("plan_and_go: not executed: the validator failed the plan (--no-validate executes it anyway)")
            return 1
    return _run(a, "plan_and_go", res.trajectory, extra)


def validate_before_going(trajectory, service="/sim/validate_trajectory", timeout=2.0):
    """The one judge's static verdict of a plan before it is executed: the simulator's /sim/validate_trajectory
    (agsim_sim.validate, from the simulator's current state) when it is offered, else agsim_sim.validate in this
    process from the plan's first point (the report says so). Returns (verdict, reasons, start)."""
    import rospy
    try:
        rospy.wait_for_service(service, timeout=timeout)
        from agsim_msgs.srv import ValidateTrajectory
        r = rospy.ServiceProxy(service, ValidateTrajectory)(trajectory=trajectory, dynamic=False)
        start = (json.loads(r.report_json).get("plan", {}).get("start") or {}).get("from", "?")
        return r.verdict, list(r.reasons), start
    except (rospy.ROSException, rospy.ServiceException, ValueError):
        from agsim_sim.validate import validate_msg
        rep = validate_msg(trajectory, dynamic=False)
        return rep.verdict, list(rep.reasons), rep.start_from
