cmake_minimum_required(VERSION 3.10)
project(agsim_aico)

# services: agsim_msgs/PlanReach, agsim_msgs/PlanTracking
find_package(catkin REQUIRED)
catkin_python_setup()

catkin_package()

catkin_install_python(PROGRAMS scripts/aico_node scripts/experiments scripts/bench test/test_aico_node
  test/test_aico_execute
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest(test/aico_node.test)
  add_rostest(test/aico_execute.test)
endif()
