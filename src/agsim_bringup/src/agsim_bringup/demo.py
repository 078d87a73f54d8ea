"""The demo orchestrator: thesis Ch. V arm experiments 1-6 (and 3b: 3 around a wave probe) end to end in the
simulator, then agsim_aico's unicycle claims (7-11) and a small workspace map (agsim_sweep).

Starts a private rosmaster on a free port, robot_state_publisher, the simulator (as fast as possible,
paused between runs), the planning node (RRT) and the AICO node, Xvfb + RViz; then for every
experiment plans with AICO (and RRT where the thesis compares), executes each plan through the
controller's FollowJointTrajectory action (agsim_sim.executor) with a rosbag recording, captures RViz
snapshots, draws the figures and writes ``report.md`` / ``report.html`` / ``results.json``. Every child
process is stopped on exit, Ctrl-C or failure. One failing experiment (or missing node) is reported and
the rest still run.
"""
import argparse
import os
import signal
import sys
import time
import traceback

import numpy as np

from agsim_bringup import experiments as X
from agsim_bringup import plots, record, ros_io, snapshots
from agsim_bringup.plan import Plan, aico_library_plan
from agsim_bringup.report_build import build_report

#: signals received (the first one interrupts the run; see Demo.checkpoint and main's handler)
_SIGNALS = []


RIM_Z = 1.286   # the tank's rim (a full tank's water level), m


def find_executable(pkg, exe):
    """Path of a rosrun-able executable of a package, or None."""
    try:
        from catkin.find_in_workspaces import find_in_workspaces
        hits = find_in_workspaces(search_dirs=["libexec"], project=pkg, path=exe, first_match_only=True)
        if hits and os.access(hits[0], os.X_OK):
            return hits[0]
    except Exception:   # noqa: BLE001 - no catkin in this environment
        pass
    return None


