"""Load the robot's YAML configuration (limits, gains, tolerances, allowed collisions)."""
import os
from dataclasses import dataclass, field
from typing import Dict, List, Tuple

import numpy as np
import yaml

from agsim_description.errors import ConfigError
from agsim_description.paths import config_dir


def _load_yaml(path):
    if not os.path.isfile(path):
        raise ConfigError(f"configuration file not found: {path}")
    try:
        with open(path, encoding="utf-8") as f:
            return yaml.safe_load(f) or {}
    except yaml.YAMLError as e:
        raise ConfigError(f"{path}: malformed YAML: {e}") from None


@dataclass
class RobotConfig:
    """Everything in config/, keyed by joint name where per joint."""
    base_link: str
    end_effector_link: str
    joint_names: List[str]
    named_states: Dict[str, np.ndarray]
    goal_position: np.ndarray
    joint_limits: Dict[str, dict]
    controller: dict
    joint_state_rate: float
    allowed_collisions: List[Tuple[str, str]] = field(default_factory=list)
    collision_padding: float = 0.0

    def gains(self, joint):
        """control_toolbox PID gains {p, i, d, i_clamp} of a joint."""
        return self.controller["gains"][joint]

    def max_acceleration(self):
        return np.array([self.joint_limits[j]["max_acceleration"] for j in self.joint_names])

    def is_allowed(self, a, b):
        return (a, b) in self._allowed or (b, a) in self._allowed

    def __post_init__(self):
        self._allowed = set(self.allowed_collisions)


def load_config(directory=None):
    """Read robot.yaml, joint_limits.yaml, controllers.yaml and collision.yaml."""
    d = directory or config_dir()
    robot = _load_yaml(os.path.join(d, "robot.yaml")).get("robot")
    limits = _load_yaml(os.path.join(d, "joint_limits.yaml")).get("joint_limits")
    ctrl = _load_yaml(os.path.join(d, "controllers.yaml"))
    coll = _load_yaml(os.path.join(d, "collision.yaml"))
    if not robot or not limits or "arm_gantry_controller" not in ctrl:
        raise ConfigError(f"{d}: robot.yaml needs 'robot', joint_limits.yaml 'joint_limits', "
                          "controllers.yaml 'arm_gantry_controller'")
    joints = list(robot["joints"])
    for j in joints:
        if j not in limits:
            raise ConfigError(f"joint_limits.yaml: no entry for joint '{j}'")
        if j not in ctrl["arm_gantry_controller"]["gains"]:
            raise ConfigError(f"controllers.yaml: no gains for joint '{j}'")
    named = {k: np.asarray(v, dtype=float) for k, v in robot.get("named_states", {}).items()}
    for k, v in named.items():
        if v.shape != (len(joints),):
            raise ConfigError(f"robot.yaml: named state '{k}' has {v.size} values, expected {len(joints)}")
    pairs = [tuple(p[:2]) for p in coll.get("allowed_collisions", [])]
    return RobotConfig(
        base_link=robot["base_link"], end_effector_link=robot["end_effector_link"],
        joint_names=joints, named_states=named,
        goal_position=np.asarray(robot.get("thesis_goal_position", [np.nan] * 3), dtype=float),
        joint_limits=limits, controller=ctrl["arm_gantry_controller"],
        joint_state_rate=float(ctrl.get("joint_state_controller", {}).get("publish_rate", 50)),
        allowed_collisions=pairs, collision_padding=float(coll.get("padding", 0.0)))
