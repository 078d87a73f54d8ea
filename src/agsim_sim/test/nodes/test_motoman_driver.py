#!/usr/bin/env python3
"""agsim's motoman_driver interface (/sia10d) driven as a motoman_driver user drives the real SIA10D.

The client code is a plain ``joint_path_command`` publisher, the ``joint_trajectory_action`` client and the services;
the driver's refusals are read where the real driver puts them, in its log (/rosout), with upstream's exact texts
(agsim_sim.motoman cites them). The simulator runs as fast as possible; every wait is bounded in wall time.
"""
import sys
import threading
import time
import unittest

import actionlib
import numpy as np
import rosgraph
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from control_msgs.msg import FollowJointTrajectoryAction, FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal
from control_msgs.msg import JointTolerance
from industrial_msgs.msg import RobotStatus, TriState
from industrial_msgs.srv import CmdJointTrajectory, StopMotion
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from agsim_sim import motoman as mr
from agsim_sim.execute import min_jerk
from agsim_sim.executor import Executor, parse_controller_list

NS = "/sia10d"
NODE = NS + "/motoman_driver"
ARM = ["joint_s", "joint_l", "joint_e", "joint_u", "joint_r", "joint_b", "joint_t"]
WALL = 30.0            # the bound of every wait (wall s)


class Watch:
    """The driver's topics and log, as a client sees them."""

    def __init__(self):
        self.lock = threading.Lock()
        self.log = []                       # (level, text) from the driver node
        self.js = None                      # (ROS time, positions)
        self.js_count = 0
        self.fb = None
        self.status = None
        self.status_seen = []               # in_motion values since mark()
        rospy.Subscriber("/rosout", Log, self._on_log, queue_size=200)
        rospy.Subscriber(NS + "/joint_states", JointState, self._on_js, queue_size=10)
        rospy.Subscriber(NS + "/feedback_states", FollowJointTrajectoryFeedback, self._on_fb, queue_size=10)
        rospy.Subscriber(NS + "/robot_status", RobotStatus, self._on_status, queue_size=10)

    def _on_log(self, m):
        if m.name == NODE:
            with self.lock:
                self.log.append((m.level, m.msg))

    def _on_js(self, m):
        with self.lock:
            self.js = (m.header.stamp.to_sec(), list(m.name), np.array(m.position))
            self.js_count += 1

    def _on_fb(self, m):
        with self.lock:
            self.fb = m

    def _on_status(self, m):
        with self.lock:
            self.status = m
            self.status_seen.append(m.in_motion.val)

    def mark(self):
        with self.lock:
            self.status_seen = []
            return len(self.log)

    def wait_log(self, text, since, level=None):
        """True when the driver logs ``text`` (after log index ``since``) within WALL s."""
        end = time.monotonic() + WALL
        while time.monotonic() < end:
            with self.lock:
                if any(t == text and (level is None or lv == level) for lv, t in self.log[since:]):
                    return True
            time.sleep(0.01)
        return False

    def texts(self, since):
        with self.lock:
            return [t for _, t in self.log[since:]]

    def q(self):
        """Fresh arm positions (a joint_states message received after the call)."""
        with self.lock:
            n0 = self.js_count
        end = time.monotonic() + WALL
        while time.monotonic() < end:
            with self.lock:
                if self.js_count > n0:
                    return self.js[2].copy()
            time.sleep(0.005)
        raise AssertionError("no fresh joint_states from the driver")

    def wait_status(self, pred, what):
        end = time.monotonic() + WALL
        while time.monotonic() < end:
            with self.lock:
                st = self.status
            if st is not None and pred(st):
                return st
            time.sleep(0.01)
        raise AssertionError(f"robot_status never showed {what} (last: {st})")

    def still(self, seconds=0.5):
        """Max joint change over ``seconds`` of sim time."""
        q0 = self.q()
        t_end = rospy.get_time() + seconds
        wall = time.monotonic() + WALL
        while rospy.get_time() < t_end and time.monotonic() < wall:
            time.sleep(0.01)
        return float(np.max(np.abs(self.q() - q0)))


