#!/usr/bin/env python3
"""rostest: each kind of bad input is refused (action result / logged error), the robot keeps holding,
the node keeps running, and a valid trajectory still executes afterwards."""
import math
import os
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from rosgraph_msgs.msg import Log
from trajectory_msgs.msg import JointTrajectory

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sim_test_util as u  # noqa: E402

from control_msgs.msg import FollowJointTrajectoryResult as R  # noqa: E402


def bad_cases():
    """(name, goal, expected error code, words in the error string)."""
    q = u.START.copy()
    q1 = q.copy()
    q1[0] = 0.5

    def traj(times=(1.0,), pos=None, vel=None, names=None):
        return u.trajectory_msg(list(times), pos if pos is not None else [q1] * len(times), vel,
                                names=names or u.NAMES)

    nan = q1.copy()
    nan[2] = math.nan
    far = q1.copy()
    far[0] = 3.5
    fast = np.zeros(9)
    fast[3] = 5.0
    inf_vel = np.zeros(9)
    inf_vel[1] = math.inf
    renamed = list(u.NAMES)
    renamed[4] = "joint_x"
    dup = list(u.NAMES)
    dup[4] = dup[3]
    return [
        ("nan position", u.goal_msg(traj(pos=[nan])), R.INVALID_GOAL, "is nan"),
        ("inf velocity", u.goal_msg(traj(vel=[inf_vel])), R.INVALID_GOAL, "is inf"),
        ("unknown joint", u.goal_msg(traj(names=renamed)), R.INVALID_JOINTS, "unknown joint 'joint_x'"),
        ("duplicate joint", u.goal_msg(traj(names=dup)), R.INVALID_JOINTS, "duplicate joint 'joint_l'"),
        ("missing joint", u.goal_msg(u.trajectory_msg([1.0], [q1[:8]], names=u.NAMES[:8])), R.INVALID_JOINTS,
         "missing joint(s) joint_t"),
        ("length mismatch", u.goal_msg(traj(pos=[q1[:8]])), R.INVALID_GOAL, "has 8 values, expected 9"),
        ("velocity length mismatch", u.goal_msg(traj(vel=[np.zeros(3)])), R.INVALID_GOAL,
         "velocities has 3 values"),
        ("time not increasing", u.goal_msg(traj(times=(1.0, 1.0))), R.INVALID_GOAL, "strictly increasing"),
        ("time decreasing", u.goal_msg(traj(times=(1.0, 0.5))), R.INVALID_GOAL, "strictly increasing"),
        ("position outside limits", u.goal_msg(traj(pos=[far])), R.INVALID_GOAL,
         "xgantry_baselink = 3.5 is outside its limits"),
        ("velocity above limit", u.goal_msg(traj(vel=[fast])), R.INVALID_GOAL, "joint_l = 5 exceeds its velocity"),
        ("unknown tolerance joint", u.goal_msg(traj(), path_tol={"nope": 0.1}), R.INVALID_JOINTS,
         "path_tolerance[0].name: unknown joint 'nope'"),
        ("nan tolerance", u.goal_msg(traj(), goal_tol={"joint_s": math.nan}), R.INVALID_GOAL,
         "goal_tolerance[0].position (joint_s) is nan"),
    ]