class Demo:
    def __init__(self, a):
        self.a = a
        self.t0 = time.time()
        self.interrupted = False      # set once the interrupt of a signal has been raised (see checkpoint)
        self.out = os.path.abspath(a.out)
        self.dirs = {k: os.path.join(self.out, k) for k in ("bags", "images", "plots", "logs", "frames")}
        for d in self.dirs.values():
            os.makedirs(d, exist_ok=True)
        from agsim_description import load_model
        from agsim_description.procs import ProcessGroup
        self.group = ProcessGroup(log_dir=self.dirs["logs"])
        self.robot = load_model()
        self.names = list(self.robot.joint_names)
        self.components = {}          # name -> (ok, detail)
        self.experiments = {}         # number -> result dict (for the report)
        self.runs = {}                # (number, planner) -> run dict
        self.aico_cache = {}
        self.sim = None
        self.executor = None
        self.rviz = None
        self.rviz_kind = None
        self.xvfb = None
        self.markers = None
        self.js_pub = None
        self.planning = {}            # service type -> name
        self.procs = {}
        self.aico_srv = {}
        self.unicycle = None
        self.workspace_map = None
        self.selected = []

    # ------------------------------------------------------------------ helpers
    def log(self, msg):
        self.checkpoint()
        print(f"[demo {time.time() - self.t0:6.1f} s] {msg}", flush=True)

    def checkpoint(self):
        """Raise the interrupt of a signal that library code swallowed (rospy's transport catches every
        exception while it connects or reads), so a Ctrl-C always ends the run at the next step."""
        if _SIGNALS and not self.interrupted:
            self.interrupted = True
            raise KeyboardInterrupt(f"signal {_SIGNALS[0]}")

    def component(self, name, ok, detail=""):
        self.components[name] = (bool(ok), detail)
        self.log(f"{name}: {'up' if ok else 'MISSING'}{' (' + detail + ')' if detail else ''}")

    def fk(self, q):
        return self.robot.fk(q)

    # ------------------------------------------------------------------ bring-up
    def bringup(self):
        from agsim_description import urdf_path
        from agsim_description.procs import start_master
        uri = start_master(self.group)
        self.component("rosmaster", True, uri)
        import rospy
        rospy.init_node("agsim_demo", disable_signals=True)   # wall time for this node: waits are wall-clock
        with open(urdf_path(), encoding="utf-8") as f:
            rospy.set_param("/robot_description", f.read())
        rospy.set_param("/use_sim_time", True)                # the simulator's /clock for everyone else
        self.group.start(["rosrun", "robot_state_publisher", "robot_state_publisher"], name="robot_state_publisher")
        self.component("robot_state_publisher", True, "rosrun robot_state_publisher robot_state_publisher")
        if not self.a.no_images:
            self.start_rviz(self.first_kind)
        started = {}
        for key, pkg, exes, extra in (("sim", "agsim_sim", ["sim_node"], ["_real_time_factor:=0", "_paused:=true"]),
                                      ("planning", "agsim_planning", ["planning_node", "planner_node"], []),
                                      ("aico", "agsim_aico", ["aico_node"], [])):
            started[key] = None
            for exe in exes:
                if find_executable(pkg, exe):
                    self.procs[key] = self.group.start(["rosrun", pkg, exe] + extra, name=exe)
                    started[key] = f"rosrun {pkg} {exe} {' '.join(extra)}".strip()
                    break
        # simulator
        if started["sim"]:
            try:
                from agsim_sim.executor import Executor
                self.sim = ros_io.SimClient()
                ok = self.sim.wait(self.a.node_timeout, self.alive("sim"))
                if ok:
                    self.executor = Executor(server_wait=self.a.node_timeout)
                    missing = self.executor.wait_for_servers([c.action for c in self.executor.controllers],
                                                             self.a.node_timeout)
                    ok = not missing
            except ImportError as e:
                ok, started["sim"] = False, f"agsim_sim / agsim_msgs missing ({e})"
            if not ok:
                self.sim = None
            self.component("simulator", ok, started["sim"] if ok else f"{started['sim']}: no action server / "
                           "/sim/reset within the timeout; plans are not executed")
        else:
            self.component("simulator", False, "agsim_sim sim_node not built; plans are not executed")
        # planners (found by service type, whatever their names)
        want = ["agsim_msgs/PlanToPosition", "agsim_msgs/PlanCartesianPath"]
        if started["planning"]:
            self.planning = ros_io.wait_for_services(want, self.a.node_timeout, self.alive("planning"))
            self.component("planning_node", len(self.planning) == len(want),
                           f"{started['planning']}: " + ", ".join(f"{v} ({k})" for k, v in self.planning.items()))
        else:
            self.component("planning_node", False, "agsim_planning planning_node not built: RRT runs fail")
        if started["aico"]:
            self.aico_srv = self.find_aico_services(self.a.node_timeout)
            self.component("aico_node", bool(self.aico_srv), f"{started['aico']}: " +
                           (", ".join(f"{v} ({k})" for k, v in self.aico_srv.items()) or
                            "no agsim_aico service found; AICO runs use the agsim_aico library in-process"))
        else:
            self.component("aico_node", False, "agsim_aico aico_node not built; AICO runs use the agsim_aico "
                           "library in-process")
        if self.sim is None:
            from sensor_msgs.msg import JointState
            self.js_pub = rospy.Publisher("/joint_states", JointState, queue_size=1, latch=True)
            self.set_configuration(X.START)
        if not self.a.no_images:
            self.markers = ros_io.MarkerPublisher()
            from sensor_msgs.msg import JointState
            self.last_js = None
            rospy.Subscriber("/joint_states", JointState, self._on_joint_states, queue_size=5)

    def rviz_config(self, kind):
        """demo.rviz (side view) or demo_tracking.rviz (from above, gantry hidden, for horizontal references)."""
        name = "demo.rviz" if kind == "side" else "demo_tracking.rviz"
        cfg = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "rviz", name))
        if not os.path.exists(cfg):
            import rospkg
            cfg = os.path.join(rospkg.RosPack().get_path("agsim_bringup"), "rviz", name)
        return cfg

    def start_rviz(self, kind="side"):
        """Xvfb once, and an RViz with the view for this kind of experiment (restarted when it changes)."""
        from agsim_description.offscreen import RViz, Xvfb
        if self.rviz is not None and self.rviz_kind == kind and self.rviz.proc.poll() is None:
            return self.rviz
        try:
            if self.xvfb is None:
                self.xvfb = Xvfb(self.group)
            if self.rviz is not None:
                p = self.rviz.proc
                if p.poll() is None:
                    os.killpg(p.pid, signal.SIGINT)
                    try:
                        p.wait(10)
                    except Exception:   # noqa: BLE001
                        os.killpg(p.pid, signal.SIGKILL)
                        p.wait()
                if p in self.group.children:
                    self.group.children.remove(p)
            cfg = self.rviz_config(kind)
            self.rviz = RViz(self.group, self.xvfb, cfg, name=f"rviz_{kind}")
            self.rviz_kind = kind
            self.rviz_warm = False
            if "rviz" not in self.components:
                self.component("rviz", True, f"Xvfb {self.xvfb.display}; configs rviz/demo.rviz (side view), "
                               "rviz/demo_tracking.rviz (from above, gantry hidden)")
        except RuntimeError as e:
            self.rviz = None
            self.component("rviz", False, str(e))
        return self.rviz

    def find_aico_services(self, timeout):
        """The AICO node's plan services, by type: {type: name}."""
        from agsim_bringup import aico_client
        return ros_io.wait_for_services([aico_client.REACH, aico_client.TRACK], timeout, self.alive("aico"))

    def alive(self, key):
        p = self.procs.get(key)
        return lambda: p is not None and p.poll() is None

    # ------------------------------------------------------------------ robot configuration for snapshots
    def set_configuration(self, q):
        if self.sim is not None:
            self.sim.reset(self.names, q)
            # tf ignores repeated stamps and robot_state_publisher publishes at most every 20 ms of sim
            # time: a paused reset keeps the clock, so step 0.1 s (the controller holds the pose)
            if not self.sim.step(100):
                self.sim.pause(False)
                time.sleep(0.1)
                self.sim.pause(True)
        elif self.js_pub is not None:
            import rospy
            msg = ros_io.joint_state_msg(self.names, q)
            msg.header.stamp = rospy.Time.now()
            self.js_pub.publish(msg)
        return self.wait_for_tf(q)

    def wait_for_tf(self, q, tol=1e-3, timeout=4.0):
        """Wait until /joint_states (which robot_state_publisher turns into tf) shows the configuration q."""
        want = np.asarray(q, float)
        deadline = time.time() + timeout
        nudge = time.time() + 1.0
        while time.time() < deadline:
            js = self.last_js
            if js is not None and np.max(np.abs(js - want)) < tol:
                time.sleep(0.3)   # robot_state_publisher -> tf -> RViz
                return True
            if self.sim is not None and time.time() > nudge:   # publish again (new stamps)
                self.sim.step(40)
                nudge = time.time() + 1.0
            time.sleep(0.05)
        self.log(f"  warning: /joint_states did not show the snapshot configuration within {timeout} s")
        return False

    def _on_joint_states(self, msg):
        try:
            self.last_js = np.array([msg.position[list(msg.name).index(n)] for n in self.names])
        except (ValueError, IndexError):
            pass

    # ------------------------------------------------------------------ planning
    def plan_aico(self, exp):
        from agsim_bringup import aico_client
        note = None
        if self.aico_srv:
            try:
                p = aico_client.plan(self.aico_srv, exp, self.names, X.START)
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

    def plan_rrt(self, exp, raw=False):
        """RRT through the planning node; ``raw``: the planner's path without simplification (the feasible path)."""
        import rospy
        if exp.kind == "reach":
            t = "agsim_msgs/PlanToPosition"
        else:
            t = "agsim_msgs/PlanCartesianPath"
        if t not in self.planning:
            raise RuntimeError(f"no {t} service (planning_node missing)")
        proxy, Req = ros_io.service_proxy(self.planning[t], t)
        req = Req()
        req.start_state = ros_io.joint_state_msg(self.names, X.START)
        req.planner = self.a.rrt_planner
        req.allowed_planning_time = 5.0
        req.seed = self.a.seed
        req.skip_simplification = bool(raw)
        if exp.kind == "reach":
            req.goal_position.x, req.goal_position.y, req.goal_position.z = (float(v) for v in exp.goal)
        else:
            from geometry_msgs.msg import Point
            req.waypoints = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in exp.reference[1:]]
            req.eef_step = 0.01
            req.min_fraction = 0.9
        t0 = time.time()
        try:
            res = proxy(req)
        except rospy.ServiceException as e:
            raise RuntimeError(f"{self.planning[t]} failed: {e}") from None
        wall = time.time() - t0
        if not res.success:
            raise RuntimeError(f"RRT planning failed: {res.message}")
        names, tt, q, qd, qdd = ros_io.trajectory_arrays(res.trajectory)
        idx = [names.index(n) for n in self.names]
        label = f"planning_node {self.planning[t]} ({req.planner}{', not simplified' if raw else ''})"
        plan = Plan("rrt_raw" if raw else "rrt", label, list(self.names), tt, q[:, idx],
                    None if qd is None else qd[:, idx], None if qdd is None else qdd[:, idx], wall,
                    float(res.planning_time), [], float("nan"), True, res.message)
        plan.extras = {"ee_path_length_node": res.ee_path_length, "joint_path_length": res.joint_path_length}
        if hasattr(res, "fraction"):
            plan.extras["fraction"] = res.fraction
        if hasattr(res, "goal_position_error"):
            plan.extras["goal_position_error"] = res.goal_position_error
        return plan

    # ------------------------------------------------------------------ execution
    def execute(self, plan, tag):
        """Execute and record; a path-tolerance abort is retried once without path tolerance (both reported)."""
        if self.sim is None:
            raise RuntimeError("no simulator: the plan is not executed")
        first = self.execute_once(plan, tag)
        if first.success or first.error_code != -4 or self.a.strict_tolerance:
            return first
        self.log(f"  aborted by the controller ({first.error_string[:110]}); re-running without path tolerance")
        second = self.execute_once(plan, tag, no_path_tolerance=True)
        second.first_attempt = {"error_code": first.error_code, "error_string": first.error_string,
                                "stopped_at_s": float(first.t[-1]) if len(first.t) else None, "bag": first.bag}
        second.source += " (re-run with path tolerance removed)"
        return second

    def execute_once(self, plan, tag, no_path_tolerance=False):
        bag = os.path.join(self.dirs["bags"], f"{tag}{'_no_path_tolerance' if no_path_tolerance else ''}.bag")
        self.sim.pause(True)
        rec = ros_io.Recorder(self.group, bag, name="rosbag_record_" + tag.replace("-", "_"))
        try:
            time.sleep(0.3)
            self.sim.reset(self.names, X.START)
            time.sleep(0.2)
            traj = ros_io.trajectory_msg(plan.joint_names, plan.t, plan.q, plan.velocities_or_differences(), plan.qdd)
            free = {n: -1.0 for n in plan.joint_names} if no_path_tolerance else None   # < 0 removes a tolerance
            out = self.executor.execute(traj, goal_time_tolerance=self.a.goal_time or 0.0, path_tolerance=free,
                                        on_active=lambda: self.sim.pause(False))
            time.sleep(0.1)
            self.sim.pause(True)
            time.sleep(0.3)
        finally:
            rec.stop()
        t, q, ee, _, cmsgs, pairs, counts = record.read_bag(bag, self.names, self.fk)
        self.log(f"  executor: {out.summary()}")
        code = out.error_code if out.error_code > -100 else None   # < -99: the executor's own (no server result)
        msg = out.error_string or ("" if out.success else out.error_name)
        return record.Execution("agsim_sim.executor -> sim_node FollowJointTrajectory", t, q, ee, out.success, code,
                                msg, out.contact_onsets, cmsgs, pairs or out.contact_pairs, out.wall_time, bag, counts)

    # ------------------------------------------------------------------ one experiment
    def get_run(self, exp, planner):
        if planner == "aico":
            key = exp.aico_key()
            if key in self.aico_cache:
                run = dict(self.aico_cache[key])
                run["shared_with"] = run.get("experiment")
                self.log(f"  AICO: same problem as experiment {run['experiment']}, its run is reused")
                return run
        self.log(f"  {planner.upper()}: planning")
        plan = self.plan_aico(exp) if planner == "aico" else self.plan_rrt(exp, raw=planner == "rrt_raw")
        self.log(f"  {planner.upper()}: planned in {plan.wall_time:.2f} s ({plan.status[:90]}); executing "
                 f"{plan.t[-1]:.1f} s of trajectory in the simulator")
        tag = f"exp{exp.number}_{planner}"
        execution, exec_error = None, None
        try:
            execution = self.execute(plan, tag)
        except Exception as e:   # noqa: BLE001 - keep the plan, report the execution failure
            exec_error = f"{type(e).__name__}: {e}"
            self.log(f"  {planner.upper()}: execution failed: {exec_error}")
        run = {"experiment": exp.number, "planner": planner, "plan": plan,
               "plan_ee": np.array([self.fk(x) for x in plan.q]), "exec": execution, "exec_error": exec_error}
        run["metrics"] = record.run_metrics(exp, plan, execution, self.fk, self.robot.velocity_limit)
        m = run["metrics"]
        if exp.obstacles:
            self.add_clearance(exp, run)
        key = "final_error_m" if exp.kind == "reach" else "path_error_mean_m"
        what = "final EE error" if exp.kind == "reach" else "mean distance to the reference"
        ex = m.get("executed", {})
        self.log(f"  {planner.upper()}: {what} planned {1e3 * m['planned'][key]:.2f} mm"
                 + (f", executed {1e3 * ex[key]:.2f} mm" if key in ex else ", not executed"))
        if planner == "aico":
            self.aico_cache[exp.aico_key()] = run
        return run

    def add_clearance(self, exp, run):
        """Minimum distance of the arm's links (agsim_aico.obstacles' covering spheres: a lower bound) to the
        experiment's obstacles over the planned and the executed trajectory."""
        from agsim_aico.obstacles import ArmCollision
        col = ArmCollision(self.robot, exp.obstacles, eps=0.0)
        m = run["metrics"]
        m["planned"]["clearance_m"] = float(np.min(col.distances(run["plan"].q)))
        ex = run["exec"]
        if ex is not None and len(ex.t) and "executed" in m:
            m["executed"]["clearance_m"] = float(np.min(col.distances(ex.q)))

    def set_world(self, obstacles):
        """The same obstacles to every SetObstacles service (planner node and AICO node: one world)."""
        names = ros_io.set_obstacles(obstacles)
        self.log(f"  world: {len(obstacles)} obstacle(s) -> {', '.join(names) or 'no SetObstacles service'}")
        return names

    def run_experiment(self, exp):
        res = {"number": exp.number, "key": exp.key, "title": exp.title, "figures": exp.figures, "claim": exp.claim,
               "runs": {}, "errors": [], "images": [], "plots": [], "shared": {}}
        self.experiments[exp.number] = res
        self.log(f"experiment {exp.number}: {exp.title}")
        if exp.obstacles:
            res["obstacles"] = [{"name": o.name, "kind": o.kind, "dimensions": list(o.dimensions),
                                 "position": list(o.position)} for o in exp.obstacles]
            try:
                res["world"] = self.set_world(exp.obstacles)
                if not res["world"]:
                    raise RuntimeError("no agsim_msgs/SetObstacles service (planner / AICO node missing)")
            except Exception as e:   # noqa: BLE001 - reported; the planners then fail on their own
                res["errors"].append(f"obstacles: {type(e).__name__}: {e}")
                self.log(f"  obstacles FAILED: {e}")
                return
        try:
            self.plan_and_execute(exp, res)
        finally:
            if exp.obstacles:
                try:
                    self.set_world([])
                except Exception as e:   # noqa: BLE001
                    res["errors"].append(f"clearing the obstacles: {e}")
        self.figures_for(exp, res)

    def plan_and_execute(self, exp, res):
        for planner in exp.planners:
            try:
                run = self.get_run(exp, planner)
            except Exception as e:   # noqa: BLE001 - one failure must not stop the demo
                res["errors"].append(f"{planner.upper()}: {type(e).__name__}: {e}")
                self.log(f"  {planner.upper()} FAILED: {e}")
                if self.a.verbose:
                    traceback.print_exc()
                continue
            self.runs[(exp.number, planner)] = run
            res["runs"][planner] = run["metrics"]
            if run.get("shared_with"):
                res["shared"][planner] = run["shared_with"]
            if run.get("exec_error"):
                res["errors"].append(f"{planner.upper()} execution: {run['exec_error']}")
            elif run["exec"] is not None and not run["exec"].success:
                res["errors"].append(f"{planner.upper()} execution: the controller reported "
                                     f"{run['exec'].error_code}: {run['exec'].error_string}")

    def figures_for(self, exp, res):
        try:
            res["plots"] = self.plots_for(exp)
        except Exception as e:   # noqa: BLE001
            res["errors"].append(f"plots: {type(e).__name__}: {e}")
            traceback.print_exc()
        if not self.a.no_images and self.markers is not None:
            self.start_rviz(view_of(exp))
        for attempt in range(2):
            if self.rviz is None or self.markers is None:
                break
            try:
                img = self.snapshots_for(exp)
                if img:
                    res["images"].append(img)
                break
            except Exception as e:   # noqa: BLE001
                crashed = self.rviz.proc.poll() is not None
                self.log(f"  snapshots failed: {e}" + ("; restarting RViz" if crashed and not attempt else ""))
                if crashed and not attempt:   # software-GL RViz under Xvfb sometimes dies at start: once more
                    self.start_rviz(view_of(exp))
                    continue
                res["errors"].append(f"RViz snapshots: {type(e).__name__}: {e}")
                break
        if not self.a.no_images and (self.rviz is None or self.markers is None):
            res["errors"].append("RViz snapshots: RViz is not running")

    # ------------------------------------------------------------------ snapshots
    def snapshots_for(self, exp):
        main = self.runs.get((exp.number, exp.snapshot_planner)) or next(
            (self.runs[(exp.number, p)] for p in exp.planners if (exp.number, p) in self.runs), None)
        if main is None:
            return None
        ex = main["exec"]
        src_t, src_q = (ex.t, ex.q) if ex is not None and len(ex.t) else (main["plan"].t, main["plan"].q)
        if ex is not None and len(ex.t):
            # frames over the trajectory's own span (the recording also holds after the end)
            end = min(ex.t[-1], main["plan"].t[-1])
            keep = ex.t <= end + 1e-6
            src_t, src_q = ex.t[keep], ex.q[keep]
        count = 2 if self.a.quick else self.a.frames
        idx = snapshots.frame_indices(src_t, count)
        paths = {f"{main['planner']}_planned": (main["planner"], main["plan_ee"])}
        keys = [main["planner"]]
        for p in exp.planners:
            other = self.runs.get((exp.number, p))
            if other is not None and other is not main:
                paths[f"{p}_planned"] = (p, other["plan_ee"])
                keys.append(p)
        if ex is not None and len(ex.t):
            paths["executed"] = ("executed", ex.ee)
            keys.append("executed")
        keys += ["reference", "ee"] + (["obstacle"] if exp.obstacles else [])
        frames = []
        for i in idx:
            ee = self.fk(src_q[i])
            ms = snapshots.path_markers(paths, exp.reference, exp.goal, ee, obstacles=exp.obstacles)
            frames.append((f"t = {src_t[i]:.1f} s", src_q[i], ms))
        self.log(f"  RViz: {len(frames)} snapshots of the {main['planner'].upper()} run")
        if not getattr(self, "rviz_warm", True):   # a fresh RViz draws half-loaded frames at first
            self.set_configuration(frames[0][1])
            self.markers.show(frames[0][2])
            snapshots.capture(self.rviz, os.path.join(self.dirs["frames"], "warmup.png"), settle=4.0, timeout=30.0)
            self.rviz_warm = True
        pngs = snapshots.capture_frames(self.rviz, self.markers, self.set_configuration, frames, self.dirs["frames"],
                                        f"exp{exp.number}")
        self.set_configuration(X.START)
        out = os.path.join(self.dirs["images"], f"exp{exp.number}_{exp.key}.png")
        title = f"{exp.snapshot_figure}: experiment {exp.number}, {main['planner'].upper()} run"
        legend = ", ".join(snapshots.LEGEND[k] for k in keys)
        return snapshots.montage(pngs, out, title, legend)

    # ------------------------------------------------------------------ plots
    def plots_for(self, exp):
        P = self.dirs["plots"]
        out = []
        run = self.runs.get((exp.number, "aico"))
        rrt = self.runs.get((exp.number, "rrt"))
        ref_t = exp.h * np.arange(exp.T + 1)
        n = exp.number
        if n == 1 and run:
            out.append((plots.ee_trajectory(f"{P}/fig18_ee_trajectory.png", [("AICO", run, "aico")], goal=exp.goal,
                                            title="Fig. 18: end-effector trajectory (target reaching, H = I)"),
                        "Fig. 18: end-effector trajectory, planned and executed"))
            out.append((plots.cost_curves(f"{P}/fig19_cost.png", [("AICO, H = I", run["plan"].cost_history)],
                                          "Fig. 19: trajectory cost over iterations"), "Fig. 19: trajectory cost"))
        if n == 2 and run:
            base = self.runs.get((1, "aico"))
            pairs = [("H = I", base, plots.STYLE["aico"])] if base else []
            pairs.append(("H = diag(10,5,1..)", run, dict(color="tab:brown")))
            out.append((plots.ee_trajectory(f"{P}/fig21_ee_uniform_vs_nonuniform.png",
                                            ([("H = I", base, "aico")] if base else []) +
                                            [("H = diag(10,5,1..)", run, "rrt")], goal=exp.goal,
                                            title="Fig. 21: EE trajectories, uniform vs non-uniform H"),
                        "Fig. 21: end-effector trajectories, uniform vs non-uniform control cost"))
            out.append((plots.joints(f"{P}/fig22_gantry_joints.png", pairs, [0, 1],
                                     "Fig. 22: XY-gantry joints, uniform vs non-uniform H"),
                        "Fig. 22: gantry joint trajectories"))
            out.append((plots.joints(f"{P}/fig23_arm_joints.png", pairs, list(range(2, 9)),
                                     "Fig. 23: arm joints, uniform vs non-uniform H"),
                        "Fig. 23: arm joint trajectories"))
            series = [("H = diag(10,5,1..)", run["plan"].cost_history)]
            if base:
                series.insert(0, ("H = I", base["plan"].cost_history))
            out.append((plots.cost_curves(f"{P}/exp2_cost.png", series, "Trajectory cost, uniform vs non-uniform H"),
                        "Trajectory cost over iterations, uniform vs non-uniform H"))
        if n == 3 and (run or rrt):
            raw = self.runs.get((n, "rrt_raw"))
            rs = ([("AICO", run, "aico")] if run else []) + ([("RRT", rrt, "rrt")] if rrt else []) + \
                ([("RRT not simplified", raw, "rrt_raw")] if raw else [])
            out.append((plots.ee_trajectory(f"{P}/fig25_ee_aico_vs_rrt.png", rs, goal=exp.goal,
                                            title="Fig. 25: EE trajectories, AICO vs RRT (target reaching)"),
                        "Fig. 25: end-effector trajectories, AICO vs RRT"))
            if run and rrt:
                out.append((plots.joints(f"{P}/exp3_joints_aico_vs_rrt.png",
                                         [("AICO", run, plots.STYLE["aico"]), ("RRT", rrt, plots.STYLE["rrt"])],
                                         list(range(9)), "Joint trajectories, AICO vs RRT (target reaching)"),
                            "Joint trajectories, AICO vs RRT"))
        if n == "3b" and (run or rrt):
            raw = self.runs.get((n, "rrt_raw"))
            rs = ([("AICO", run, "aico")] if run else []) + ([("RRT", rrt, "rrt")] if rrt else []) + \
                ([("RRT not simplified", raw, "rrt_raw")] if raw else [])
            out.append((plots.ee_top_view(f"{P}/exp3b_ee_around_the_probe.png", rs, exp.obstacles, goal=exp.goal,
                                          title="Experiment 3b: EE paths around the wave probe, from above"),
                        "Experiment 3b: end-effector paths around the wave probe (from above; the circle is the "
                        "probe, dashed its 5 cm safety margin)"))
            out.append((plots.ee_trajectory(f"{P}/exp3b_ee_aico_vs_rrt.png", rs, goal=exp.goal,
                                            title="Experiment 3b: EE trajectories, AICO vs RRT, with a wave probe"),
                        "Experiment 3b: end-effector trajectories, AICO vs RRT"))
        if n in (4, 5) and run:
            f1, f2 = ("27", "28") if n == 4 else ("30", "31")
            shape = "sinusoidal" if n == 4 else "elliptical"
            out.append((plots.ee_trajectory(f"{P}/fig{f1}_ee_{shape}.png", [("AICO", run, "aico")],
                                            reference=exp.reference, ref_t=ref_t,
                                            title=f"Fig. {f1}: EE trajectory, {shape} tracking"),
                        f"Fig. {f1}: end-effector trajectory, {shape} tracking"))
            out.append((plots.reference_vs_tracked(f"{P}/fig{f2}_reference_vs_tracked.png", run, exp.reference, ref_t,
                                                   f"Fig. {f2}: reference and tracked {shape} trajectories"),
                        f"Fig. {f2}: reference vs tracked ({shape})"))
        if n == 6 and (run or rrt):
            rs = ([("AICO", run, "aico")] if run else []) + ([("RRT", rrt, "rrt")] if rrt else [])
            out.append((plots.ee_trajectory(f"{P}/fig33_ee_ellipse_aico_vs_rrt.png", rs, reference=exp.reference,
                                            ref_t=ref_t, title="Fig. 33: EE trajectories, AICO vs RRT (ellipse)"),
                        "Fig. 33: end-effector trajectories, AICO vs RRT (ellipse)"))
            curves = []
            for label, r, key in rs:   # each run on the reference's clock (same fraction of its duration)
                sc = ref_t[-1] / r["plan"].t[-1] if r["plan"].t[-1] > 0 else 1.0
                note = "" if abs(sc - 1) < 1e-6 else f" (time x{sc:.2f})"
                curves.append((f"{label} planned{note}", r["plan"].t * sc, r["plan_ee"], plots.STYLE[key]))
                if r["exec"] is not None and len(r["exec"].t):
                    curves.append((f"{label} executed{note}", r["exec"].t * sc, r["exec"].ee,
                                   dict(plots.STYLE[key + "_exec"], ls="-.")))
            out.append((plots.tracking_errors(f"{P}/fig34_tracking_error.png", curves, exp.reference, ref_t,
                                              "Fig. 34: tracking error per axis, AICO vs RRT (ellipse)"),
                        "Fig. 34: tracking error per axis (x, y, z), AICO vs RRT"))
        for planner, r in (("aico", run), ("rrt", rrt), ("rrt_raw", self.runs.get((n, "rrt_raw")))):
            if r is not None and not r.get("shared_with"):
                p = plots.execution_error(f"{P}/exp{n}_{planner}_sim_tracking.png", r,
                                          f"Experiment {n}, {planner.upper()}: executed minus planned joints (sim)")
                if p:
                    out.append((p, f"Experiment {n} ({planner.upper()}): executed minus planned joint positions"))
        return out

    # ------------------------------------------------------------------ unicycle (agsim_aico's experiments)
    def run_unicycle(self):
        import subprocess
        exe = find_executable("agsim_aico", "experiments")
        if exe is None:
            self.unicycle = {"ok": False, "detail": "agsim_aico experiments script not built"}
            self.log("unicycle: agsim_aico experiments not available")
            return
        outdir = os.path.join(self.out, "aico_experiments")
        os.makedirs(outdir, exist_ok=True)
        self.log(f"unicycle + planned arm figures: rosrun agsim_aico experiments --out {outdir}")
        t0 = time.time()
        try:
            p = subprocess.run(["rosrun", "agsim_aico", "experiments", "--out", outdir], capture_output=True,
                               text=True, timeout=self.a.unicycle_timeout)
            ok = p.returncode == 0
            detail = (p.stdout[-3000:] + p.stderr[-2000:]).strip()
        except subprocess.TimeoutExpired:
            ok, detail = False, f"timed out after {self.a.unicycle_timeout} s"
        with open(os.path.join(self.dirs["logs"], "aico_experiments.log"), "w", encoding="utf-8") as f:
            f.write(detail)
        self.unicycle = {"ok": ok, "detail": detail, "dir": outdir, "wall_time_s": time.time() - t0}
        self.log(f"unicycle: {'done' if ok else 'FAILED'} in {time.time() - t0:.1f} s")

    # ------------------------------------------------------------------ workspace map (agsim_sweep)
    def run_workspace_map(self):
        """A small workspace map through agsim_sweep (issue 16): 24 goals over the tank, z down to 1.15 m (the
        in-water band), each planned with AICO, executed in the ROS-free simulator loop and validated."""
        import shutil
        try:
            from agsim_sweep import outputs
        except ImportError as e:
            self.workspace_map = {"ok": False, "detail": f"agsim_sweep missing ({e})"}
            return
        png = os.path.join(self.dirs["plots"], "workspace_map_small.png")
        out_dir = os.path.join(self.out, "sweep_small_map")
        shutil.rmtree(out_dir, ignore_errors=True)   # a fresh sweep: agsim_sweep resumes from what it finds
        serial = self.a.map_engine == "serial"
        engine = "serial (no Dask)" if serial else "Dask distributed.LocalCluster (default size: one worker per core)"
        self.log(f"workspace map: agsim_sweep.outputs.small_workspace_map, {engine}")
        t0 = time.time()
        try:
            res = outputs.small_workspace_map(png, n=(4, 2, 3), z=(outputs.WATER_Z, 1.6), x=(0.6, 3.4), y=(-2.5, -1.6),
                                              T=30, h=0.1, serial=serial, out_dir=out_dir)
        except Exception as e:   # noqa: BLE001 - reported; the report still gets written
            self.workspace_map = {"ok": False, "detail": f"{type(e).__name__}: {e}", "engine": engine}
            self.log(f"workspace map FAILED: {e}")
            return
        rows = [r for r in res.rows if r.get("status", "ok") == "ok"]
        water = [r for r in rows if float(r.get("goal_z", 9)) < RIM_Z]
        ok = [r for r in rows if str(r.get("success")).lower() in ("true", "1")]
        self.workspace_map = {"ok": os.path.exists(png), "png": png, "engine": engine, "wall_time_s": time.time() - t0,
                              "sweep_wall_s": res.wall_s, "goals": res.total, "ran": res.ran, "failed": res.failed,
                              "succeeded": len(ok), "in_water": len(water),
                              "in_water_succeeded": sum(r in ok for r in water), "dir": out_dir}
        self.log(f"workspace map: {len(ok)}/{res.total} goals succeed ({len(water)} in the water) in "
                 f"{time.time() - t0:.1f} s")

    # ------------------------------------------------------------------ main
    def run(self):
        selected = self.selected = X.select(X.arm_experiments(), self.a.only, self.a.quick)
        self.first_kind = view_of(selected[0]) if selected else "side"
        try:
            self.bringup()
        except Exception as e:   # noqa: BLE001 - report what could not start, then give up
            self.log(f"bring-up failed: {e}")
            traceback.print_exc()
            self.components.setdefault("bring-up", (False, str(e)))
            return self.finish(selected, fatal=str(e))
        for exp in selected:
            self.run_experiment(exp)
        if not self.a.quick and not self.a.no_unicycle and not self.a.only:
            self.run_unicycle()
        if not self.a.quick and not self.a.no_map and not self.a.only:
            self.run_workspace_map()
        return self.finish(selected)

    def finish(self, selected, fatal=None):
        total = time.time() - self.t0
        paths = build_report(self, selected, total, fatal)
        self.log(f"report: {paths['md']}, {paths['html']}, {paths['json']}")
        failed = [n for n, r in self.experiments.items() if r["errors"]]
        print(f"[demo] total run time {total:.1f} s ({total / 60:.1f} min); "
              f"{len(self.experiments) - len(failed)}/{len(selected)} experiments without errors"
              + (f"; with errors: {failed}" if failed else ""), flush=True)
        return 0 if not failed and not fatal else 1


