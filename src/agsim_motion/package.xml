<?xml version="1.0"?>
<package format="3">
  <name>agsim_motion</name>
  <version>0.1.0</version>
  <description>The shared concepts of a motion, one home each, used by agsim_sim, agsim_planning and agsim_aico:
    the trajectory (the controller's segment semantics, the quintic spline, its exact extrema, dense sampling,
    trajectory_msgs conversion) and the collision world (Bullet over the URDF's collision primitives and
    shape_msgs/SolidPrimitive obstacles in any pose). C++ with pybind11 bindings; ROS-free Python facade.</description>
  <maintainer email="agsim@example.com">agsim developers</maintainer>
  <license>BSD</license>

  <buildtool_depend>catkin</buildtool_depend>
  <!-- the collision world (library agsim_motion_world, module agsim_motion._world) -->
  <depend>bullet</depend>
  <depend>eigen</depend>
  <depend>kdl_parser</depend>
  <depend>liborocos-kdl-dev</depend>
  <depend>urdf</depend>
  <depend>yaml-cpp</depend>
  <build_depend>pybind11-dev</build_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>agsim_description</exec_depend>
</package>
