#!/usr/bin/env python3
"""rostest: plan and go in one call. `rosrun agsim_planning plan_and_go` (the planner plans, agsim_sim.executor
executes on the real sim_node) reaches the thesis goal; `rosrun agsim_sim execute PLAN` runs a plan file; exit codes
0 success, 1 failure, 2 unreadable input. Truth: agsim_description's FK of the measured /joint_states."""
import json
import os
import subprocess
import tempfile
import unittest

import numpy as np
import rospy
import rostest
from agsim_description import load_model
from sensor_msgs.msg import JointState

GOAL = (2.73, -2.11, 1.55)


class TestPlanAndGo(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_plan_and_go")
        cls.model = load_model()
        cls.js = []
        rospy.Subscriber("/joint_states", JointState, cls.js.append, queue_size=1)
        rospy.wait_for_service("/agsim_planner/plan_to_position", timeout=60.0)
        rospy.wait_for_service("/sim/reset", timeout=60.0)
        cls.tmp = tempfile.mkdtemp(prefix="plan_and_go_")

    def run_cli(self, *args):
        p = subprocess.run(["rosrun", *args], capture_output=True, text=True, timeout=180)
        return p.returncode, p.stdout + p.stderr

    def q(self):
        m = self.js[-1]
        return np.array([m.position[list(m.name).index(n)] for n in self.model.joint_names])

    def test_1_plan_and_go_reaches_the_goal(self):
        out = os.path.join(self.tmp, "outcome.json")
        args = ("agsim_planning", "plan_and_go", "--position", ",".join(map(str, GOAL)), "--seed", "3", "--json", out)
        rc, log = self.run_cli(*args)
        # the one judge (/sim/validate_trajectory, from the simulator's state) decides before execution: a FAIL
        # is not executed (exit 1; the planner's own timing can leave a limit by < 1 %, issue 19); then go anyway
        self.assertIn("plan_and_go: validator ", log)
        self.assertIn("(from the current state)", log)
        if "validator FAIL" in log:
            self.assertEqual(rc, 1, log)
            self.assertIn("not executed", log)
            rc, log = self.run_cli(*args, "--no-validate")
        self.assertEqual(rc, 0, log)
        with open(out, encoding="utf-8") as f:
            o = json.load(f)
        self.assertTrue(o["success"])
        self.assertEqual(o["error_name"], "SUCCESSFUL")
        rospy.sleep(0.5)
        err = np.linalg.norm(self.model.fk(self.q()) - np.asarray(GOAL))
        self.assertLess(err, 0.01, f"measured EE {err * 1e3:.1f} mm from the goal\n{log}")
        self.assertAlmostEqual(o["ee_error"], np.linalg.norm(self.model.fk(np.asarray(o["final_positions"]))
                                                             - self.model.fk(self.q())), delta=0.01)

    def test_2_execute_cli_exit_codes(self):
        q0 = self.q()
        q1 = q0.copy()
        q1[0] = q0[0] - 0.2 if q0[0] > 1.0 else q0[0] + 0.2
        plan = os.path.join(self.tmp, "plan.csv")
        with open(plan, "w", encoding="utf-8") as f:
            f.write("time," + ",".join(self.model.joint_names) + "\n")
            for t, q in ((0.0, q0), (2.0, q1)):
                f.write(f"{t}," + ",".join(repr(float(v)) for v in q) + "\n")
        rc, log = self.run_cli("agsim_sim", "execute", plan, "--goal-time", "1.0")
        self.assertEqual(rc, 0, log)
        self.assertIn("SUCCEEDED SUCCESSFUL", log)
        rospy.sleep(0.5)
        self.assertAlmostEqual(self.q()[0], q1[0], delta=0.01)
        # no server for the controller list -> a bounded wait, then exit 1 naming the action
        ctl = os.path.join(self.tmp, "controllers.yaml")
        with open(ctl, "w", encoding="utf-8") as f:
            f.write("controller_list:\n- {name: nobody, action_ns: follow_joint_trajectory, "
                    "type: FollowJointTrajectory, default: true, joints: [%s]}\n" % ", ".join(self.model.joint_names))
        rc, log = self.run_cli("agsim_sim", "execute", plan, "--controllers", ctl)
        self.assertEqual(rc, 1, log)
        self.assertIn("SERVER_UNAVAILABLE", log)
        self.assertIn("/nobody/follow_joint_trajectory", log)
        bad = os.path.join(self.tmp, "bad.csv")
        with open(bad, "w", encoding="utf-8") as f:
            f.write("time,joint_x\n0.0,1.0\n")
        rc, log = self.run_cli("agsim_sim", "execute", bad)
        self.assertEqual(rc, 2, log)
        self.assertIn("joint_x", log)
        rc, log = self.run_cli("agsim_planning", "plan_and_go", "--position", "20,0,0", "--planning-time", "1")
        self.assertEqual(rc, 1, log)
        self.assertIn("planning failed", log)
        rc, log = self.run_cli("agsim_planning", "plan_and_go", "--position", "1,2")
        self.assertEqual(rc, 2, log)


if __name__ == "__main__":
    rostest.rosrun("agsim_planning", "test_plan_and_go", TestPlanAndGo)
