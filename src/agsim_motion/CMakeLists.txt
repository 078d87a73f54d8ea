cmake_minimum_required(VERSION 3.10)
project(agsim_motion)

# The shared concepts of a motion (one home each): the trajectory (include/agsim_motion/quintic_segment.hpp,
# header-only) and the collision world (library agsim_motion_world), each with a pybind11 module beside the
# ROS-free Python package agsim_motion.
find_package(catkin REQUIRED)
catkin_python_setup()

# (the trajectory is header-only; its one library is the Python module _trajectory, not for linking)
#catkin_lint: ignore missing_export_lib
catkin_package(
  INCLUDE_DIRS include
)

include_directories(include)
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
# ---- the trajectory (helper "traj"): headers include/agsim_motion/quintic_segment.hpp, segment_extrema.hpp;
# agsim_motion._trajectory, their pybind11 binding, built into the devel space's python package directory
find_package(pybind11 REQUIRED)
add_library(${PROJECT_NAME}_trajectory MODULE src/trajectory/module.cpp)
target_link_libraries(${PROJECT_NAME}_trajectory PRIVATE pybind11::module)
pybind11_extension(${PROJECT_NAME}_trajectory)
target_compile_features(${PROJECT_NAME}_trajectory PRIVATE cxx_std_17)
# no FMA contraction: the same roundings as agsim_sim's compiled loop, which includes the same header
target_compile_options(${PROJECT_NAME}_trajectory PRIVATE -O2 -ffp-contract=off -Wall -Wextra)
set_target_properties(${PROJECT_NAME}_trajectory PROPERTIES OUTPUT_NAME _trajectory
  LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_PYTHON_DESTINATION})
install(TARGETS ${PROJECT_NAME}_trajectory LIBRARY DESTINATION ${CATKIN_PACKAGE_PYTHON_DESTINATION})
# ---- end of the trajectory section

# benchmarks (make bench -> rosrun agsim_motion bench): bench/bench_*.py
catkin_install_python(PROGRAMS scripts/bench DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
