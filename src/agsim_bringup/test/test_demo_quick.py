#!/usr/bin/env python3
"""rostest: `demo --quick` runs experiment 3 (AICO and RRT executed in the simulator) and its report holds.

Thresholds (issue 7): final end-effector error under 5 mm in simulation; AICO's end-effector path no
longer than RRT's (within 1 mm: here RRT's simplified path is the straight line to its IK goal, and
AICO's is as straight, so the two differ by about a millimetre either way), and shorter than the
unsimplified RRT path. Also: both runs were executed by the simulator node's action and recorded in a
bag, report.md/report.html/results.json exist, the RViz figure was captured, and report.html loads in
headless Chromium without a broken image or a script error.
"""
import os
import sys

import rostest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from demo_test_util import DemoRun  # noqa: E402

FINAL_ERROR = 0.005
PATH_SLACK = 0.001


class DemoQuickTest(DemoRun):
    ARGS = ("--quick",)
    PREFIX = "agsim_demo_quick_"
    TIMEOUT = 270

    def run_of(self, planner):
        self.assertIsNotNone(self.results, "no results.json:\n" + self.log)
        runs = self.results["experiments"]["3"]["runs"]
        self.assertIn(planner, runs, f"no {planner} run:\n" + self.log)
        return runs[planner]

    def test_demo_succeeds_and_writes_report(self):
        self.assertEqual(self.proc.returncode, 0, self.log)
        for f in ("report.md", "report.html", "results.json"):
            self.assertTrue(os.path.getsize(os.path.join(self.out, f)) > 0, f)
        self.assertIn("total run time", self.proc.stdout)

    def test_runs_executed_by_the_simulator_and_recorded(self):
        for planner in ("aico", "rrt"):
            ex = self.run_of(planner).get("executed")
            self.assertIsNotNone(ex, f"{planner} not executed:\n" + self.log)
            self.assertTrue(ex["success"], f"{planner}: {ex.get('error_string')}")
            self.assertIn("sim_node", ex["source"])
            self.assertTrue(os.path.exists(ex["bag"]), ex["bag"])
            self.assertGreater(ex["bag_counts"].get("/joint_states", 0), 50)
            # robot_state_publisher follows part of a simulation that runs as fast as possible (46 tf messages
            # for the 3.1 s RRT run in one loaded CI run): the bag must carry the run's tf, not one per state
            self.assertGreater(ex["bag_counts"].get("/tf", 0), 20)

    def test_final_error_under_5_mm_in_simulation(self):
        for planner in ("aico", "rrt"):
            err = self.run_of(planner)["executed"]["final_error_m"]
            self.assertLess(err, FINAL_ERROR, f"{planner} executed final EE error {err * 1e3:.2f} mm")

    def test_aico_path_no_longer_than_rrt(self):
        la = self.run_of("aico")["planned"]["ee_path_length_m"]
        lr = self.run_of("rrt")["planned"]["ee_path_length_m"]
        self.assertLessEqual(la, lr + PATH_SLACK, f"AICO {la:.4f} m vs RRT {lr:.4f} m")
        raw = self.run_of("rrt_raw")["planned"]["ee_path_length_m"]
        self.assertLess(la, raw, f"AICO {la:.4f} m vs unsimplified RRT {raw:.4f} m")
        checks = self.results["checks"]
        self.assertAlmostEqual(checks["exp3_aico_path_m"], la)
        with open(os.path.join(self.out, "report.md"), encoding="utf-8") as f:
            md = f.read()
        self.assertIn(f"AICO {la:.3g} m vs RRT {lr:.3g} m", md)

    def test_report_html_loads_in_a_real_browser(self):
        """report.html in headless Chromium (agsim_sweep.browser): every image loads, no script error."""
        from agsim_sweep.browser import check_page
        path = os.path.join(self.out, "report.html")
        with open(path, encoding="utf-8") as f:
            n_img = f.read().count("<img ")
        rep = check_page(path)
        self.assertGreater(n_img, 3, self.log)
        self.assertEqual(len(rep.images), n_img, rep.images)
        self.assertEqual(rep.broken_images, [])
        self.assertEqual(rep.errors, [])

    def test_rviz_figure_captured(self):
        imgs = self.results["experiments"]["3"]["images"]
        self.assertTrue(imgs and os.path.getsize(imgs[0]) > 10000, self.log)


if __name__ == "__main__":
    rostest.rosrun("agsim_bringup", "demo_quick", DemoQuickTest)
