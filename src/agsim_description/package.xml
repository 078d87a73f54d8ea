<?xml version="1.0"?>
<package format="3">
  <name>agsim_description</name>
  <version>0.1.0</version>
  <description>URDF, configuration (limits, gains, allowed collisions) and a ROS-free PyKDL model of the
    Motoman SIA10D on a 2-axis XY gantry above a tow tank.</description>
  <maintainer email="agsim@example.com">agsim developers</maintainer>
  <license>BSD</license>

  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>python3-pykdl</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <test_depend>rostest</test_depend>
</package>