def trajectory(q0, q1, duration, count=21, names=ARM):
    t, p, v, a = min_jerk(q0, q1, duration, count)
    msg = JointTrajectory(joint_names=list(names))
    for k in range(count):
        msg.points.append(JointTrajectoryPoint(positions=list(p[k]), velocities=list(v[k]), accelerations=list(a[k]),
                                               time_from_start=rospy.Duration.from_sec(float(t[k]))))
    return msg


def wait_sim_time(t, what):
    wall = time.monotonic() + WALL
    while rospy.get_time() < t:
        if time.monotonic() > wall:
            raise AssertionError(f"sim time never reached {t:.2f} s ({what})")
        time.sleep(0.002)


class MotomanDriverTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("motoman_driver_client")
        cls.w = Watch()
        cls.pub = rospy.Publisher(NS + "/joint_path_command", JointTrajectory, queue_size=10)
        for s in ("robot_enable", "robot_disable", "stop_motion", "joint_path_command"):
            rospy.wait_for_service(NS + "/" + s, timeout=WALL)
        cls.enable = rospy.ServiceProxy(NS + "/robot_enable", Trigger)
        cls.disable = rospy.ServiceProxy(NS + "/robot_disable", Trigger)
        cls.stop = rospy.ServiceProxy(NS + "/stop_motion", StopMotion)
        cls.path_srv = rospy.ServiceProxy(NS + "/joint_path_command", CmdJointTrajectory)
        cls.ac = actionlib.SimpleActionClient(NS + "/joint_trajectory_action", FollowJointTrajectoryAction)
        assert cls.ac.wait_for_server(rospy.Duration(WALL)), "no joint_trajectory_action"
        end = time.monotonic() + WALL
        while cls.pub.get_num_connections() == 0 and time.monotonic() < end:
            time.sleep(0.01)
        cls.w.wait_status(lambda s: True, "a first message")
        cls.w.q()

    def send(self, msg):
        since = self.w.mark()
        self.pub.publish(msg)
        return since

    def assert_refused(self, msg, text):
        """``msg`` published on joint_path_command: the driver logs ``text`` (ERROR) and the arm does not move."""
        since = self.send(msg)
        self.assertTrue(self.w.wait_log(text, since, Log.ERROR), f"no '{text}' in {self.w.texts(since)}")
        self.assertLess(self.w.still(), 1e-3)

    def move(self, dq, duration=2.0):
        q0 = self.w.q()
        q1 = q0 + np.asarray(dq)
        return q0, q1, trajectory(q0, q1, duration)

    def wait_motion_done(self, since):
        """robot_status in_motion went TRUE and back to FALSE."""
        end = time.monotonic() + WALL
        while time.monotonic() < end:
            with self.w.lock:
                seen = list(self.w.status_seen)
            if TriState.TRUE in seen and seen[-1] == TriState.FALSE:
                return
            time.sleep(0.01)
        raise AssertionError(f"in_motion never went TRUE then FALSE ({self.w.texts(since)})")

    # ---------------------------------------------------------------- the interface
    def test_01_interface_and_disabled_at_start(self):
        with self.w.lock:
            js, fb = self.w.js, self.w.fb
        self.assertEqual(js[1], ARM)                       # the 7 arm joints, not the simulator's 9
        self.assertEqual(list(fb.joint_names), ARM)
        np.testing.assert_allclose(fb.actual.positions, js[2], atol=0.05)
        st = self.w.wait_status(lambda s: True, "status")
        self.assertEqual(st.mode.val, 2)                   # AUTO (MotoROS: PLAY)
        self.assertEqual(st.drives_powered.val, TriState.FALSE)
        self.assertEqual(st.motion_possible.val, TriState.FALSE)
        self.assertEqual(st.in_error.val, TriState.FALSE)
        # motoman_driver has no joint_command subscriber (no streaming): a publisher there reaches nobody
        _, subs, _ = rosgraph.Master("/probe").getSystemState()
        self.assertNotIn(NS + "/joint_command", {t for t, nodes in subs if nodes})
        self.assertIn(NS + "/joint_path_command", {t for t, nodes in subs if nodes})

    def test_02_motion_waits_for_robot_enable(self):
        _, _, msg = self.move([0.1, 0, 0, 0, 0, 0, 0])
        self.assert_refused(msg, mr.MSG_NOT_READY)
        r = self.enable()
        self.assertTrue(r.success)
        self.assertEqual(r.message, "Motoman robot is now enabled and will accept motion commands.")
        st = self.w.wait_status(lambda s: s.motion_possible.val == TriState.TRUE, "motion_possible TRUE")
        self.assertEqual(st.drives_powered.val, TriState.TRUE)

    # ---------------------------------------------------------------- acceptance rules (enabled)
    def test_03_start_position(self):
        q0, q1, msg = self.move([0.1, 0, 0, 0, 0, 0, 0])
        off = list(msg.points[0].positions)
        off[2] += 1e-3                                     # > start_pos_tol / 2 = 5e-5 rad
        msg.points[0].positions = off
        self.assert_refused(msg, "Validation failed: Trajectory doesn't start at current position.")

    def test_04_missing_velocity(self):
        _, _, msg = self.move([0.1, 0, 0, 0, 0, 0, 0])
        msg.points[0].velocities = []
        self.assert_refused(msg, "Validation failed: Missing velocity data for trajectory pt 0")
        _, _, msg = self.move([0.1, 0, 0, 0, 0, 0, 0])
        msg.points[7].velocities = []
        self.assert_refused(msg, "Validation failed: Missing velocity data for trajectory pt 7")

    def test_05_time_stamps(self):
        _, _, msg = self.move([0.1, 0, 0, 0, 0, 0, 0])
        msg.points[3].time_from_start = rospy.Duration(0)
        self.assert_refused(msg, "Validation failed: Missing valid timestamp data for trajectory pt 3")

    def test_05b_time_not_after_previous_is_skipped_by_the_controller(self):
        # ROS side: only a zero time is refused; MotoROS does not interpolate a segment whose time does not
        # increase (MotionServer.c:1417-1432): the point is skipped with its console warning, the rest runs
        self.settle()
        q0, q1, msg = self.move([-0.05, 0, 0, 0, 0, 0.05, 0], 2.0)
        msg.points[10].time_from_start = rospy.Duration.from_sec(0.85)    # after 0.9 s of point 9
        since = self.send(msg)
        self.assertTrue(self.w.wait_log("Warning: Group 0 - Time difference between endTrajData (850) and "
                                        "startTrajData (900) is 0 or less.", since, Log.WARN), self.w.texts(since))
        self.wait_motion_done(since)
        np.testing.assert_allclose(self.w.q(), q1, atol=5e-3)

    def test_06_velocity_limit(self):
        _, _, msg = self.move([0.1, 0, 0, 0, 0, 0, 0])
        v = list(msg.points[5].velocities)
        v[6] = 7.0                                         # joint_t's URDF limit 6.9813 rad/s
        msg.points[5].velocities = v
        self.assert_refused(msg, "Validation failed: Max velocity exceeded for trajectory pt 5, joint 'joint_t'")

    def test_07_nine_joint_plan_refused(self):
        # the whole arm-gantry plan sent to the arm's driver: its joint set is not the driver's
        q = self.w.q()
        msg = trajectory(np.r_[1.0, -0.25, q], np.r_[1.0, -0.25, q + 0.05], 2.0,
                         names=["xgantry_baselink", "ytrackplate_xgantry"] + ARM)
        self.assert_refused(msg, "Validation failed: Trajectory doesn't start at current position.")

    def test_08_path_command_executes(self):
        q0, q1, msg = self.move([-0.15, 0, 0, -0.1, 0, 0, 0], 2.0)
        since = self.send(msg)
        self.wait_motion_done(since)
        np.testing.assert_allclose(self.w.q(), q1, atol=5e-3)   # goal_threshold 0.01 (full range)
        self.assertLess(self.w.still(), 1e-3)
        self.assertNotIn(Log.ERROR, [lv for lv, _ in self.w.log[since:]])
        # the service form: answers SUCCESS (upstream always does) and runs the same way
        q0, q1, msg = self.move([0.15, 0, 0, 0.1, 0, 0, 0], 2.0)
        since = self.w.mark()
        self.assertEqual(self.path_srv(msg).code.val, 1)
        self.wait_motion_done(since)
        np.testing.assert_allclose(self.w.q(), q1, atol=5e-3)

    def test_09_action_client(self):
        q0, q1, msg = self.move([-0.1, 0.05, 0, 0, 0, 0, 0.2], 2.0)
        goal = FollowJointTrajectoryGoal(trajectory=msg)
        goal.goal_tolerance = [JointTolerance(name="joint_s", position=0.5)]
        goal.path_tolerance = [JointTolerance(name="joint_s", position=0.5)]
        goal.goal_time_tolerance = rospy.Duration(0.5)
        since = self.w.mark()
        self.ac.send_goal(goal)
        self.assertTrue(self.ac.wait_for_result(rospy.Duration(WALL)))
        self.assertEqual(self.ac.get_state(), GoalStatus.SUCCEEDED)
        np.testing.assert_allclose(self.w.q(), q1, atol=5e-3)
        for text in ("Ignoring goal time tolerance in action goal, may be supported in the future",
                     "Ignoring goal tolerance in action, using paramater tolerance of 0.01 instead",
                     "Ignoring goal path tolerance, option not supported by ROS-Industrial drivers"):
            self.assertTrue(self.w.wait_log(text, since, Log.WARN), text)
        # joints that are not the group's: rejected with INVALID_JOINTS
        bad = trajectory(q1[:6], q1[:6], 1.0, names=ARM[:6])
        self.ac.send_goal(FollowJointTrajectoryGoal(trajectory=bad))
        self.assertTrue(self.ac.wait_for_result(rospy.Duration(WALL)))
        self.assertEqual(self.ac.get_state(), GoalStatus.REJECTED)
        self.assertEqual(self.ac.get_result().error_code, -2)
        self.assertEqual(self.ac.get_goal_status_text(), "Joint names do not match")

    def test_10_action_goal_refused_by_the_streamer_stays_active(self):
        # the real driver: the action forwards the goal, the streamer refuses it in its log, the goal never ends
        q0, q1, msg = self.move([0.1, 0, 0, 0, 0, 0, 0], 1.0)
        msg.points[2].velocities = []
        since = self.w.mark()
        self.ac.send_goal(FollowJointTrajectoryGoal(trajectory=msg))
        self.assertTrue(self.w.wait_log("Validation failed: Missing velocity data for trajectory pt 2", since,
                                        Log.ERROR))
        wait_sim_time(rospy.get_time() + 2.0, "the goal's duration twice")
        self.assertEqual(self.ac.get_state(), GoalStatus.ACTIVE)
        self.assertLess(self.w.still(), 1e-3)
        self.ac.cancel_goal()
        self.assertTrue(self.ac.wait_for_result(rospy.Duration(WALL)))
        self.assertEqual(self.ac.get_state(), GoalStatus.PREEMPTED)

    def test_11_new_trajectory_while_moving_stops_the_arm(self):
        q0, q1, msg = self.move([-0.4, 0, 0, -0.3, 0, 0, 0], 20.0)
        since = self.send(msg)
        self._wait_progress(q0, q1, 0.3)
        q_now = self.w.q()
        self.pub.publish(trajectory(q_now, q_now - 0.05, 1.0))
        self.assertTrue(self.w.wait_log("Trajectory splicing not yet implemented, stopping current motion.", since,
                                        Log.ERROR))
        self.w.wait_status(lambda s: s.in_motion.val == TriState.FALSE, "in_motion FALSE after the stop")
        q_end = self.w.q()
        self.assertLess(self.w.still(), 1e-3)
        frac = (q_end[0] - q0[0]) / (q1[0] - q0[0])
        self.assertTrue(0.25 < frac < 0.9, f"stopped at {frac:.2f} of the path (neither the first nor a new goal)")

    def test_12_stop_motion_mid_path(self):
        q0, q1, msg = self.move([-0.4, 0, 0, -0.3, 0, 0, 0], 20.0)
        self.send(msg)
        self._wait_progress(q0, q1, 0.3)
        self.w.wait_status(lambda s: s.in_motion.val == TriState.TRUE, "in_motion TRUE")
        self.assertEqual(self.stop().code.val, 1)
        self.w.wait_status(lambda s: s.in_motion.val == TriState.FALSE, "in_motion FALSE after stop_motion")
        q_end = self.w.q()
        self.assertLess(self.w.still(), 1e-3)
        frac = (q_end[0] - q0[0]) / (q1[0] - q0[0])
        self.assertTrue(0.25 < frac < 0.9, f"stopped at {frac:.2f} of the path")
        # still enabled: the next trajectory (from where it stopped) runs
        self.assertEqual(self.w.status.motion_possible.val, TriState.TRUE)
        q0, q1, msg = self.move([0.05, 0, 0, 0, 0, 0, 0], 1.0)
        since = self.send(msg)
        self.wait_motion_done(since)
        np.testing.assert_allclose(self.w.q(), q1, atol=5e-3)

    def test_13_robot_disable(self):
        r = self.disable()
        self.assertTrue(r.success)
        self.assertEqual(r.message, "Motoman robot is now disabled and will NOT accept motion commands.")
        st = self.w.wait_status(lambda s: s.motion_possible.val == TriState.FALSE, "motion_possible FALSE")
        self.assertEqual(st.drives_powered.val, TriState.FALSE)
        _, _, msg = self.move([0.1, 0, 0, 0, 0, 0, 0])
        self.assert_refused(msg, mr.MSG_NOT_READY)
        self.assertTrue(self.enable().success)           # and the cycle again
        q0, q1, msg = self.move([0.05, 0, 0, 0, 0, 0, 0], 1.0)
        since = self.send(msg)
        self.wait_motion_done(since)
        np.testing.assert_allclose(self.w.q(), q1, atol=5e-3)

    def test_14_executor_with_motoman_semantics(self):
        # agsim_sim.executor's MoveIt-style controller_list entry for the SIA10D (config/controllers_gantry_sia10d.yaml)
        ex = Executor(controllers=parse_controller_list([dict(name="sia10d", action_ns="joint_trajectory_action",
                                                              default=True, semantics="motoman", joints=ARM)]))
        try:
            self.settle()
            q0, q1, msg = self.move([0.1, 0, 0.1, 0, 0, 0, 0], 2.0)
            out = ex.execute(msg)
            self.assertTrue(out.success, out.summary())
            self.assertLess(out.max_joint_error, 5e-3)
            # a plan the driver refuses (missing velocities): the goal stays ACTIVE, so the executor times out
            # on its wall-clock bound and cancels it, as it would on the real driver
            ex.timeout_factor, ex.margin = 1.0, 1.0
            q0, q1, msg = self.move([0.1, 0, 0, 0, 0, 0, 0], 1.0)
            msg.points[1].velocities = []
            since = self.w.mark()
            out = ex.execute(msg)
            self.assertEqual(out.error_name, "TIMEOUT", out.summary())
            self.assertTrue(self.w.wait_log("Validation failed: Missing velocity data for trajectory pt 1", since))
        finally:
            ex.close()

    def settle(self):
        """Wait until the arm holds still within the start tolerance (5e-5 rad over 0.5 s of sim time)."""
        end = time.monotonic() + WALL
        while self.w.still() > 5e-5:
            self.assertLess(time.monotonic(), end, "the arm never settled")

    def _wait_progress(self, q0, q1, frac):
        end = time.monotonic() + WALL
        while time.monotonic() < end:
            if (self.w.q()[0] - q0[0]) / (q1[0] - q0[0]) >= frac:
                return
        raise AssertionError(f"the arm never reached {frac:.0%} of the path")


if __name__ == "__main__":
    rostest.rosrun("agsim_sim", "motoman_driver", MotomanDriverTest, sys.argv)
