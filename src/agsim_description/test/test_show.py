#!/usr/bin/env python3
"""rostest: `show` renders the robot above the tank in offscreen RViz (real master, rsp, RViz)."""
import os
import subprocess
import tempfile
import unittest

import numpy as np
import rostest

from agsim_description import load_model


def rgb(png):
    w, h = 640, 480
    raw = subprocess.run(["convert", png, "-resize", f"{w}x{h}!", "-depth", "8", "rgb:-"],
                         check=True, capture_output=True).stdout
    return np.frombuffer(raw, dtype=np.uint8).reshape(h, w, 3).astype(int)


class ShowTest(unittest.TestCase):
    def test_screenshot_shows_robot_above_tank(self):
        out = os.path.join(tempfile.mkdtemp(), "show.png")
        res = subprocess.run(["rosrun", "agsim_description", "show", "--out", out],
                             capture_output=True, text=True, timeout=150)
        self.assertEqual(res.returncode, 0, res.stdout + res.stderr)
        self.assertIn("end effector = (0.9868, -2.1101, 1.5580)", res.stdout)
        img = rgb(out)
        r, g, b = img[..., 0], img[..., 1], img[..., 2]
        arm_blue = (b > 120) & (r < 60) & (g < 110)             # the SIA10D's blue housings
        tank = (b > 150) & (g > 110) & (r > 60) & (r < 160)     # translucent tank walls
        self.assertGreater(arm_blue.sum(), 150, "no arm pixels in the screenshot")
        self.assertGreater(tank.sum(), 8000, "no tank pixels in the screenshot")
        rows_arm = np.nonzero(arm_blue.any(axis=1))[0]
        rows_tank = np.nonzero(tank.any(axis=1))[0]
        self.assertLess(rows_arm.mean(), rows_tank.mean(), "the arm should be drawn above the tank")

    def test_out_of_limit_state_is_refused(self):
        m = load_model()
        q = list(m.start_configuration)
        q[0] = 5.0
        res = subprocess.run(["rosrun", "agsim_description", "show", "--q"] + [str(v) for v in q],
                             capture_output=True, text=True, timeout=60)
        self.assertNotEqual(res.returncode, 0)
        self.assertIn("outside the joint limits", res.stderr)


if __name__ == "__main__":
    rostest.rosrun("agsim_description", "show", ShowTest)
