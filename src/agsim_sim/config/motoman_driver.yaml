# agsim_sim.motoman: the acceptance rules of motoman_driver (ROS-Industrial, FS100/DX100 controllers) for the
# SIA10D, as `rosrun agsim_sim motoman_driver` enforces them in front of the simulator. Every number and text is
# read from the upstream sources (ros-industrial/motoman 433be15 "motoman", ros-industrial/industrial_core
# "industrial_core"); paths are relative to those repositories. The node reads this file unless
# ~config names another one; a key set as a private parameter of the node overrides the file's value.

# --- the group (motoman_sia10d_support/config/joint_names_sia10d.yaml:1, loaded by
#     motoman_sia10d_support/launch/robot_interface_streaming_sia10d.launch:17)
controller_joint_names: [joint_s, joint_l, joint_e, joint_u, joint_r, joint_b, joint_t]

# --- the ROS side (motion_streaming_interface: MotomanJointTrajectoryStreamer)
# start tolerance, rad, a FULL range: isWithinRange accepts |q_start - q_current| <= start_pos_tol / 2 = 5e-5 rad
# (motoman: motoman_driver/src/joint_trajectory_streamer.cpp:63, used at :596-600;
#  industrial_core: industrial_robot_client/src/utils.cpp:57 half_range = full_range / 2.0, :162 the keyed form)
start_pos_tol: 1.0e-4
# max age of the current position, s (motoman_driver/src/joint_trajectory_streamer.cpp:62). The check at :591
# computes (stamp - now) > pos_stale_time, so it fires only for a joint state stamped > 1 s in the FUTURE; a stale
# one passes. agsim reproduces the check as written.
pos_stale_time: 1.0
# velocity limits: the URDF's (robot_description) when none are given
# (motoman_driver/src/industrial_robot_client/joint_trajectory_interface.cpp:116-118); the check is |v| > limit,
# per point and joint (:678-685). agsim reads robot_description, else these (the SIA10D's URDF limits, rad/s:
# motoman_sia10d_support/urdf/sia10d_macro.xacro:238-280, equal to agsim's arm_gantry.urdf).
velocity_limits: {joint_s: 2.9670, joint_l: 2.9670, joint_e: 2.9670, joint_u: 2.9670, joint_r: 3.4906,
                  joint_b: 3.4906, joint_t: 6.9813}
# points per message: motoman STREAMS one JointTrajPtFull per simple message
# (motoman_driver/src/joint_trajectory_streamer.cpp:216-266),
# so a trajectory has no point limit; the streamer pads a trajectory to min_buffer_size points
# (motoman_driver/src/industrial_robot_client/joint_trajectory_streamer.cpp:186-190), 1 for motoman
# (motoman_driver/include/motoman_driver/joint_trajectory_streamer.h:81). The limit per message is the JointData
# size: at most 10 joints per point (industrial_core simple_message/include/simple_message/joint_data.h:157,
# refused in joint_trajectory_streamer.cpp:405-407). (industrial_core's download JointTraj holds 200 points,
# simple_message/include/simple_message/joint_traj.h:169; motoman_driver does not download.)
max_joints_per_point: 10
min_buffer_size: 1

# --- the controller side (MotoROS, motoman_driver/MotoPlus): replies that abort the streaming
# "Aborting Trajectory.  Failed to send point (#N): <result> (<code>) : <subcode text> (<subcode>)"
# (motoman_driver/src/joint_trajectory_streamer.cpp:547-549, format motoman_driver/src/motion_ctrl.cpp:199-205)
# first point vs the controller's COMMAND position, 30 pulses (MotoPlus/Controller.h:76, MotionServer.c:1233-1249,
# subcode 3011 ROS_RESULT_INVALID_DATA_START_POS, MotoPlus/SimpleMessage.h:139). The SIA10D's pulses per radian are
# controller parameters that the sources do not give: agsim uses this tolerance (rad, per joint) for 30 pulses.
controller_start_tolerance: 1.0e-3
# speed per point vs the controller's max speed (MotionServer.c:1252-1257 the first point, :1311-1324 the others,
# subcode 3013 INVALID_DATA_SPEED); the controller's maxSpeed parameters are not in the sources: agsim uses
# velocity_limits.
# the time of every point must be < 14400 s (MotoPlus/MotionServer.h:40 MAX_TRAJECTORY_TIME_LENGTH,
# MotionServer.c:1135-1139, subcode 3016 INVALID_DATA_TIME)
max_trajectory_time: 14400.0
# a point whose time is not after the previous one is not interpolated (MotionServer.c:1417-1432, a console
# warning, no reply code): agsim drops it and logs the controller's warning. A time of 0 after the first point is
# refused on the ROS side ("Missing valid timestamp data", joint_trajectory_interface.cpp:689-690).
# in_motion: points queued, or feedback farther than 30 pulses from the command (MotoPlus/Controller.c:620-660);
# agsim: a goal executing, or |desired - actual| > in_motion_tolerance (rad) on an arm joint
in_motion_tolerance: 1.0e-3
# streaming lasts while the controller's queue takes points: motoman's state is STREAMING until the last point
# is accepted (motoman_driver/src/joint_trajectory_streamer.cpp:489-494), and a new trajectory meanwhile is
# refused with a stop (motoman_driver/src/industrial_robot_client/joint_trajectory_streamer.cpp:134-144). MotoROS
# accepts a point when the previous segment is in its increment queue (MotionServer.c:1297-1300; Q_SIZE 200
# increments, CtrlGroup.h:36, of one interpolation period: 4 ms on the FS100, an assumption): agsim ends
# STREAMING this long (s) before the trajectory's end.
queue_lookahead: 0.8

# --- joint_trajectory_action (FS100: version0 true, robot_interface_streaming_fs100.launch:11, so industrial_core's
#     industrial_robot_client/joint_trajectory_action, robot_interface_streaming.launch:58-59)
# goal threshold, rad, a FULL range as above (industrial_robot_client/src/joint_trajectory_action.cpp:43, :52;
# param ~constraints/goal_threshold)
goal_threshold: 0.01
# the watchdog: a goal is aborted when no feedback_states arrive for this long, in ROS time (:42, :80-108)
watchdog_period: 1.0

# --- agsim: where the simulator is
sim_joint_states: /joint_states
sim_controller_state: /arm_gantry_controller/state
sim_status: /sim/status
sim_command: /arm_gantry_controller/command