class TestBadInput(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_sim_bad_input")
        cls.sim = u.SimClient()
        cls.errors = []
        rospy.Subscriber("/rosout", Log, cls._on_log, queue_size=100)
        cls.cmd = rospy.Publisher("/arm_gantry_controller/command", JointTrajectory, queue_size=10)
        rospy.sleep(0.5)

    @classmethod
    def _on_log(cls, msg):
        if msg.level >= Log.ERROR and msg.name.endswith("agsim_sim"):
            cls.errors.append(msg.msg)

    def assert_holding(self, q_ref, what):
        rospy.sleep(0.3)
        err = np.max(np.abs(self.sim.q() - q_ref))
        self.assertLess(err, 1e-3, f"robot moved after {what}: {err:.4g}")

    def test_1_action_refusals(self):
        self.sim.reset(u.START)
        for name, goal, code, words in bad_cases():
            state, res = self.sim.run(goal, timeout=20.0)
            self.assertEqual(state, GoalStatus.REJECTED, f"{name}: state {state}")
            self.assertEqual(res.error_code, code, f"{name}: {res.error_string}")
            self.assertIn(words, res.error_string, name)
        # header stamp so old that every point is in the past
        goal = u.goal_msg(u.trajectory_msg([0.1], [u.START]))
        goal.trajectory.header.stamp = rospy.Time.from_sec(0.001)
        rospy.sleep(0.5)
        state, res = self.sim.run(goal)
        self.assertEqual(res.error_code, R.OLD_HEADER_TIMESTAMP, res.error_string)
        self.assert_holding(u.START, "refused goals")
        self.valid_goal_executes()

    def test_2_topic_refusals(self):
        self.sim.reset(u.START)
        del self.errors[:]
        cases = bad_cases()[:-2]    # the last two are goal-only (tolerances): valid as commands
        for _, goal, _, _ in cases:
            self.cmd.publish(goal.trajectory)
            time.sleep(0.05)    # wall time: the sim may run many times faster
        deadline = time.monotonic() + 10.0   # wall clock: /rosout trails a simulation that runs fast
        while len(self.errors) < len(cases) and time.monotonic() < deadline:
            time.sleep(0.05)
        refusals = [e for e in self.errors if "command refused" in e]
        self.assertEqual(len(refusals), len(cases), "\n".join(self.errors))
        for (name, _, _, words), msg in zip(cases, refusals):
            self.assertIn(words, msg, name)
        self.assert_holding(u.START, "refused commands")
        # a valid command still executes
        q1 = u.START.copy()
        q1[0] = 0.6
        self.cmd.publish(u.min_jerk_msg(u.START, q1, 1.0, 11))
        deadline = time.monotonic() + 30.0     # wall clock: the command may arrive late (load, a fast sim)
        while abs(self.sim.q()[0] - 0.6) >= 0.002 and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertLess(abs(self.sim.q()[0] - 0.6), 0.002)
        self.valid_goal_executes()

    def test_3_reset_refusal(self):
        r = self.sim.reset_srv(name=["joint_x"], position=[0.0])
        self.assertFalse(r.success)
        self.assertIn("unknown joint", r.message)
        r = self.sim.reset_srv(name=[], position=[0.0] * 9)
        self.assertFalse(r.success)
        self.assertIn("xgantry_baselink", r.message)
        self.valid_goal_executes()

    def test_4_empty_trajectory_stops_and_preempts(self):
        self.sim.reset(u.START)
        q1 = u.START.copy()
        q1[0] = 2.5
        # as fast as possible, wall-clock latencies are seconds of sim time: send the empty trajectory
        # once the gantry is seen moving, well before the end of the 40 s trajectory (a loaded machine makes
        # wall-clock latencies many seconds of sim time)
        self.sim.client.send_goal(u.goal_msg(u.min_jerk_msg(u.START, q1, 40.0)))
        deadline = time.monotonic() + 30.0
        while self.sim.q()[0] < 0.5 and time.monotonic() < deadline:
            time.sleep(0.005)
        empty = JointTrajectory(joint_names=list(u.NAMES))
        self.cmd.publish(empty)
        self.assertTrue(self.sim.client.wait_for_result(rospy.Duration(10.0)))
        self.assertEqual(self.sim.client.get_state(), GoalStatus.PREEMPTED)
        rospy.sleep(2.5)    # the 1 t gantry stops under PD: let it settle on the hold point
        q_stop = self.sim.q()
        self.assertTrue(0.5 < q_stop[0] < 2.45, q_stop[0])   # stopped on the way: 0.25 -> 2.5
        self.assert_holding(q_stop, "the empty trajectory")
        self.valid_goal_executes()

    def valid_goal_executes(self):
        q0 = self.sim.q()
        q1 = q0.copy()
        q1[0] = 0.45 if q0[0] < 0.4 else 0.3
        duration = max(1.0, 1.875 * abs(q1[0] - q0[0]) / 0.8)   # min-jerk peak speed below the 1 m/s limit
        state, res = self.sim.run(u.goal_msg(u.min_jerk_msg(q0, q1, duration, 11)))
        self.assertEqual(state, GoalStatus.SUCCEEDED, res.error_string)
        self.assertEqual(res.error_code, R.SUCCESSFUL)


if __name__ == "__main__":
    rostest.rosrun("agsim_sim", "test_sim_bad_input", TestBadInput)
