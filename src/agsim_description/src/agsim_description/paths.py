"""Where the package's data lives, found without ROS (override with AGSIM_DESCRIPTION_DIR)."""
import os

_HERE = os.path.dirname(os.path.abspath(__file__))


def package_dir():
    """Root of the agsim_description package (holds urdf/ and config/)."""
    env = os.environ.get("AGSIM_DESCRIPTION_DIR")
    if env:
        return env
    return os.path.normpath(os.path.join(_HERE, "..", ".."))


def urdf_path():
    """The arm-gantry URDF file."""
    return os.path.join(package_dir(), "urdf", "arm_gantry.urdf")


def config_dir():
    """The folder of YAML configuration files."""
    return os.path.join(package_dir(), "config")
