"""agsim_sim: pybullet simulator core (ROS-free) and its ROS node adapter."""
