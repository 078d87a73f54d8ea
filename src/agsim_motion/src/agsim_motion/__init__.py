"""agsim_motion: the shared concepts of a motion, one home each (ROS-free).

- ``agsim_motion.trajectory``: the controller's trajectory (segments, quintic spline, exact extrema, sampling);
- ``agsim_motion.world``: the collision world (URDF primitives + obstacles in any pose);
- ``agsim_motion.obstacles``: the one obstacle type, to and from shape_msgs/SolidPrimitive.
"""
