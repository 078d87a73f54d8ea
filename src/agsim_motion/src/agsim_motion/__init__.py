"""agsim_motion: the shared concepts of a motion, one home each (ROS-free).

- ``agsim_motion.trajectory``: the controller's trajectory (segments, quintic spline, exact extrema, sampling);
- ``agsim_motion.world``: the collision world (URDF primitives + obstacles in any pose);
- ``agsim_motion.obstacles``: the one obstacle type, to and from shape_msgs/SolidPrimitive.
"""
from pkgutil import extend_path

# the compiled modules live in the devel (or install) space's portion of this package: found from the bare sources
# too (a process that inherited catkin's relays' sys.path, such as a spawned Dask worker, imports them first)
__path__ = extend_path(__path__, __name__)
