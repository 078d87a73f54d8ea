#!/usr/bin/env python3
"""rostest of the agsim planning node: thesis target reaching with RRTConnect over 20 seeds (all
succeed, dense re-check clean, final end effector within 1 mm, checked with agsim_description's
own FK), the Cartesian ellipse (fraction >= 0.95), bad input and extra obstacles."""
import math
import unittest

import actionlib
import numpy as np
import rospy
import rostest
from agsim_description import load_model
from agsim_sim.msg import FollowJointTrajectoryAction, FollowJointTrajectoryResult
from agsim_planning.msg import Obstacle
from agsim_planning.srv import (CheckTrajectory, PlanCartesianPath, PlanToJointGoal,
                                PlanToPosition, SetObstacles)
from geometry_msgs.msg import Point
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker

NS = "/agsim_planner/"
JOINTS = ["xgantry_baselink", "ytrackplate_xgantry", "joint_s", "joint_l", "joint_e",
          "joint_u", "joint_r", "joint_b", "joint_t"]
START = [0.25, -0.25, 3.1415, 0.9494, 0.0, 2.3, 0.0, -1.5, 0.0]
GOAL = (2.73, -2.11, 1.55)


def start_state(q=START):
    return JointState(name=JOINTS, position=list(q))


def ellipse(p0, T=100, a=0.6, b=0.25):
    """The AICO experiments' ellipse (agsim_aico.arm.ellipse_reference): centre p0 + (a, 0, 0),
    semi-axes a (x) and b (y) in the start's horizontal plane, starting and ending at p0; the
    waypoints are its T points after p0 (srv/README.md)."""
    s = np.linspace(0.0, 1.0, T + 1)
    c = np.asarray(p0, float) + np.array([a, 0.0, 0.0])
    pts = c + np.stack([-a * np.cos(2 * np.pi * s), -b * np.sin(2 * np.pi * s), 0 * s], axis=1)
    try:  # the same reference as AICO's when that package is importable
        from agsim_aico.arm import ellipse_reference
    except ImportError:
        ellipse_reference = None
    if ellipse_reference is not None:
        assert np.allclose(ellipse_reference(p0, T, a, b), pts), "ellipse differs from agsim_aico's"
    return [Point(*p) for p in pts[1:]]


class PlanningNodeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_planning_node")
        for name in ("plan_to_position", "plan_to_joint_goal", "plan_cartesian_path", "set_obstacles",
                     "clear_obstacles", "check_trajectory"):
            rospy.wait_for_service(NS + name, timeout=30.0)
        cls.plan_pos = rospy.ServiceProxy(NS + "plan_to_position", PlanToPosition)
        cls.plan_joint = rospy.ServiceProxy(NS + "plan_to_joint_goal", PlanToJointGoal)
        cls.plan_cart = rospy.ServiceProxy(NS + "plan_cartesian_path", PlanCartesianPath)
        cls.set_obs = rospy.ServiceProxy(NS + "set_obstacles", SetObstacles)
        cls.clear_obs = rospy.ServiceProxy(NS + "clear_obstacles", Trigger)
        cls.check = rospy.ServiceProxy(NS + "check_trajectory", CheckTrajectory)
        cls.model = load_model()
        cls.markers = []
        rospy.Subscriber(NS + "ee_path", Marker, cls.markers.append)
        # a stand-in for the simulator's controller: accepts every goal and records it
        cls.goals = []
        cls.server = actionlib.SimpleActionServer("/arm_gantry_controller/follow_joint_trajectory",
                                                  FollowJointTrajectoryAction, cls.execute_cb, auto_start=False)
        cls.server.start()

    @classmethod
    def execute_cb(cls, goal):
        cls.goals.append(goal)
        cls.server.set_succeeded(FollowJointTrajectoryResult(error_code=0, error_string=""))

    def assert_trajectory_ok(self, traj):
        self.assertEqual(list(traj.joint_names), JOINTS)
        times = [p.time_from_start.to_sec() for p in traj.points]
        self.assertTrue(all(b > a for a, b in zip(times, times[1:])), "times not strictly increasing")
        chk = self.check(trajectory=traj, resolution=0.0)
        self.assertTrue(chk.valid, chk.message)
        self.assertLess(chk.resolution, 0.05)

    def test_thesis_target_reaching_20_seeds(self):
        for seed in range(1, 21):
            res = self.plan_pos(start_state=start_state(), planner="RRTConnect", allowed_planning_time=5.0,
                                seed=seed, goal_position=Point(*GOAL))
            self.assertTrue(res.success, "seed %d: %s" % (seed, res.message))
            self.assert_trajectory_ok(res.trajectory)
            q_end = res.trajectory.points[-1].positions
            err = np.linalg.norm(np.asarray(self.model.fk(q_end)) - np.asarray(GOAL))
            self.assertLess(err, 1e-3, "seed %d: final EE %.4f m from the goal" % (seed, err))
            self.assertGreater(res.ee_path_length, 0.0)
            self.assertGreater(res.joint_path_length, 0.0)

    def test_cartesian_ellipse(self):
        p0 = self.model.fk(START)
        res = self.plan_cart(start_state=start_state(), allowed_planning_time=10.0, waypoints=ellipse(p0),
                             eef_step=0.01, min_fraction=0.95)
        self.assertTrue(res.success, res.message)
        self.assertGreaterEqual(res.fraction, 0.95, res.message)
        self.assert_trajectory_ok(res.trajectory)

    def test_joint_goal_and_obstacle(self):
        goal = list(START)
        goal[0] = 1.993
        box = Obstacle(name="block", type=Obstacle.BOX, dimensions=[0.1, 0.6, 0.6])
        box.pose.position = Point(1.8, -2.11, 1.5)
        box.pose.orientation.w = 1.0
        self.assertTrue(self.set_obs(obstacles=[box]).success)
        try:
            res = self.plan_joint(start_state=start_state(), goal_positions=goal, seed=3,
                                  allowed_planning_time=10.0)
            self.assertTrue(res.success, res.message)
            self.assert_trajectory_ok(res.trajectory)
        finally:
            self.assertTrue(self.clear_obs().success)

    def test_joint_states_start_marker_and_execute(self):
        pub = rospy.Publisher("/joint_states", JointState, queue_size=1, latch=True)
        pub.publish(start_state())
        goal = list(START)
        goal[1] = 0.2
        del self.markers[:]
        deadline = rospy.get_time() + 10.0
        while True:  # until the node has the latched /joint_states
            res = self.plan_joint(start_state=JointState(), goal_positions=goal, execute=True, seed=5)
            if res.success or rospy.get_time() > deadline:
                break
            self.assertIn("/joint_states", res.message)
            rospy.sleep(0.2)
        self.assertTrue(res.success, res.message)
        self.assertAlmostEqual(res.trajectory.points[0].positions[1], START[1], places=6)
        self.assertTrue(res.executed, res.execution_message)
        self.assertEqual(list(self.goals[-1].trajectory.joint_names), JOINTS)
        self.assertEqual(len(self.goals[-1].trajectory.points), len(res.trajectory.points))
        deadline = rospy.get_time() + 5.0
        fk_end = self.model.fk(goal)
        while rospy.get_time() < deadline and not (
                self.markers and self.markers[-1].points
                and math.dist(self._xyz(self.markers[-1].points[-1]), fk_end) < 1e-3):
            rospy.sleep(0.05)
        self.assertTrue(self.markers, "no marker on ~ee_path")
        mk = self.markers[-1]
        self.assertEqual(mk.type, Marker.LINE_STRIP)
        self.assertEqual(mk.header.frame_id, "world")
        self.assertGreaterEqual(len(mk.points), 2)
        self.assertLess(math.dist(self._xyz(mk.points[-1]), fk_end), 1e-3)

    @staticmethod
    def _xyz(p):
        return (p.x, p.y, p.z)

    def test_bad_input(self):
        goal = list(START)
        goal[0] = 1.993
        cases = [
            (dict(planner="KPIECE"), "unknown planner"),
            (dict(allowed_planning_time=-1.0), "allowed_planning_time"),
            (dict(allowed_planning_time=float("nan")), "allowed_planning_time"),
        ]
        for kw, needle in cases:
            res = self.plan_joint(start_state=start_state(), goal_positions=goal, **kw)
            self.assertFalse(res.success)
            self.assertIn(needle, res.message)
        bad = list(goal)
        bad[3] = float("nan")
        res = self.plan_joint(start_state=start_state(), goal_positions=bad)
        self.assertFalse(res.success)
        self.assertIn("not finite", res.message)
        in_wall = [0.2648, 0.6784, 3.1415, 0.2835, -0.0151, 0.493, -0.0013, -0.4167, 0.0]
        res = self.plan_joint(start_state=start_state(), goal_positions=in_wall)
        self.assertFalse(res.success)
        self.assertIn("goal configuration is in collision", res.message)
        res = self.plan_joint(start_state=start_state(in_wall), goal_positions=goal)
        self.assertFalse(res.success)
        self.assertIn("start_state is in collision", res.message)
        t0 = rospy.get_time()
        res = self.plan_pos(start_state=start_state(), goal_position=Point(20.0, 0.0, 0.0),
                            allowed_planning_time=1.0)
        self.assertFalse(res.success)
        self.assertIn("unreachable", res.message)
        self.assertLess(rospy.get_time() - t0, 3.0)
        res = self.plan_pos(start_state=start_state(), goal_position=Point(float("nan"), 0.0, 0.0))
        self.assertFalse(res.success)
        res = self.set_obs(obstacles=[Obstacle(name="x", type=7, dimensions=[1.0])])
        self.assertFalse(res.success)
        self.assertIn("type", res.message)
        # the node keeps serving
        res = self.plan_joint(start_state=start_state(), goal_positions=goal, seed=1)
        self.assertTrue(res.success, res.message)


if __name__ == "__main__":
    rostest.rosrun("agsim_planning", "test_planning_node", PlanningNodeTest)
