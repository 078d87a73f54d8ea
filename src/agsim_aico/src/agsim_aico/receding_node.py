"""receding_node: receding-horizon AICO streaming to the controller's command topic (agsim_aico.receding).

Subscribes ~goal (geometry_msgs/PointStamped, world; the reach ends ~duration s after it arrives),
/joint_states (the measured state) and /<controller>/state (its error, the disturbance estimate, and its
desired position, where each plan starts, so the running reference continues without a jump). At
~rate Hz (10, sim time) it replans and publishes trajectory_msgs/JointTrajectory on /<controller>/command
(JTC replacement semantics: stamped with the measured state's time, the new plan replaces the old from
there). A solve slower than its deadline (1 / rate, wall) is counted and the last plan keeps running. It
stops once past the goal time with the tool within ~tolerance (0.005 m) of the goal for ~settled_time
(1 s), or ~settle_limit s after the goal time. Each cycle is logged (solve time, sweeps, horizon,
predicted error); the run ends with a summary.
Parameters: ~rate, ~duration (10 s), ~tolerance, ~settled_time, ~settle_limit (5 s), ~controller_namespace.
"""
import os
import threading

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import rospy  # noqa: E402
from control_msgs.msg import JointTrajectoryControllerState  # noqa: E402
from geometry_msgs.msg import PointStamped  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402

from agsim_aico.receding import RecedingHorizon  # noqa: E402
from agsim_description import load_model  # noqa: E402
from agsim_motion.msg import to_msg as trajectory_msg  # noqa: E402


class RecedingNode:
    def __init__(self):
        self.robot = load_model()
        self.names = list(self.robot.config.joint_names)
        self.rate = float(rospy.get_param("~rate", 10.0))
        self.duration = float(rospy.get_param("~duration", 10.0))
        self.tolerance = float(rospy.get_param("~tolerance", 0.005))
        self.settle_limit = float(rospy.get_param("~settle_limit", 5.0))
        self.settled_time = float(rospy.get_param("~settled_time", 1.0))
        self.inside_since = None
        if not (self.rate > 0 and self.duration > 0 and self.tolerance > 0):
            raise ValueError("~rate, ~duration and ~tolerance must be > 0")
        ns = rospy.get_param("~controller_namespace", "arm_gantry_controller").strip("/")
        self.lock = threading.Lock()
        self.q = self.error = self.last_state = self.desired = None
        self.goal = None
        self.pub = rospy.Publisher(f"/{ns}/command", JointTrajectory, queue_size=1)
        rospy.Subscriber("/joint_states", JointState, self.on_js, queue_size=1)
        rospy.Subscriber(f"/{ns}/state", JointTrajectoryControllerState, self.on_state, queue_size=1)
        rospy.Subscriber("~goal", PointStamped, self.on_goal, queue_size=1)

    def on_js(self, m):
        idx = {n: i for i, n in enumerate(m.name)}
        if all(n in idx for n in self.names):
            with self.lock:
                self.q = (m.header.stamp.to_sec(), np.array([m.position[idx[n]] for n in self.names]))

    def on_state(self, m):
        with self.lock:
            t = m.header.stamp.to_sec()
            e = np.array(m.error.positions)
            if self.rh is not None and self.last_state is not None and e.size == len(self.names):
                self.rh.observe(e, max(0.0, t - self.last_state))
            self.last_state = t
            d = np.array(m.desired.positions)
            self.desired = (t, d) if d.size == len(self.names) and list(m.joint_names) == self.names else None

    rh = None

    def on_goal(self, m):
        g = np.array([m.point.x, m.point.y, m.point.z])
        if not np.all(np.isfinite(g)):
            rospy.logerr("receding_node: goal refused: point must be finite")
            return
        t0 = rospy.Time.now().to_sec()
        with self.lock:
            self.rh = RecedingHorizon(self.robot, g, goal_time=self.duration, rate=self.rate)
            self.t0, self.goal, self.inside_since = t0, g, None
        rospy.loginfo("receding_node: goal %s, reach by t = %.2f s", np.round(g, 4).tolist(), t0 + self.duration)

    def cycle(self):
        with self.lock:
            if self.rh is None or self.q is None:
                return
            rh, t0, (stamp, q), ref = self.rh, self.t0, self.q, self.desired
        t = stamp - t0
        err = float(np.linalg.norm(self.robot.fk(q) - self.goal))
        if err > self.tolerance or t < self.duration:
            self.inside_since = None
        elif self.inside_since is None:
            self.inside_since = t
        settled = self.inside_since is not None and t - self.inside_since >= self.settled_time
        if t >= self.duration and (settled or t >= self.duration + self.settle_limit):
            rep = rh.report()
            rospy.loginfo("receding_node: done at t = %.2f s, EE error %.1f mm (%s); %d cycles, %d missed, cycle "
                          "median %.1f ms, p95 %.1f ms (solve median %.1f ms, p95 %.1f ms)", t, 1e3 * err,
                          "reached" if err <= self.tolerance else "NOT reached", rep["cycles"], rep["missed"],
                          1e3 * rep["cycle_median"], 1e3 * rep["cycle_p95"], 1e3 * rep["solve_median"],
                          1e3 * rep["solve_p95"])
            with self.lock:
                self.rh = None
            return
        # plan from the controller's desired state at its own stamp (the state topic's rate is lower); a
        # stale one (before the goal, or older than a cycle) is not used: then from q + the estimate
        if ref is not None and t0 <= ref[0] and stamp - ref[0] <= 1.0 / self.rate:
            stamp, ref = ref
            t = stamp - t0
        else:
            ref = None
        c, plan = rh.plan(t, q, ref)
        rospy.loginfo("receding_node: t %.2f s, %d steps, solve %.1f ms, %d sweeps, predicted %.2f mm, EE error "
                      "%.1f mm%s", t, c.steps, 1e3 * c.solve_time, c.sweeps, 1e3 * c.predicted_error, 1e3 * err,
                      ", MISSED (last plan kept)" if c.missed else "")
        if plan is None:
            return
        msg = trajectory_msg(self.names, np.asarray(plan.times, dtype=float) - t, plan.positions, plan.velocities,
                             stamp=rospy.Time.from_sec(stamp))
        self.pub.publish(msg)

    def spin(self):
        r = rospy.Rate(self.rate)
        while not rospy.is_shutdown():
            self.cycle()
            try:
                r.sleep()
            except rospy.ROSTimeMovedBackwardsException:
                pass


def main():
    rospy.init_node("receding_node")
    RecedingNode().spin()
