<?xml version="1.0"?>
<package format="3">
  <name>agsim_sim</name>
  <version>0.1.0</version>
  <description>Bullet (pybullet) simulator of the arm-gantry with effort joint trajectory control, replacing
    Gazebo + ros_control; and a validator that checks any plan before hardware.</description>
  <maintainer email="agsim@example.com">agsim developers</maintainer>
  <license>BSD</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>eigen</build_depend>
  <build_depend>pybind11-dev</build_depend>
  <depend>liborocos-kdl-dev</depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>agsim_motion</exec_depend>
  <exec_depend>agsim_msgs</exec_depend>
  <exec_depend>control_msgs</exec_depend>
  <exec_depend>gazebo_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>agsim_description</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pykdl</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>rosmaster</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>tf2_msgs</test_depend>
</package>
