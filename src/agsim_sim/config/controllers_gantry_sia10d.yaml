# agsim_sim.executor's controller list for the REAL arm-gantry (documented, NOT tested against hardware):
# the gantry's two axes on a ros_control JointTrajectoryController and the SIA10D through motoman_driver's
# joint_trajectory_action (MotoROS). Load it where the executor runs, e.g.
#   rosparam load $(rospack find agsim_sim)/config/controllers_gantry_sia10d.yaml /
#   rosparam set /executor/status_topic ""     # (~executor/status_topic of that node) no simulator heartbeat
# A plan for all 9 joints is split in two goals sent together with one start stamp. motoman_driver rejects a
# goal without exactly its group's 7 joints, aborts a running goal when a new one arrives, and ignores the
# goal's tolerances (it uses its own constraints/goal_threshold): see agsim_sim/executor.py.
controller_list:
  - name: gantry_controller
    action_ns: follow_joint_trajectory
    type: FollowJointTrajectory
    default: true
    semantics: jtc
    joints: [xgantry_baselink, ytrackplate_xgantry]
  - name: sia10d
    action_ns: joint_trajectory_action
    type: FollowJointTrajectory
    default: true
    semantics: motoman
    joints: [joint_s, joint_l, joint_e, joint_u, joint_r, joint_b, joint_t]
