# agsim robot configuration: the planning group of the 9-DOF arm-gantry.
robot:
  base_link: world
  end_effector_link: xystagelink_t
  joints: [xgantry_baselink, ytrackplate_xgantry, joint_s, joint_l, joint_e,
           joint_u, joint_r, joint_b, joint_t]
  # named configurations (thesis Ch. V): start of every arm experiment
  named_states:
    thesis_start: [0.25, -0.25, 3.1415, 0.9494, 0.0, 2.3, 0.0, -1.5, 0.0]
    thesis_goal_reached: [1.993, -0.25, 3.1415, 0.9494, 0.0, 2.3, 0.0, -1.5, 0.0]
  thesis_goal_position: [2.73, -2.11, 1.55]   # end-effector target of experiments 1-3 (m, world)
