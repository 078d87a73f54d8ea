#!/usr/bin/env python3
"""Fault suite of the planning node (issue 13): every bad request of rows 4-8 and 11 gets a clear
refusal through the service naming the field and the bound, and the node keeps serving; the node
killed during a request makes the call fail (not hang), and a restarted node serves again; the worst
accepted requests keep the node's peak memory (VmHWM) under the stated bound (request_limits.h)."""
import os
import signal
import subprocess
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import Point, Pose, Quaternion
from sensor_msgs.msg import JointState
from shape_msgs.msg import SolidPrimitive
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from agsim_msgs.msg import Obstacle
from agsim_msgs.srv import CheckTrajectory, PlanCartesianPath, PlanToJointGoal, SetObstacles

NS = "/agsim_planner/"
JOINTS = ["xgantry_baselink", "ytrackplate_xgantry", "joint_s", "joint_l", "joint_e",
          "joint_u", "joint_r", "joint_b", "joint_t"]
START = [0.25, -0.25, 3.1415, 0.9494, 0.0, 2.3, 0.0, -1.5, 0.0]
GOAL = [1.993] + START[1:]
P0 = (0.9868, -2.1101, 1.5580)  # end effector at START (arm_gantry_facts.md)
MEMORY_BOUND = 1 << 30  # bytes: agsim_planning/request_limits.h kMemoryBoundBytes
X_LOWER = 0.25  # xgantry_baselink's lower position limit


def spline_min(traj, j, samples=64):
    """Lowest position of joint j on the quintic splines between the points (solved from the six
    boundary conditions, as ros_controllers' quintic_spline_segment.h draws them)."""
    lo = np.inf
    for a, b in zip(traj.points, traj.points[1:]):
        T = (b.time_from_start - a.time_from_start).to_sec()
        M = np.array([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 2, 0, 0, 0],
                      [1, T, T ** 2, T ** 3, T ** 4, T ** 5], [0, 1, 2 * T, 3 * T ** 2, 4 * T ** 3, 5 * T ** 4],
                      [0, 0, 2, 6 * T, 12 * T ** 2, 20 * T ** 3]])
        c = np.linalg.solve(M, [a.positions[j], a.velocities[j], a.accelerations[j], b.positions[j],
                                b.velocities[j], b.accelerations[j]])
        t = np.linspace(0.0, T, samples + 1)
        lo = min(lo, float(np.polyval(c[::-1], t).min()))
    return lo


def start_state(q=START):
    return JointState(name=JOINTS, position=list(q))


def trajectory(configs, dt=1.0):
    return JointTrajectory(joint_names=JOINTS, points=[
        JointTrajectoryPoint(positions=list(q), time_from_start=rospy.Duration((k + 1) * dt))
        for k, q in enumerate(configs)])


def vm_hwm(pid):
    """Peak resident set size (bytes) of a process, from /proc/<pid>/status."""
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError("no VmHWM")


class PlannerProcess:
    """planner_node started (and ended) by this test, so it can be killed and restarted."""

    def __init__(self):
        import roslib.packages
        self.exe = roslib.packages.find_node("agsim_planning", "planner_node")[0]
        self.proc = None

    def start(self, timeout=60.0):
        self.proc = subprocess.Popen([self.exe, "__name:=agsim_planner"], stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
        for name in ("plan_to_joint_goal", "plan_cartesian_path", "set_obstacles", "check_trajectory"):
            rospy.wait_for_service(NS + name, timeout=timeout)
        return self.proc.pid

    def kill(self):
        if self.proc and self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGKILL)
            self.proc.wait(timeout=30.0)


class PlanningFaultsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_planning_faults")
        cls.node = PlannerProcess()
        cls.pid = cls.node.start()
        cls.connect()

    @classmethod
    def connect(cls):
        cls.plan_joint = rospy.ServiceProxy(NS + "plan_to_joint_goal", PlanToJointGoal)
        cls.plan_cart = rospy.ServiceProxy(NS + "plan_cartesian_path", PlanCartesianPath)
        cls.set_obs = rospy.ServiceProxy(NS + "set_obstacles", SetObstacles)
        cls.check = rospy.ServiceProxy(NS + "check_trajectory", CheckTrajectory)

    @classmethod
    def tearDownClass(cls):
        cls.node.kill()

    def assert_alive(self):
        r = self.plan_joint(start_state=start_state(), goal_positions=GOAL, planner="RRTConnect", seed=3,
                            allowed_planning_time=5.0)
        self.assertTrue(r.success, r.message)

    # row 3: the Cartesian square from the thesis start; the x gantry rests on its 0.25 m limit on the
    # first leg: no spline the controller draws may dip below it
    def test_cartesian_square_splines_within_position_limits(self):
        a = 0.3
        wps = [Point(P0[0], P0[1] + a, P0[2]), Point(P0[0] + a, P0[1] + a, P0[2]), Point(P0[0] + a, P0[1], P0[2]),
               Point(*P0)]
        r = self.plan_cart(start_state=start_state(), waypoints=wps, allowed_planning_time=10.0)
        self.assertTrue(r.success, r.message)
        self.assertGreater(r.fraction, 0.99, r.message)
        self.assertGreaterEqual(spline_min(r.trajectory, 0), X_LOWER - 1e-9)

    # rows 4, 5, 8: resolution bounded, never valid unchecked, empty trajectory refused
    def test_check_trajectory_bounds(self):
        traj = trajectory([START, GOAL])
        for res in (1e-9, 1e-10, -1.0):
            r = self.check(trajectory=traj, resolution=res)
            self.assertFalse(r.valid, res)
            self.assertIn("resolution", r.message)
            self.assertIn("0.0001", r.message)
        r = self.check(trajectory=JointTrajectory(joint_names=JOINTS), resolution=0.0)
        self.assertFalse(r.valid)
        self.assertIn("empty", r.message)
        swing = [START[:2] + [3.0 if k % 2 else -3.0] + START[3:] for k in range(40)]
        r = self.check(trajectory=trajectory(swing), resolution=1e-4)
        self.assertFalse(r.valid)
        self.assertIn("not checked", r.message)
        self.assertTrue(self.check(trajectory=traj, resolution=0.0).valid)
        self.assert_alive()

    # row 4: obstacle sizes bounded below, with a clear refusal; row 5: a sphere on the path is found
    def test_obstacle_bounds(self):
        mid = ((P0[0] + P0[0] + 1.743) / 2, P0[1], P0[2])

        def sphere(r):
            return Obstacle(name="ball", shape=SolidPrimitive(type=SolidPrimitive.SPHERE, dimensions=[r]),
                            pose=Pose(position=Point(*mid), orientation=Quaternion(0, 0, 0, 1)))
        for r in (1e-7, 1e-10):
            res = self.set_obs(obstacles=[sphere(r)])
            self.assertFalse(res.success)
            self.assertIn("dimensions", res.message)
            self.assertIn("0.001", res.message)
        # the smallest accepted obstacle: the dense re-check at its 0.5 mm stays within the request's time
        tiny = sphere(0.0005)
        tiny.pose.position = Point(P0[0] + 1.0, P0[1] + 0.5, P0[2] + 0.4)
        self.assertTrue(self.set_obs(obstacles=[tiny]).success)
        r = self.plan_joint(start_state=start_state(), goal_positions=GOAL, planner="RRTConnect", seed=5,
                            allowed_planning_time=2.0)
        self.assertTrue(r.success, r.message)
        print(f"plan with a 1 mm sphere (dense re-check 0.5 mm), allowed 2 s: {r.planning_time:.2f} s")
        res = self.set_obs(obstacles=[sphere(0.05)])
        self.assertTrue(res.success, res.message)
        try:
            r = self.check(trajectory=trajectory([START, GOAL]), resolution=0.0)
            self.assertFalse(r.valid)
            self.assertIn("ball", r.message)
        finally:
            self.set_obs(obstacles=[])
        self.assert_alive()

    # rows 6, 7: eef_step bounded below; an unknown planner refused in plan_cartesian_path
    def test_cartesian_bounds(self):
        wps = [Point(P0[0] + 0.3, P0[1], P0[2])]
        for step in (1e-9, 1e-12):
            r = self.plan_cart(start_state=start_state(), waypoints=wps, eef_step=step)
            self.assertFalse(r.success)
            self.assertIn("eef_step", r.message)
            self.assertIn("0.0001", r.message)
        r = self.plan_cart(start_state=start_state(), waypoints=wps, planner="KPIECE")
        self.assertFalse(r.success)
        self.assertIn("unknown planner 'KPIECE'", r.message)
        self.assertIn("RRTConnect, RRT, RRTstar, PRM", r.message)
        self.assert_alive()

    # row 11: a partial joint goal names the missing joints
    def test_partial_joint_goal(self):
        r = self.plan_joint(start_state=start_state(), goal_joint_names=JOINTS[:7], goal_positions=GOAL[:7])
        self.assertFalse(r.success)
        self.assertIn("missing joint(s) joint_b, joint_t", r.message)
        self.assert_alive()

    # the memory bound: the worst accepted requests keep the node's peak under 1 GiB
    def test_memory_bound_worst_accepted_requests(self):
        # the most targets a Cartesian path accepts (100000: 20 legs of 0.5 m at the smallest eef_step)
        wps = [Point(P0[0] + (0.5 if k % 2 == 0 else 0.0), P0[1], P0[2]) for k in range(20)]
        r = self.plan_cart(start_state=start_state(), waypoints=wps, eef_step=1e-4 * 1.0001,
                           allowed_planning_time=60.0)
        self.assertNotIn("at most", r.message)
        # the most points check_trajectory accepts, at the finest resolution
        many = trajectory([START] * 100000, dt=0.001)
        c = self.check(trajectory=many, resolution=1e-4)
        self.assertNotIn("at most", c.message)
        # the most obstacles
        obs = [Obstacle(name=f"o{k}", shape=SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.01, 0.01, 0.01]),
                        pose=Pose(position=Point(5.0 + 0.02 * k, 5.0, 0.0), orientation=Quaternion(0, 0, 0, 1)))
               for k in range(256)]
        self.assertTrue(self.set_obs(obstacles=obs).success)
        self.set_obs(obstacles=[])
        # RRTstar uses the whole planning time (its tree grows with it)
        self.plan_joint(start_state=start_state(), goal_positions=GOAL, planner="RRTstar", allowed_planning_time=10.0)
        peak = vm_hwm(self.node.proc.pid)
        print(f"planner_node peak resident memory (VmHWM) after the worst accepted requests: {peak / 2 ** 20:.0f} MiB "
              f"(Cartesian path: {r.message}; check: {c.message})")
        self.assertLess(peak, MEMORY_BOUND)

    # the planner killed during a request: the call fails (no hang); restarted, it serves again
    def test_zz_kill_during_request_then_restart(self):
        outcome = {}

        def call():
            try:
                outcome["reply"] = self.plan_joint(start_state=start_state(), goal_positions=GOAL,
                                                   planner="RRTstar", allowed_planning_time=30.0)
            except (rospy.ServiceException, rospy.ROSException) as e:
                outcome["error"] = str(e)
        t = threading.Thread(target=call, daemon=True)
        t.start()
        time.sleep(1.0)
        self.node.kill()
        t.join(timeout=20.0)  # a bound on the hang, far below the request's 30 s
        self.assertFalse(t.is_alive(), "the service call did not return after the node was killed")
        self.assertIn("error", outcome, outcome)
        type(self).pid = self.node.start()
        self.connect()
        self.assert_alive()


if __name__ == "__main__":
    rostest.rosrun("agsim_planning", "planning_faults", PlanningFaultsTest)
