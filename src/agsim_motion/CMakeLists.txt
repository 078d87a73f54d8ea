cmake_minimum_required(VERSION 3.10)
project(agsim_motion)

# The shared concepts of a motion (one home each): the trajectory (include/agsim_motion/quintic_segment.hpp,
# header-only) and the collision world (library agsim_motion_world), each with a pybind11 module beside the
# ROS-free Python package agsim_motion.
find_package(catkin REQUIRED)
catkin_python_setup()

catkin_package(
  INCLUDE_DIRS include
)

include_directories(include)
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
# benchmarks (make bench -> rosrun agsim_motion bench): bench/bench_*.py
catkin_install_python(PROGRAMS scripts/bench DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
