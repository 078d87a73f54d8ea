<?xml version="1.0"?>
<package format="3">
  <name>agsim_msgs</name>
  <version>0.1.0</version>
  <description>agsim's own messages and services: simulator control and status (ResetJoints, StepSimulation,
    SimStatus), contacts, the plan validator, the OMPL planner's requests and obstacles (shape_msgs/SolidPrimitive),
    and the AICO node's requests. Trajectories are executed over control_msgs/FollowJointTrajectory.</description>
  <maintainer email="agsim@example.com">agsim developers</maintainer>
  <license>BSD</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>shape_msgs</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
