cmake_minimum_required(VERSION 3.10)
project(agsim_sweep)

find_package(catkin REQUIRED)
catkin_python_setup()

catkin_package()

# sweep command line and its benchmark (agsim_sweep.cli, agsim_sweep.bench); the rostest's node
catkin_install_python(PROGRAMS scripts/sweep scripts/bench test/test_map_node
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # a workspace map answers what /aico_node/plan_reach answers (20 cells of config/workspace_map.yaml)
  add_rostest(test/map_node.test)
endif()
