# As control_msgs/JointTolerance (ros_controllers' semantics): > 0 replaces the controller's default
# tolerance, 0 keeps the default, < 0 removes it (not enforced: any error is accepted).
string name
float64 position
float64 velocity
float64 acceleration
