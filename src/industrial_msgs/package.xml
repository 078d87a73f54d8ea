<?xml version="1.0"?>
<package format="3">
  <name>industrial_msgs</name>
  <version>0.7.3</version>
  <description>Stand-in for ROS-Industrial's industrial_msgs (industrial_core) where the system has none (Debian
    packages none): the subset a motoman_driver client uses (RobotStatus with RobotMode and TriState,
    ServiceReturnCode, the StopMotion and CmdJointTrajectory services), written from the upstream wire format so
    that every md5 sum equals upstream's. Where ros-*-industrial-msgs is installed, catkin overlays this package
    cleanly: clients of either are wire-compatible.</description>
  <maintainer email="agsim@example.com">agsim developers</maintainer>
  <license>BSD</license>
  <url type="website">http://wiki.ros.org/industrial_msgs</url>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
  <test_depend>python3-pytest</test_depend>
</package>