def view_of(exp):
    """'side' for reaching and vertical references, 'top' for horizontal ones (y span > z span)."""
    if exp.kind == "reach" or exp.reference is None:
        return "side"
    span = np.ptp(exp.reference, axis=0)
    return "top" if span[1] > span[2] else "side"


def parse_args(argv=None):
    ap = argparse.ArgumentParser(prog="rosrun agsim_bringup demo", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="out", help="output folder (default: out)")
    ap.add_argument("--quick", action="store_true", help="experiment 3 only (one AICO and one RRT run), 2 frames")
    ap.add_argument("--only", nargs="+", help="experiment numbers or keys, e.g. --only 1 3")
    ap.add_argument("--no-images", action="store_true", help="no Xvfb/RViz snapshots")
    ap.add_argument("--no-unicycle", action="store_true", help="skip agsim_aico's unicycle experiments")
    ap.add_argument("--frames", type=int, default=4, help="RViz snapshots per experiment (default 4)")
    ap.add_argument("--rrt-planner", default="RRTConnect", help="OMPL planner of the planning node")
    ap.add_argument("--seed", type=int, default=7, help="planning node seed (0 = random)")
    ap.add_argument("--node-timeout", type=float, default=40.0, help="s to wait for each node's interface")
    ap.add_argument("--unicycle-timeout", type=float, default=240.0)
    ap.add_argument("--no-map", action="store_true", help="skip the small workspace map (agsim_sweep)")
    ap.add_argument("--map-engine", choices=["serial", "dask"], default="serial",
                    help="the workspace map's engine: serial (default: cheaper for 24 goals on 2 cores) or a "
                    "Dask LocalCluster of the default size (measured: 13.2 s serial, 13.6 s Dask)")
    ap.add_argument("--goal-time", type=float, default=3.0,
                    help="goal_time_tolerance of the action goals, s (time to settle after the last point)")
    ap.add_argument("--strict-tolerance", action="store_true",
                    help="do not re-run a run aborted for path tolerance without it")
    ap.add_argument("--verbose", action="store_true")
    a = ap.parse_args(argv)
    if a.only:
        a.only = [x for o in a.only for x in o.split(",") if x]
    return a


