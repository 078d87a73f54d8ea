cmake_minimum_required(VERSION 3.10)
project(agsim_sim)

find_package(catkin REQUIRED COMPONENTS actionlib_msgs geometry_msgs message_generation std_msgs trajectory_msgs)
catkin_python_setup()

add_message_files(FILES JointTolerance.msg JointTrajectoryControllerState.msg Contact.msg Contacts.msg)
add_service_files(FILES ResetJoints.srv StepSimulation.srv)
add_action_files(FILES FollowJointTrajectory.action)
generate_messages(DEPENDENCIES actionlib_msgs geometry_msgs std_msgs trajectory_msgs)

catkin_package(CATKIN_DEPENDS actionlib_msgs geometry_msgs message_runtime std_msgs trajectory_msgs)

# catkin_install_python(PROGRAMS scripts/sim_node DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# if(CATKIN_ENABLE_TESTING)
#   find_package(rostest REQUIRED)
#   add_rostest(test/xxx.test)
# endif()
