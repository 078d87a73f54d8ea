"""Helpers shared by the agsim_sim rostest nodes (imported from the same folder)."""
import time

import actionlib
import numpy as np
import rospy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from agsim_description import load_model
from agsim_sim.execute import min_jerk, position_ik
from agsim_msgs.srv import ResetJoints
from control_msgs.msg import (FollowJointTrajectoryAction, FollowJointTrajectoryGoal, JointTolerance,  # noqa: F401
                              JointTrajectoryControllerState)

MODEL = load_model()
CFG = MODEL.config
NAMES = list(CFG.joint_names)
START = CFG.named_states["thesis_start"]
ACTION = "/arm_gantry_controller/follow_joint_trajectory"


def goal_configuration():
    """Thesis goal configuration (gantry 1.993 m) refined by IK so the EE is exactly at the goal."""
    return position_ik(MODEL, CFG.named_states["thesis_goal_reached"], CFG.goal_position, weights=[0, 0] + [1] * 7)


def wall_configuration():
    """(above, into): EE above the tank's y_min wall, and 0.35 m lower (into the wall top)."""
    above = START.copy()
    above[1] = -0.967
    into = position_ik(MODEL, above, MODEL.fk(above) - [0, 0, 0.35], weights=[0, 0] + [1] * 7)
    return above, into


def trajectory_msg(times, pos, vel=None, acc=None, names=NAMES):
    msg = JointTrajectory()
    msg.joint_names = list(names)
    for k, t in enumerate(times):
        p = JointTrajectoryPoint()
        p.positions = list(pos[k])
        if vel is not None:
            p.velocities = list(vel[k])
        if acc is not None:
            p.accelerations = list(acc[k])
        p.time_from_start = rospy.Duration.from_sec(float(t))
        msg.points.append(p)
    return msg


def min_jerk_msg(q0, q1, duration, count=26):
    t, p, v, a = min_jerk(q0, q1, duration, count)
    return trajectory_msg(t, p, v, a)


def goal_msg(traj, path_tol=None, goal_tol=None, goal_time=0.0):
    g = FollowJointTrajectoryGoal()
    g.trajectory = traj
    g.path_tolerance = [JointTolerance(name=n, position=v) for n, v in (path_tol or {}).items()]
    g.goal_tolerance = [JointTolerance(name=n, position=v) for n, v in (goal_tol or {}).items()]
    g.goal_time_tolerance = rospy.Duration.from_sec(goal_time)
    return g


class SimClient:
    """Action client, joint state and clock subscribers, reset service."""

    def __init__(self):
        self.js = None
        self.clock = None
        rospy.Subscriber("/joint_states", JointState, self._on_js, queue_size=1)
        rospy.Subscriber("/clock", Clock, self._on_clock, queue_size=1)
        self.client = actionlib.SimpleActionClient(ACTION, FollowJointTrajectoryAction)
        if not self.client.wait_for_server(rospy.Duration(30.0)):
            raise RuntimeError("no action server")
        rospy.wait_for_service("/sim/reset", 30.0)
        self.reset_srv = rospy.ServiceProxy("/sim/reset", ResetJoints)

    def _on_js(self, msg):
        self.js = msg

    def _on_clock(self, msg):
        self.clock = msg.clock

    def q(self):
        msg = self.js
        return np.array([msg.position[msg.name.index(n)] for n in NAMES])

    def q_after(self, stamp, wall_timeout=10.0):
        """Joint positions from a /joint_states message stamped at or after ``stamp`` (sim time): the latest
        message received may be older than the clock when the simulation runs many times faster than real
        time (bounded wall wait)."""
        deadline = time.monotonic() + wall_timeout
        while self.js is None or self.js.header.stamp < stamp:
            if time.monotonic() > deadline:
                raise RuntimeError(f"no /joint_states stamped after {stamp.to_sec():.3f} s within {wall_timeout} s")
            time.sleep(0.005)
        return self.q()

    def reset(self, q):
        r = self.reset_srv(name=[], position=list(q))
        if not r.success:
            raise RuntimeError(r.message)
        rospy.sleep(0.1)

    def run(self, goal, timeout=60.0):
        """Send ``goal``, wait; returns (state, result). Feedback messages go to ``self.feedback``."""
        self.feedback = []
        self.client.send_goal(goal, feedback_cb=self.feedback.append)
        if not self.client.wait_for_result(rospy.Duration(timeout)):
            raise RuntimeError("no result in time")
        return self.client.get_state(), self.client.get_result()
