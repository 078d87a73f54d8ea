cmake_minimum_required(VERSION 3.10)
project(industrial_msgs)

# The subset of ROS-Industrial's industrial_msgs (industrial_core) that a motoman_driver client uses; written
# from the upstream wire format so that every md5 sum equals upstream's (test/unit/test_md5.py).
find_package(catkin REQUIRED COMPONENTS message_generation std_msgs trajectory_msgs)

add_message_files(FILES RobotMode.msg RobotStatus.msg ServiceReturnCode.msg TriState.msg)
add_service_files(FILES CmdJointTrajectory.srv StopMotion.srv)
generate_messages(DEPENDENCIES std_msgs trajectory_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs trajectory_msgs)
