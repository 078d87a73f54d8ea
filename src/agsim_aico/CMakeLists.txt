cmake_minimum_required(VERSION 3.10)
project(agsim_aico)

find_package(catkin REQUIRED COMPONENTS geometry_msgs message_generation std_msgs trajectory_msgs)
catkin_python_setup()

add_service_files(FILES PlanReach.srv PlanTracking.srv)
generate_messages(DEPENDENCIES geometry_msgs std_msgs trajectory_msgs)

catkin_package(CATKIN_DEPENDS geometry_msgs message_runtime std_msgs trajectory_msgs)

catkin_install_python(PROGRAMS scripts/aico_node scripts/experiments scripts/bench test/test_aico_node
  test/test_aico_execute
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest(test/aico_node.test)
  add_rostest(test/aico_execute.test)
endif()