def main(argv=None):
    a = parse_args(argv)
    try:
        X.select(X.arm_experiments(), a.only, a.quick)
    except ValueError as e:
        print(f"[demo] error: {e}", file=sys.stderr)
        return 2

    groups = []

    def on_signal(signum, _frame):
        # the first signal interrupts; later ones (a double Ctrl-C) must not cut the clean-up short
        if _SIGNALS:
            print(f"[demo] signal {signum}: already stopping, cleaning up", file=sys.stderr, flush=True)
            return
        _SIGNALS.append(signum)
        demo_ = groups[0] if groups else None
        if demo_ is not None and demo_.group.starting:   # mid-spawn: ProcessGroup.start raises once registered
            demo_.group.deferred_signal = signum
            return
        if demo_ is not None:
            demo_.interrupted = True
        raise KeyboardInterrupt(f"signal {signum}")

    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):   # also when started with SIGINT ignored (&)
        signal.signal(sig, on_signal)
    demo = Demo(a)
    groups.append(demo)
    try:
        return demo.run()
    except KeyboardInterrupt as e:
        demo.interrupted = True
        print(f"[demo] interrupted ({e or 'Ctrl-C'}); stopping every process", file=sys.stderr, flush=True)
        demo.group.close()   # later signals only print (on_signal): the clean-up finishes
        try:
            if demo.selected:
                paths = build_report(demo, demo.selected, time.time() - demo.t0, fatal=f"interrupted ({e})")
                print(f"[demo] partial report: {paths['md']}", file=sys.stderr, flush=True)
        except Exception as err:   # noqa: BLE001
            print(f"[demo] no partial report: {err}", file=sys.stderr)
        return 130
    finally:
        demo.group.close()
        try:
            import rospy
            rospy.signal_shutdown("demo finished")
        except Exception:   # noqa: BLE001
            pass
