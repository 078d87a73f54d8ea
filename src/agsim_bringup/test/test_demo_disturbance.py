#!/usr/bin/env python3
"""rostest: `demo --only 12` (experiment 1 under disturbances, issue 15) through the demo's CLI, without RViz.

Checks: each case (a) push to the end, (b) 1 s gust, (c) water and towing current has its three columns
(open loop, feedback law, receding horizon) in results.json and in the report; physics the planners do
not decide: a gust that ends leaves the open-loop arm closer to the goal than a push that lasts (the PD
loop has no integral term, so only a lasting push leaves a steady offset); closing the loop with the
receding horizon ends closer than open loop where the disturbance lasts ((a), (c)); the report written
again from results.json alone is the same.
"""
import math
import os
import sys

import rostest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from demo_test_util import DemoRun  # noqa: E402

from agsim_bringup.report_build import rebuild  # noqa: E402


class DemoDisturbanceTest(DemoRun):
    ARGS = ("--only", "12", "--no-images")
    PREFIX = "agsim_demo_12_"
    TIMEOUT = 400

    def final(self, case, column):
        self.assertIsNotNone(self.results, "no results.json:\n" + self.log)
        cases = self.results["experiments"]["12"]["cases"]
        self.assertIn(case, cases, self.log)
        v = cases[case]["columns"][column]["final_error_m"]
        self.assertTrue(v is not None and math.isfinite(v), (case, column, v))
        return v

    def test_demo_succeeds_with_every_case_and_column(self):
        self.assertEqual(self.proc.returncode, 0, self.log)
        for case in "abc":
            for column in ("open", "law", "rh"):
                self.final(case, column)
            col = self.results["experiments"]["12"]["cases"][case]["columns"]
            self.assertIn(col["open"]["validator"], ("PASS", "WARN", "FAIL"))
            self.assertGreater(col["rh"]["cycles"]["cycles"], 10)
        with open(os.path.join(self.out, "report.md"), encoding="utf-8") as f:
            md = f.read()
        self.assertIn("## Experiment 12:", md)
        for case in "abc":
            self.assertIn(f"| 12 ({case}) |", md)
            self.assertIn(f"| ({case}) | receding horizon |", md)

    def test_only_a_lasting_push_leaves_an_offset(self):
        self.assertLess(self.final("b", "open"), self.final("a", "open"))

    def test_the_receding_horizon_ends_closer_than_open_loop_under_a_lasting_disturbance(self):
        for case in "ac":
            self.assertLess(self.final(case, "rh"), self.final(case, "open"), case)

    def test_report_again_from_results_json(self):
        path = os.path.join(self.out, "report.md")
        with open(path, encoding="utf-8") as f:
            before = f.read()
        rebuild(self.out)
        with open(path, encoding="utf-8") as f:
            self.assertEqual(f.read(), before)


if __name__ == "__main__":
    rostest.rosrun("agsim_bringup", "demo_disturbance", DemoDisturbanceTest)
