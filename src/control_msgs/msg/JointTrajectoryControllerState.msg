# A joint trajectory controller's desired, actual and error state.
Header header
string[] joint_names
trajectory_msgs/JointTrajectoryPoint desired
trajectory_msgs/JointTrajectoryPoint actual
trajectory_msgs/JointTrajectoryPoint error  # redundant (desired - actual), for convenience
