#!/usr/bin/env python3
"""rostest: real_time_factor 1.0 keeps sim time within 5% of wall time over 5 s; pause, step, unpause;
/sim/status is a wall-clock heartbeat in every state; exact /joint_states stamps, so robot_state_publisher
publishes tf for every joint state.

Uses wall time (time.monotonic) for the measurement: rospy time here is sim time.
"""
import os
import sys
import threading
import time
import unittest

import rospy
import rostest
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import Empty
from tf2_msgs.msg import TFMessage

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sim_test_util as u  # noqa: E402

from agsim_msgs.msg import SimStatus  # noqa: E402
from agsim_msgs.srv import StepSimulation  # noqa: E402


class TestRealTime(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_sim_real_time")
        cls.lock = threading.Lock()
        cls.clock = None
        cls.status = []
        rospy.Subscriber("/clock", Clock, cls._on_clock, queue_size=1)
        rospy.Subscriber("/sim/status", SimStatus, cls._on_status, queue_size=10)
        for s in ("/sim/pause", "/sim/unpause", "/sim/step"):
            rospy.wait_for_service(s, 30.0)
        cls.pause = rospy.ServiceProxy("/sim/pause", Empty)
        cls.unpause = rospy.ServiceProxy("/sim/unpause", Empty)
        cls.step = rospy.ServiceProxy("/sim/step", StepSimulation)
        deadline = time.monotonic() + 30.0
        while cls.clock is None and time.monotonic() < deadline:
            time.sleep(0.05)

    @classmethod
    def _on_clock(cls, msg):
        with cls.lock:
            cls.clock = (time.monotonic(), msg.clock.to_sec())

    @classmethod
    def _on_status(cls, msg):
        with cls.lock:
            cls.status.append((time.time(), msg))

    def statuses(self, wall_s):
        """The /sim/status messages received during the next ``wall_s`` seconds of wall time."""
        with self.lock:
            n = len(self.status)
        time.sleep(wall_s)
        with self.lock:
            return self.status[n:]

    def sample(self):
        with self.lock:
            return self.clock

    def test_1_real_time_factor_one(self):
        # a trajectory running meanwhile: the controller is busy
        client = u.SimClient()
        q1 = u.START.copy()
        q1[0] = 1.5
        client.client.send_goal(u.goal_msg(u.min_jerk_msg(u.START, q1, 6.0)))
        time.sleep(0.5)
        w0, s0 = self.sample()
        time.sleep(5.0)
        w1, s1 = self.sample()
        ratio = (s1 - s0) / (w1 - w0)
        rospy.loginfo("real_time_factor 1.0: %.3f s sim in %.3f s wall (ratio %.4f)", s1 - s0, w1 - w0, ratio)
        self.assertLess(abs(ratio - 1.0), 0.05, f"sim/wall ratio {ratio:.4f}")

    def test_2_pause_step_unpause(self):
        self.pause()
        time.sleep(0.3)
        _, s0 = self.sample()
        time.sleep(0.5)
        _, s1 = self.sample()
        self.assertEqual(s0, s1, "sim time advanced while paused")
        r = self.step(steps=250)
        self.assertTrue(r.success, r.message)
        self.assertAlmostEqual(r.sim_time.to_sec() - s1, 0.25, places=6)
        self.unpause()
        time.sleep(0.5)
        _, s2 = self.sample()
        self.assertGreater(s2, r.sim_time.to_sec() + 0.2)
        r = self.step(steps=10)
        self.assertFalse(r.success)
        self.assertIn("pause", r.message)

    def test_3_status_heartbeat_in_every_state(self):
        dt = 0.001  # ~physics_step default
        running = self.statuses(2.6)
        self.assertGreaterEqual(len(running), 2, "no 1 Hz /sim/status while running")
        for recv, m in running:
            self.assertEqual(m.state, SimStatus.RUNNING)
            self.assertLess(abs(m.header.stamp.to_sec() - recv), 1.0, "header.stamp is not wall time")
            self.assertAlmostEqual(m.steps * dt, m.sim_time.to_sec(), places=6)
            self.assertEqual(m.target_real_time_factor, 1.0)
        self.assertGreater(running[-1][1].steps, running[0][1].steps)
        self.assertGreater(running[-1][1].real_time_factor, 0.0)
        self.pause()
        try:
            time.sleep(1.2)
            paused = self.statuses(2.6)
            self.assertGreaterEqual(len(paused), 2, "a paused simulation must still publish /sim/status")
            self.assertTrue(all(m.state == SimStatus.PAUSED for _, m in paused), [m.state for _, m in paused])
            self.assertEqual(len({m.sim_time.to_sec() for _, m in paused}), 1, "sim time moved while paused")
            self.assertTrue(all(m.real_time_factor == 0.0 for _, m in paused))
            stamps = [m.header.stamp.to_sec() for _, m in paused]
            self.assertGreater(stamps[-1], stamps[0], "paused heartbeat stamps must advance (wall time)")
            r = self.step(steps=100)
            self.assertTrue(r.success, r.message)
            _, last = self.statuses(1.5)[-1]
            self.assertAlmostEqual(last.sim_time.to_sec(), r.sim_time.to_sec(), places=6)
        finally:
            self.unpause()

    def test_4_exact_stamps_and_tf_for_every_joint_state(self):
        """/joint_states stamps are exact multiples of the publish period (no 1 ns truncation), so
        robot_state_publisher (50 Hz) publishes tf for every joint state (before: ~20 % skipped)."""
        self.unpause()
        js, tf = [], []
        s1 = rospy.Subscriber("/joint_states", JointState, lambda m: js.append(m.header.stamp.to_nsec()),
                              queue_size=500)
        s2 = rospy.Subscriber("/tf", TFMessage, lambda m: tf.append(m.transforms[0].header.stamp.to_nsec()),
                              queue_size=500)
        time.sleep(5.0)
        s1.unregister()
        s2.unregister()
        period = int(round(1e9 / rospy.get_param("/joint_state_controller/publish_rate", 50)))
        self.assertGreater(len(js), 100)
        self.assertEqual([s for s in js if s % period], [], "stamps off the period grid")
        inner = set(js[2:-2])        # (the ends of the window may miss the other topic's message)
        missing = inner - set(tf)
        rospy.loginfo("tf for %d of %d joint states", len(inner) - len(missing), len(inner))
        # a loaded machine may make robot_state_publisher drop a message; truncated stamps lost ~20 %
        self.assertLess(len(missing), 0.03 * len(inner), f"{len(missing)} of {len(inner)} joint states got no tf")


if __name__ == "__main__":
    rostest.rosrun("agsim_sim", "test_sim_real_time", TestRealTime)
