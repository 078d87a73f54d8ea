cmake_minimum_required(VERSION 3.10)
project(agsim_motion)

# The shared concepts of a motion (one home each): the trajectory (include/agsim_motion/quintic_segment.hpp,
# header-only) and the collision world (library agsim_motion_world), each with a pybind11 module beside the
# ROS-free Python package agsim_motion.
# pybind11 before the catkin components: one of their configs leaves PYTHON_INCLUDE_DIRS empty for it
find_package(pybind11 REQUIRED)
find_package(catkin REQUIRED COMPONENTS kdl_parser urdf)
catkin_python_setup()

# --- the collision world: dependencies -------------------------------------------------------------------
find_package(Eigen3 REQUIRED)
find_package(orocos_kdl REQUIRED)
find_package(yaml-cpp REQUIRED)
# Debian's BulletConfig*.cmake have relative paths: find the double-precision libraries directly (GJK's
# accuracy 1e-12 instead of float's 1e-4); BT_USE_DOUBLE_PRECISION stays private (no Bullet type in a header)
find_path(BULLET_INCLUDE_DIR btBulletCollisionCommon.h PATH_SUFFIXES bullet REQUIRED)
find_library(BULLET_COLLISION64_LIBRARY BulletCollision-float64 REQUIRED)
find_library(BULLET_MATH64_LIBRARY LinearMath-float64 REQUIRED)

# urdf and kdl_parser are the library's own (no header of theirs in include/): not exported, since a package
# that finds them through agsim_motion would then see an empty PYTHON_INCLUDE_DIRS in its pybind11 targets
catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_world
  DEPENDS EIGEN3 orocos_kdl
)

include_directories(include)
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

# --- the collision world: library agsim_motion_world and module agsim_motion._world -----------------------
# ROS-free: the URDF robot model (urdfdom + KDL: FK, limits, collision primitives, inverse dynamics) and the
# collision checker (Bullet GJK/EPA over the primitives and SolidPrimitive obstacles in any pose).
include_directories(${catkin_INCLUDE_DIRS})
include_directories(SYSTEM ${EIGEN3_INCLUDE_DIRS} ${orocos_kdl_INCLUDE_DIRS} ${BULLET_INCLUDE_DIR}
  ${YAML_CPP_INCLUDE_DIR})
add_library(${PROJECT_NAME}_world src/world/collision_checker.cpp src/world/robot_model.cpp)
target_compile_features(${PROJECT_NAME}_world PUBLIC cxx_std_17)
target_compile_definitions(${PROJECT_NAME}_world PRIVATE BT_USE_DOUBLE_PRECISION)
target_compile_options(${PROJECT_NAME}_world PRIVATE -O2 -Wall -Wextra)
target_link_libraries(${PROJECT_NAME}_world ${orocos_kdl_LIBRARIES} ${catkin_LIBRARIES}
  ${BULLET_COLLISION64_LIBRARY} ${BULLET_MATH64_LIBRARY} yaml-cpp)
# built into the devel space's python package directory (catkin's __init__.py relay finds it there)
add_library(${PROJECT_NAME}_world_py MODULE src/world/module.cpp)
target_link_libraries(${PROJECT_NAME}_world_py PRIVATE pybind11::module ${PROJECT_NAME}_world)
pybind11_extension(${PROJECT_NAME}_world_py)
target_compile_options(${PROJECT_NAME}_world_py PRIVATE -O2 -Wall -Wextra)
set_target_properties(${PROJECT_NAME}_world_py PROPERTIES OUTPUT_NAME _world
  LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_PYTHON_DESTINATION})
install(TARGETS ${PROJECT_NAME}_world
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS ${PROJECT_NAME}_world_py LIBRARY DESTINATION ${CATKIN_PACKAGE_PYTHON_DESTINATION})
# --- end of the collision world -----------------------------------------------------------------------------

# ---- the trajectory: headers include/agsim_motion/quintic_segment.hpp, segment_extrema.hpp;
# agsim_motion._trajectory, their pybind11 binding, built into the devel space's python package directory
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
