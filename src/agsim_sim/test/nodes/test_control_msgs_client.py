#!/usr/bin/env python3
"""rostest: a client built ONLY against upstream control_msgs types (plus actionlib, trajectory_msgs, sensor_msgs;
nothing of agsim's) commands the simulator, as MoveIt, rqt_joint_trajectory_controller or a ros_control user
script would: actionlib.SimpleActionClient with control_msgs.msg.FollowJointTrajectoryAction."""
import time
import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from control_msgs.msg import (FollowJointTrajectoryAction, FollowJointTrajectoryGoal, FollowJointTrajectoryResult,
                              JointTrajectoryControllerState)
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectoryPoint

ACTION = "/arm_gantry_controller/follow_joint_trajectory"
JOINTS = ["xgantry_baselink", "ytrackplate_xgantry", "joint_s", "joint_l", "joint_e", "joint_u", "joint_r", "joint_b",
          "joint_t"]


def wait_wall(pred, timeout):
    deadline = time.monotonic() + timeout
    while not pred() and time.monotonic() < deadline:
        time.sleep(0.02)
    return pred()


class TestControlMsgsClient(unittest.TestCase):
    def test_upstream_client_commands_the_sim(self):
        rospy.init_node("test_control_msgs_client")
        js, state = [], []
        rospy.Subscriber("/joint_states", JointState, js.append, queue_size=1)
        rospy.Subscriber("/arm_gantry_controller/state", JointTrajectoryControllerState, state.append, queue_size=1)
        client = actionlib.SimpleActionClient(ACTION, FollowJointTrajectoryAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(30.0)), "no FollowJointTrajectory server")
        self.assertTrue(wait_wall(lambda: js and state, 30.0), "no /joint_states or controller state")
        self.assertEqual(list(state[-1].joint_names), JOINTS)
        q0 = dict(zip(js[-1].name, js[-1].position))
        start = [q0[j] for j in JOINTS]
        goal_q = list(start)
        goal_q[0] += 0.2      # 0.2 m along the gantry's x axis in 3 s, at rest at both ends
        goal = FollowJointTrajectoryGoal()
        goal.trajectory.joint_names = JOINTS
        for t, s in [(1.5, 0.5), (3.0, 1.0)]:
            goal.trajectory.points.append(JointTrajectoryPoint(
                positions=[a + s * (b - a) for a, b in zip(start, goal_q)],
                velocities=[0.0] * 9 if s == 1.0 else [0.0 + (0.2 / 1.5 if j == 0 else 0.0) for j in range(9)],
                time_from_start=rospy.Duration.from_sec(t)))
        goal.goal_time_tolerance = rospy.Duration.from_sec(2.0)
        client.send_goal(goal)
        done = (GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.REJECTED)
        self.assertTrue(wait_wall(lambda: client.get_state() in done, 60.0), "no result")
        res = client.get_result()
        self.assertEqual(client.get_state(), GoalStatus.SUCCEEDED, res.error_string)
        self.assertEqual(res.error_code, FollowJointTrajectoryResult.SUCCESSFUL)
        self.assertEqual(type(res).__slots__, ["error_code", "error_string"])
        n = len(js)
        self.assertTrue(wait_wall(lambda: len(js) > n, 5.0))
        q1 = dict(zip(js[-1].name, js[-1].position))
        self.assertAlmostEqual(q1["xgantry_baselink"], goal_q[0], delta=0.01)   # the controller's goal tolerance
        # a goal the server must refuse, with the upstream code
        bad = FollowJointTrajectoryGoal()
        bad.trajectory.joint_names = JOINTS[:-1] + ["joint_x"]
        bad.trajectory.points.append(JointTrajectoryPoint(positions=start, time_from_start=rospy.Duration(1.0)))
        client.send_goal(bad)
        self.assertTrue(wait_wall(lambda: client.get_state() == GoalStatus.REJECTED, 10.0))
        self.assertEqual(client.get_result().error_code, FollowJointTrajectoryResult.INVALID_JOINTS)


if __name__ == "__main__":
    rostest.rosrun("agsim_sim", "test_control_msgs_client", TestControlMsgsClient)
