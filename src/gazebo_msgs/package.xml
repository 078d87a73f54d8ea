<?xml version="1.0"?>
<package format="3">
  <name>gazebo_msgs</name>
  <version>2.9.2</version>
  <description>Stand-in for the upstream ROS gazebo_msgs package where the system has none (Debian packages no
    gazebo_msgs): the subset agsim serves (ApplyBodyWrench, BodyRequest), written from the noetic-devel wire
    format so that every md5 sum equals upstream's. Where ros-*-gazebo-msgs is installed, catkin overlays
    this package cleanly: Gazebo-era scripts calling /gazebo/apply_body_wrench talk to agsim unchanged.</description>
  <maintainer email="agsim@example.com">agsim developers</maintainer>
  <license>BSD</license>
  <url type="website">http://wiki.ros.org/gazebo_msgs</url>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
  <test_depend>python3-pytest</test_depend>
</package>
