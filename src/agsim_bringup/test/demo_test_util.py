"""Shared by the demo rostests: run `rosrun agsim_bringup demo ARGS --out TMP` once per test class."""
import os
import shutil
import subprocess
import tempfile
import unittest

from agsim_bringup.report_build import load_results


class DemoRun(unittest.TestCase):
    """setUpClass runs the demo with ``ARGS`` (wall-clock limit ``TIMEOUT`` s); ``proc``, ``log`` (its output's
    tail) and ``results`` (results.json, None if not written) are class attributes; the output is removed."""
    ARGS = ()
    PREFIX = "agsim_demo_"
    TIMEOUT = 270

    @classmethod
    def setUpClass(cls):
        cls.out = tempfile.mkdtemp(prefix=cls.PREFIX)
        cls.proc = subprocess.run(["rosrun", "agsim_bringup", "demo", *cls.ARGS, "--out", cls.out],
                                  capture_output=True, text=True, timeout=cls.TIMEOUT)
        cls.log = cls.proc.stdout[-6000:] + cls.proc.stderr[-4000:]
        cls.results = load_results(cls.out) if os.path.exists(os.path.join(cls.out, "results.json")) else None

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.out, ignore_errors=True)
