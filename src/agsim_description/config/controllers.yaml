# ros_control-style controller configuration (thesis Fig. 11), read by agsim_sim.
# Gains are control_toolbox's format; velocity_ff and constraints as
# effort_controllers/JointTrajectoryController reads them.
joint_state_controller:
  type: joint_state_controller/JointStateController
  publish_rate: 50

arm_gantry_controller:
  type: effort_controllers/JointTrajectoryController
  joints: [xgantry_baselink, ytrackplate_xgantry, joint_s, joint_l, joint_e,
           joint_u, joint_r, joint_b, joint_t]
  gains:
    xgantry_baselink:    {p: 30000.0, i: 0.0, d: 8000.0, i_clamp: 0.0}
    ytrackplate_xgantry: {p: 50000.0, i: 0.0, d: 1000.0, i_clamp: 0.0}
    joint_s:             {p: 100.0,   i: 0.0, d: 20.0,   i_clamp: 0.0}
    joint_l:             {p: 100.0,   i: 0.0, d: 30.0,   i_clamp: 0.0}
    joint_e:             {p: 100.0,   i: 0.0, d: 30.0,   i_clamp: 0.0}
    joint_u:             {p: 100.0,   i: 0.0, d: 30.0,   i_clamp: 0.0}
    joint_r:             {p: 100.0,   i: 0.0, d: 30.0,   i_clamp: 0.0}
    joint_b:             {p: 100.0,   i: 0.0, d: 30.0,   i_clamp: 0.0}
    joint_t:             {p: 1.0,     i: 0.0, d: 0.1,    i_clamp: 0.0}
  velocity_ff:
    xgantry_baselink: 0.0
    ytrackplate_xgantry: 0.0
    joint_s: 0.0
    joint_l: 0.0
    joint_e: 0.0
    joint_u: 0.0
    joint_r: 0.0
    joint_b: 0.0
    joint_t: 0.0
  constraints:
    # s allowed after the last point to meet the goal tolerances: the y carriage under the thesis'
    # gains (p 50000, d 1000 on ~550 kg) is underdamped (zeta ~0.1) and rings ~2 s after a stop
    goal_time: 3.0
    stopped_velocity_tolerance: 0.02  # |v| below this counts as stopped
    # per joint: trajectory (path) and goal tolerance on position; 0 = not enforced
    xgantry_baselink:    {trajectory: 0.05, goal: 0.002}
    ytrackplate_xgantry: {trajectory: 0.05, goal: 0.002}
    joint_s:             {trajectory: 0.2,  goal: 0.01}
    joint_l:             {trajectory: 0.2,  goal: 0.01}
    joint_e:             {trajectory: 0.2,  goal: 0.01}
    joint_u:             {trajectory: 0.2,  goal: 0.01}
    joint_r:             {trajectory: 0.2,  goal: 0.01}
    joint_b:             {trajectory: 0.2,  goal: 0.01}
    joint_t:             {trajectory: 0.3,  goal: 0.02}
  # as ros_controllers: after a path-tolerance violation the goal aborts and execution continues;
  # true (agsim's opt-in) stops instead
  stop_on_path_violation: false
  stop_trajectory_duration: 0.0       # 0: a stop holds the current position; > 0: ramp to rest (s)
  allow_partial_joints_goal: false
  state_publish_rate: 25
  action_monitor_rate: 20
