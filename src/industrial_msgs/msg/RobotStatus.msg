# The robot controller's state as a ROS-Industrial driver publishes it on robot_status
# (Robot Driver Specification): mode, e-stop, drive power, whether motion is possible and under way,
# whether the controller is in error, and its vendor error code.
Header header
industrial_msgs/RobotMode mode
industrial_msgs/TriState e_stopped
industrial_msgs/TriState drives_powered
industrial_msgs/TriState motion_possible
industrial_msgs/TriState in_motion
industrial_msgs/TriState in_error
int32 error_code
