"""agsim_sim.validate: check any joint plan before hardware (PASS, or FAIL with reasons).

ROS-free: :func:`validate_file` (YAML as ``rostopic echo`` prints it, CSV, ``file.bag:/topic``),
:func:`validate_msg` (a trajectory_msgs/JointTrajectory), :func:`validate_arrays`, and
:func:`validate_plan` on a :class:`Plan`. The command line is ``rosrun agsim_sim validate``; the
ROS service adapter is :mod:`agsim_sim.validate.service`.
"""
from agsim_motion.obstacles import Obstacle
from agsim_motion.obstacles import parse as parse_obstacle
from agsim_sim.validate.plan import Plan, PlanError, load_plan, parse_csv_text, parse_yaml_text, plan_from_msg
from agsim_sim.validate.report import EXIT_CODES, FAIL, INVALID, PASS, Report, Violation
from agsim_sim.validate.validator import (CHECKS, DYNAMIC_CHECKS, Options, default_model, validate_arrays,
                                          validate_file, validate_msg, validate_plan)

__all__ = [
    "CHECKS", "DYNAMIC_CHECKS", "EXIT_CODES", "FAIL", "INVALID", "Obstacle", "Options", "PASS", "Plan", "PlanError",
    "Report", "Violation", "default_model", "load_plan", "parse_csv_text", "parse_obstacle", "parse_yaml_text",
    "plan_from_msg", "validate_arrays", "validate_file", "validate_msg", "validate_plan",
]
