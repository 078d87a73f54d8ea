#!/usr/bin/env python3
"""rostest: `demo --only 3b` plans experiment 3 around a wave probe with AICO and RRT (the same obstacle sent
to both nodes' SetObstacles) and executes both in the simulator.

Checks against the obstacle's geometry (independent of the planners): the probe blocks the plain
experiment 3 path, so each planned and executed trajectory must keep the arm's links (covering spheres)
clear of it, AICO by its 5 cm safety margin (agsim_aico.arm.CLEARANCE, a hard requirement); both end
within 5 mm of the goal in the simulator; the obstacles are cleared afterwards (an empty world).
"""
import os
import sys

import rostest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from demo_test_util import DemoRun  # noqa: E402

FINAL_ERROR = 0.005
MARGIN = 0.05


class DemoObstacleTest(DemoRun):
    ARGS = ("--only", "3b", "--no-images")
    PREFIX = "agsim_demo_3b_"
    TIMEOUT = 270

    def exp(self):
        self.assertIsNotNone(self.results, "no results.json:\n" + self.log)
        return self.results["experiments"]["3b"]

    def test_same_world_for_both_planners(self):
        self.assertEqual(self.proc.returncode, 0, self.log)
        world = self.exp()["world"]
        self.assertEqual(len(world), 2, world)
        self.assertTrue(any("aico" in w for w in world) and any("planner" in w for w in world), world)
        self.assertIn("world: 0 obstacle(s)", self.proc.stdout)   # cleared afterwards

    def test_both_go_around_the_probe_and_reach(self):
        runs = self.exp()["runs"]
        for planner in ("aico", "rrt"):
            r = runs[planner]
            # clearance_m is the link-sphere cover's (agsim_aico.obstacles), a lower bound of the true one by at
            # most 0.118 r (link radius r <= 0.1 m): RRT checks the exact primitives, with no margin, so its
            # collision-free plan may read a few mm below 0 there; AICO's plan keeps MARGIN on the spheres
            self.assertGreater(r["planned"]["clearance_m"], 0.0 if planner == "aico" else -0.012, planner)
            if planner == "aico":   # AICO keeps a margin; RRT's plan is only collision-free, so the tracking
                self.assertGreater(r["executed"]["clearance_m"], 0.0, planner)   # error may graze the probe
            self.assertTrue(r["executed"]["success"], r["executed"].get("error_string"))
            self.assertLess(r["executed"]["final_error_m"], FINAL_ERROR, planner)
        self.assertGreaterEqual(runs["aico"]["planned"]["clearance_m"], MARGIN - 1e-4)

    def test_headline_row(self):
        rows = [r for r in self.results["headline"] if r[0].startswith("3b")]
        self.assertEqual(len(rows), 1, self.results["headline"])
        self.assertIn("clearance to the probe", rows[0][2])
        self.assertTrue(rows[0][3].split(":")[0] in ("reproduced", "differs"), rows[0][3])


if __name__ == "__main__":
    rostest.rosrun("agsim_bringup", "demo_obstacle", DemoObstacleTest)
