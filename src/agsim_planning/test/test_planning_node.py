#!/usr/bin/env python3
"""rostest of the agsim planning node: thesis target reaching with RRTConnect over 20 seeds (all
succeed, dense re-check clean, final end effector within 1 mm, checked with agsim_description's
own FK), the Cartesian ellipse (fraction >= 0.95), bad input and extra obstacles."""
import math
import unittest

import numpy as np
import rospy
import rostest
from agsim_description import load_model
from agsim_msgs.msg import Obstacle
from agsim_msgs.srv import CheckTrajectory, PlanCartesianPath, PlanToJointGoal, PlanToPosition, SetObstacles
from geometry_msgs.msg import Point, Pose, Quaternion
from sensor_msgs.msg import JointState
from shape_msgs.msg import SolidPrimitive
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker

NS = "/agsim_planner/"
JOINTS = ["xgantry_baselink", "ytrackplate_xgantry", "joint_s", "joint_l", "joint_e",
          "joint_u", "joint_r", "joint_b", "joint_t"]
START = [0.25, -0.25, 3.1415, 0.9494, 0.0, 2.3, 0.0, -1.5, 0.0]
GOAL = (2.73, -2.11, 1.55)


def start_state(q=START):
    return JointState(name=JOINTS, position=list(q))


def obstacle(name, shape_type, dimensions, centre):
    """An agsim_msgs/Obstacle as a MoveIt user sends a primitive (shape_msgs/SolidPrimitive + pose)."""
    return Obstacle(name=name, shape=SolidPrimitive(type=shape_type, dimensions=list(dimensions)),
                    pose=Pose(position=Point(*centre), orientation=Quaternion(w=1.0)))


def ellipse(p0, T=100, a=0.6, b=0.25):
    """The AICO experiments' ellipse (agsim_aico.arm.ellipse_reference): centre p0 + (a, 0, 0),
    semi-axes a (x) and b (y) in the start's horizontal plane, starting and ending at p0; the
    waypoints are its T points after p0 (README.md)."""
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
        box = obstacle("block", SolidPrimitive.BOX, [0.1, 0.6, 0.6], (1.8, -2.11, 1.5))
        self.assertTrue(self.set_obs(obstacles=[box]).success)
        try:
            res = self.plan_joint(start_state=start_state(), goal_positions=goal, seed=3,
                                  allowed_planning_time=10.0)
            self.assertTrue(res.success, res.message)
            self.assert_trajectory_ok(res.trajectory)
        finally:
            self.assertTrue(self.clear_obs().success)

    def test_cylinder_obstacle(self):
        """A thin SolidPrimitive CYLINDER ([height, radius], axis along the pose's z) standing 0.5 m under the end
        effector blocks the start exactly when its height reaches the tip: height 0.8 (top 0.1 m below) is free,
        1.2 (top 0.1 m above) is a collision; read the other way round (a 0.02 m high disc) neither would."""
        p0 = self.model.fk(START)
        goal = list(START)
        goal[0] = 1.993
        centre = (p0[0], p0[1], p0[2] - 0.5)
        for height, free in [(0.8, True), (1.2, False)]:
            cyl = obstacle("post", SolidPrimitive.CYLINDER, [height, 0.02], centre)
            self.assertTrue(self.set_obs(obstacles=[cyl]).success)
            try:
                res = self.plan_joint(start_state=start_state(), goal_positions=goal, seed=2)
                if free:
                    self.assertNotIn("start_state is in collision", res.message)
                else:
                    self.assertFalse(res.success)
                    self.assertIn("start_state is in collision", res.message)
            finally:
                self.assertTrue(self.clear_obs().success)

    def test_joint_states_start_and_marker(self):
        pub = rospy.Publisher("/joint_states", JointState, queue_size=1, latch=True)
        pub.publish(start_state())
        goal = list(START)
        goal[1] = 0.2
        del self.markers[:]
        deadline = rospy.get_time() + 10.0
        while True:  # until the node has the latched /joint_states
            res = self.plan_joint(start_state=JointState(), goal_positions=goal, seed=5)
            if res.success or rospy.get_time() > deadline:
                break
            self.assertIn("/joint_states", res.message)
            rospy.sleep(0.2)
        self.assertTrue(res.success, res.message)
        self.assertAlmostEqual(res.trajectory.points[0].positions[1], START[1], places=6)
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
        for shape, needle in [(SolidPrimitive(type=7, dimensions=[1.0]), "shape.type"),
                              (SolidPrimitive(type=SolidPrimitive.CONE, dimensions=[1.0, 0.1]), "shape.type"),
                              (SolidPrimitive(type=SolidPrimitive.CYLINDER, dimensions=[1.0]), "shape.dimensions"),
                              (SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[1.0, -1.0, 1.0]), "dimensions")]:
            res = self.set_obs(obstacles=[Obstacle(name="x", shape=shape, pose=Pose(orientation=Quaternion(w=1.0)))])
            self.assertFalse(res.success, shape)
            self.assertIn(needle, res.message)
        # the node keeps serving
        res = self.plan_joint(start_state=start_state(), goal_positions=goal, seed=1)
        self.assertTrue(res.success, res.message)


if __name__ == "__main__":
    rostest.rosrun("agsim_planning", "test_planning_node", PlanningNodeTest)
