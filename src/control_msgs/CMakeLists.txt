cmake_minimum_required(VERSION 3.10)
project(control_msgs)

# The subset of ROS 1 control_msgs (kinetic-devel wire format) agsim uses; md5-identical to upstream.
find_package(catkin REQUIRED COMPONENTS actionlib_msgs message_generation std_msgs trajectory_msgs)

add_message_files(FILES JointTolerance.msg JointTrajectoryControllerState.msg)
add_service_files(FILES QueryTrajectoryState.srv)
add_action_files(FILES FollowJointTrajectory.action)
generate_messages(DEPENDENCIES actionlib_msgs std_msgs trajectory_msgs)

catkin_package(CATKIN_DEPENDS actionlib_msgs message_runtime std_msgs trajectory_msgs)

