<?xml version="1.0"?>
<package format="3">
  <name>control_msgs</name>
  <version>1.5.2</version>
  <description>Stand-in for the upstream ROS control_msgs package where the system has none (Debian packages no
    control_msgs): the subset agsim uses (FollowJointTrajectory action, JointTolerance,
    JointTrajectoryControllerState, QueryTrajectoryState), written from the kinetic-devel wire format so that
    every md5 sum equals upstream's. Where ros-*-control-msgs is installed, catkin overlays this package
    cleanly: clients of either are wire-compatible.</description>
  <maintainer email="agsim@example.com">agsim developers</maintainer>
  <license>BSD</license>
  <url type="website">http://wiki.ros.org/control_msgs</url>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>actionlib_msgs</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
  <test_depend>python3-pytest</test_depend>
</package>
