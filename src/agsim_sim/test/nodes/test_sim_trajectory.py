#!/usr/bin/env python3
"""rostest: thesis trajectory (EE from tf), per-joint step response, contact with the tank wall.

Private parameter ~check_contact (default true) selects the contact test (gravity-on run only).
"""
import os
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from actionlib_msgs.msg import GoalStatus

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sim_test_util as u  # noqa: E402

from agsim_msgs.msg import Contacts  # noqa: E402
from control_msgs.msg import FollowJointTrajectoryResult  # noqa: E402

EE_TOLERANCE = 0.005


class TestSimTrajectory(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_sim_trajectory")
        cls.sim = u.SimClient()
        cls.tf = tf2_ros.Buffer()
        cls.listener = tf2_ros.TransformListener(cls.tf)
        cls.contacts = []
        rospy.Subscriber("/sim/contacts", Contacts, lambda m: cls.contacts.extend(m.contacts), queue_size=50)

    def ee_from_tf(self, wall_timeout=30.0):
        """EE from tf, from transforms stamped now (sim time) or later: the latest one in the buffer can be
        stale when robot_state_publisher lags a simulation that runs as fast as possible (bounded wall wait)."""
        stamp = rospy.Time.now()
        deadline = time.monotonic() + wall_timeout
        while True:
            try:
                t = self.tf.lookup_transform("world", "xystagelink_t", stamp)
                break
            except tf2_ros.ExtrapolationException as e:
                if "into the past" in str(e):   # this process's clock lags the buffer: every transform in it
                    stamp = rospy.Time(0)         # is newer than the wanted time, so the latest one will do
                    continue
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.05)
            except (tf2_ros.LookupException, tf2_ros.ConnectivityException):
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.05)
        p = t.transform.translation
        return np.array([p.x, p.y, p.z])

    def test_1_thesis_trajectory(self):
        self.sim.reset(u.START)
        del self.contacts[:]
        state, res = self.sim.run(u.goal_msg(u.min_jerk_msg(u.START, u.goal_configuration(), 5.0)))
        self.assertEqual(state, GoalStatus.SUCCEEDED, res.error_string)
        self.assertEqual(res.error_code, FollowJointTrajectoryResult.SUCCESSFUL)
        self.assertEqual(self.contacts, [], "contacts on /sim/contacts during the thesis trajectory")
        # feedback at action_monitor_rate (20 Hz of sim time): stamps on the 50 ms grid, none closer (a
        # subscriber may drop some while the simulation runs as fast as possible, so not a count)
        stamps = np.array([f.header.stamp.to_sec() for f in self.sim.feedback])
        self.assertGreater(len(stamps), 5, "action feedback")
        steps = np.diff(stamps) / 0.05
        self.assertGreaterEqual(steps.min(), 1.0 - 1e-6, "feedback faster than action_monitor_rate")
        self.assertLess(np.max(np.abs(steps - np.round(steps))), 1e-6, "feedback stamps off the 20 Hz grid")
        self.assertEqual(list(self.sim.feedback[-1].joint_names), u.NAMES)
        rospy.sleep(1.0)     # sim time: let tf catch up with the held final pose
        ee = self.ee_from_tf()
        err = np.linalg.norm(ee - u.CFG.goal_position)
        rospy.loginfo("thesis trajectory: EE %s, error %.2f mm (gravity %s)", np.round(ee, 4), 1000 * err,
                      rospy.get_param("/agsim_sim/gravity", True))
        self.assertLess(err, EE_TOLERANCE, f"EE {ee} is {err * 1000:.1f} mm from the goal")

    def test_2_step_response(self):
        goal_tol = {j: u.CFG.controller["constraints"][j]["goal"] for j in u.NAMES}
        for i, joint in enumerate(u.NAMES):
            self.sim.reset(u.START)
            q1 = u.START.copy()
            toward_middle = 1.0 if u.START[i] < 0.5 * (u.MODEL.lower[i] + u.MODEL.upper[i]) else -1.0
            q1[i] += toward_middle * (0.05 if i < 2 else 0.1)
            traj = u.trajectory_msg([0.001], [q1])
            g = u.goal_msg(traj, path_tol={j: -1.0 for j in u.NAMES}, goal_time=3.0)
            state, res = self.sim.run(g)
            self.assertEqual(state, GoalStatus.SUCCEEDED, f"{joint}: {res.error_string}")
            # success comes at the first stop inside the tolerance (as in ros_controllers); the y
            # carriage (thesis gains: zeta ~0.1) still rings a little: settled means 2 s (sim) later
            err = np.abs(self.sim.q_after(rospy.Time.now() + rospy.Duration(2.0)) - q1)
            self.assertLess(err[i], goal_tol[joint], f"{joint} did not settle: error {err[i]:.4g}")

    def test_3_contact_with_tank_wall(self):
        if not rospy.get_param("~check_contact", True):
            self.skipTest("contact test runs in the gravity-on test")
        above, into = u.wall_configuration()
        self.sim.reset(above)
        del self.contacts[:]
        g = u.goal_msg(u.min_jerk_msg(above, into, 3.0, 16), path_tol={j: -1.0 for j in u.NAMES}, goal_time=0.5)
        state, res = self.sim.run(g)
        deadline = time.monotonic() + 5.0   # wall clock: /sim/contacts may trail a fast simulation
        while not self.contacts and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertTrue(self.contacts, res.error_string)
        self.assertTrue(any(c.link_b == "tank" for c in self.contacts), "no contact with the tank published")
        self.sim.reset(u.START)


if __name__ == "__main__":
    rostest.rosrun("agsim_sim", "test_sim_trajectory", TestSimTrajectory)
