"""agsim_description: the arm-gantry URDF, its configuration, and a ROS-free KDL model.

>>> from agsim_description import load_model
>>> m = load_model()
>>> m.fk(m.start_configuration)   # end effector in world, metres
"""
from agsim_description.config import RobotConfig, load_config
from agsim_description.errors import ConfigError, URDFError
from agsim_description.model import RobotModel, load_model
from agsim_description.paths import config_dir, package_dir, urdf_path
from agsim_description.urdf import Joint, Link, Urdf, parse_urdf

__all__ = [
    "ConfigError", "Joint", "Link", "RobotConfig", "RobotModel", "Urdf", "URDFError",
    "config_dir", "load_config", "load_model", "package_dir", "parse_urdf", "urdf_path",
]
