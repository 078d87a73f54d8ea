# The controller's operating mode (ROS-Industrial): unknown, manual (teach) or automatic.
int8 val
int8 UNKNOWN=-1
int8 MANUAL=1
int8 AUTO=2
