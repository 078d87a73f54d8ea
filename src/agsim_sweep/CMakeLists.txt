cmake_minimum_required(VERSION 3.10)
project(agsim_sweep)

find_package(catkin REQUIRED)
catkin_python_setup()

catkin_package()

# sweep command line and its benchmark (agsim_sweep.cli, agsim_sweep.bench)
catkin_install_python(PROGRAMS scripts/sweep scripts/bench DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
