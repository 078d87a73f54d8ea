#!/usr/bin/env python3
"""rostest: /sim and /gazebo apply_body_wrench, clear_body_wrenches (gazebo_msgs wire types): bad input
refused with the field named, a push on the tool deflects it (and stops when cleared), the wrench in
force is on /sim/applied_wrench and /sim/body_wrenches."""
import math
import os
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import Wrench, WrenchStamped
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sim_test_util as u  # noqa: E402

from gazebo_msgs.srv import ApplyBodyWrench, ApplyBodyWrenchRequest, BodyRequest  # noqa: E402

TOOL = "arm_gantry::xystagelink_t"


def request(body=TOOL, frame="world", force=(0.0, 0.0, 0.0), point=(0.0, 0.0, 0.0), duration=-1.0):
    r = ApplyBodyWrenchRequest()
    r.body_name, r.reference_frame = body, frame
    r.reference_point.x, r.reference_point.y, r.reference_point.z = point
    r.wrench = Wrench()
    r.wrench.force.x, r.wrench.force.y, r.wrench.force.z = force
    r.duration = rospy.Duration.from_sec(duration)
    return r


class TestBodyWrench(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_sim_body_wrench")
        cls.sim = u.SimClient()
        cls.wrenches, cls.markers = [], []
        rospy.Subscriber("/sim/applied_wrench", WrenchStamped, cls.wrenches.append, queue_size=100)
        rospy.Subscriber("/sim/body_wrenches", MarkerArray, cls.markers.append, queue_size=100)
        cls.states = []   # every /joint_states message (a fast simulation outruns any polling)
        rospy.Subscriber("/joint_states", JointState, cls.states.append, queue_size=10000)
        for s in ("/sim/apply_body_wrench", "/gazebo/apply_body_wrench", "/sim/clear_body_wrenches",
                  "/gazebo/clear_body_wrenches"):
            rospy.wait_for_service(s, 30.0)
        cls.apply = {p: rospy.ServiceProxy(f"/{p}/apply_body_wrench", ApplyBodyWrench) for p in ("sim", "gazebo")}
        cls.clear = {p: rospy.ServiceProxy(f"/{p}/clear_body_wrenches", BodyRequest) for p in ("sim", "gazebo")}

    def ee(self):
        return u.MODEL.fk(np.array(self.sim.js.position))

    def wait_sim(self, seconds):
        t0 = rospy.Time.now().to_sec()
        deadline = time.monotonic() + 60.0
        while rospy.Time.now().to_sec() < t0 + seconds:
            self.assertLess(time.monotonic(), deadline, "sim time does not advance")
            time.sleep(0.02)

    def test_1_bad_input_refused_with_reason(self):
        cases = [
            (request(body="nope"), "body_name: unknown body 'nope'"),
            (request(body="other_robot::xystagelink_t"), "body_name: unknown model 'other_robot'"),
            (request(frame="arm_gantry::no_link"), "reference_frame: unknown body"),
            (request(force=(math.nan, 0.0, 0.0)), "wrench.force must be finite"),
            (request(force=(0.0, math.inf, 0.0)), "wrench.force must be finite"),
            (request(point=(0.0, 0.0, -math.inf)), "reference_point must be finite"),
        ]
        for prefix in ("sim", "gazebo"):
            for req, words in cases:
                r = self.apply[prefix](req)
                self.assertFalse(r.success, words)
                self.assertIn(words, r.status_message)
        r = self.apply["sim"](request(force=(0.0, 0.0, -20.0), duration=0.0))
        self.assertTrue(r.success)
        self.assertIn("nothing", r.status_message)

    def test_2_push_moves_the_tool_and_clear_releases_it(self):
        self.wait_sim(0.5)
        p0 = self.ee()
        r = self.apply["gazebo"](request(force=(0.0, 0.0, -20.0)))      # Gazebo's name, until cleared
        self.assertTrue(r.success, r.status_message)
        self.wait_sim(4.0)
        pushed = self.ee()
        dz = pushed[2] - p0[2]
        rospy.loginfo("20 N down: EE moved %.1f mm", 1e3 * np.linalg.norm(pushed - p0))
        self.assertLess(dz, -0.02, "a 20 N push must deflect the PD-held tool (no integral term)")
        self.assertTrue(self.wrenches, "no /sim/applied_wrench while the push acts")
        last = self.wrenches[-1]
        self.assertEqual(last.header.frame_id, "xystagelink_t")
        self.assertAlmostEqual(math.sqrt(last.wrench.force.x ** 2 + last.wrench.force.y ** 2
                                         + last.wrench.force.z ** 2), 20.0, places=6)
        deadline = time.monotonic() + 5.0   # wall clock: the markers may trail a fast simulation
        while not any(m.type == m.ARROW for ma in self.markers for m in ma.markers) and time.monotonic() < deadline:
            time.sleep(0.02)
        self.assertTrue(any(m.type == m.ARROW for ma in self.markers for m in ma.markers))
        self.clear["sim"](TOOL)
        self.wait_sim(4.0)
        back = self.ee()
        self.assertLess(np.linalg.norm(back - p0), 0.002, "the arm must return once the wrench is cleared")
        n = len(self.wrenches)
        self.wait_sim(0.5)
        self.assertEqual(len(self.wrenches), n, "/sim/applied_wrench still published after the clear")

    def test_3_timed_push_ends_by_itself(self):
        p0 = self.ee()
        r = self.apply["sim"](request(force=(0.0, 0.0, -20.0), duration=1.0))
        self.assertTrue(r.success, r.status_message)
        self.assertIn("until t =", r.status_message)
        # the lowest point while the push acts, over every /joint_states message stamped in that window (a
        # fast simulation outruns any polling of the latest one)
        t0 = rospy.Time.now().to_sec()
        deadline = time.monotonic() + 60.0
        while (not self.states or self.states[-1].header.stamp.to_sec() < t0 + 1.2) and time.monotonic() < deadline:
            time.sleep(0.01)
        window = [m for m in list(self.states) if t0 <= m.header.stamp.to_sec() <= t0 + 1.2]
        self.assertGreater(len(window), 10, "no /joint_states while the push acted")
        low = min(u.MODEL.fk(np.array(m.position))[2] - p0[2] for m in window)
        self.assertLess(low, -0.01)
        self.wait_sim(4.0)
        self.assertLess(np.linalg.norm(self.ee() - p0), 0.002)


if __name__ == "__main__":
    rostest.rosrun("agsim_sim", "body_wrench", TestBodyWrench)
