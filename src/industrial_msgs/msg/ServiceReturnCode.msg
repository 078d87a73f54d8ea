# Outcome of a ROS-Industrial service call: success (1) or failure (-1).
int8 val
int8 SUCCESS = 1
int8 FAILURE = -1
