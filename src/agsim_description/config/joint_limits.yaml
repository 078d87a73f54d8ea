# Joint limits in MoveIt's joint_limits.yaml format. Positions, velocities and efforts are
# the URDF's (facts sheet); accelerations are ours (the URDF has none). The gantry's 1 m/s^2 is
# what the thesis' PD gains track within the controller's 0.05 m path tolerance (about 1 t moves:
# error ~ m a / p = 0.03 m); the arm's keep the SIA10D's rated speeds reachable in ~0.5 s.
joint_limits:
  xgantry_baselink:    {has_position_limits: true, min_position: 0.25,    max_position: 3.0,    has_velocity_limits: true, max_velocity: 1.0,    has_acceleration_limits: true, max_acceleration: 1.0,  max_effort: 2900.0}
  ytrackplate_xgantry: {has_position_limits: true, min_position: -1.5,    max_position: 0.75,   has_velocity_limits: true, max_velocity: 1.0,    has_acceleration_limits: true, max_acceleration: 1.0,  max_effort: 1300.0}
  joint_s:             {has_position_limits: true, min_position: -3.1415, max_position: 3.1415, has_velocity_limits: true, max_velocity: 2.9670, has_acceleration_limits: true, max_acceleration: 6.0,  max_effort: 100.0}
  joint_l:             {has_position_limits: true, min_position: -1.9198, max_position: 1.9198, has_velocity_limits: true, max_velocity: 2.9670, has_acceleration_limits: true, max_acceleration: 6.0,  max_effort: 100.0}
  joint_e:             {has_position_limits: true, min_position: -2.9670, max_position: 2.9670, has_velocity_limits: true, max_velocity: 2.9670, has_acceleration_limits: true, max_acceleration: 6.0,  max_effort: 100.0}
  joint_u:             {has_position_limits: true, min_position: -2.3561, max_position: 2.3561, has_velocity_limits: true, max_velocity: 2.9670, has_acceleration_limits: true, max_acceleration: 6.0,  max_effort: 100.0}
  joint_r:             {has_position_limits: true, min_position: -3.1415, max_position: 3.1415, has_velocity_limits: true, max_velocity: 3.4906, has_acceleration_limits: true, max_acceleration: 8.0,  max_effort: 100.0}
  joint_b:             {has_position_limits: true, min_position: -1.9198, max_position: 1.9198, has_velocity_limits: true, max_velocity: 3.4906, has_acceleration_limits: true, max_acceleration: 8.0,  max_effort: 100.0}
  joint_t:             {has_position_limits: true, min_position: -3.1415, max_position: 3.1415, has_velocity_limits: true, max_velocity: 6.9813, has_acceleration_limits: true, max_acceleration: 12.0, max_effort: 100.0}
