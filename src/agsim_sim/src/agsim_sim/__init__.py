"""agsim_sim: pybullet simulator core (ROS-free) and its ROS node adapter."""
from pkgutil import extend_path

# the compiled modules live in the devel (or install) space's portion of this package: found from the bare sources
# too (a process that inherited catkin's relays' sys.path, such as a spawned Dask worker, imports them first)
__path__ = extend_path(__path__, __name__)
