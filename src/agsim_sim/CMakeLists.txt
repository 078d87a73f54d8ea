cmake_minimum_required(VERSION 3.10)
project(agsim_sim)

# messages: control_msgs (the trajectory action, controller state) and agsim_msgs (sim control, contacts)
find_package(catkin REQUIRED)
catkin_python_setup()

catkin_package()

# simulator node and benchmark
catkin_install_python(PROGRAMS scripts/bench scripts/sim_node DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# plan validator (agsim_sim.validate): CLI
catkin_install_python(PROGRAMS scripts/validate test/validate_service_fuzz DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# the one executor (agsim_sim.executor): CLI
catkin_install_python(PROGRAMS scripts/execute DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # simulator rostests (test nodes in test/nodes/)
  catkin_install_python(PROGRAMS test/nodes/test_sim_bad_input.py test/nodes/test_sim_body_wrench.py
    test/nodes/test_sim_jtc.py test/nodes/test_sim_real_time.py test/nodes/test_sim_trajectory.py
    test/nodes/test_control_msgs_client.py test/nodes/test_executor.py
    DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  add_rostest(test/bad_input.test)
  # gazebo_msgs body-wrench services (disturbances)
  add_rostest(test/body_wrench.test)
  add_rostest(test/control_msgs_client.test)
  add_rostest(test/executor.test)
  # ros_controllers' JointTrajectoryController test cases (peer defaults; stop ramp + partial goals)
  add_rostest(test/jtc.test)
  add_rostest(test/jtc_options.test)
  add_rostest(test/real_time.test)
  add_rostest(test/trajectory_gravity.test)
  add_rostest(test/trajectory_no_gravity.test)
  # plan validator
  add_rostest(test/validate_service.test)
  add_rostest(test/validate_sim_node.test)
endif()
