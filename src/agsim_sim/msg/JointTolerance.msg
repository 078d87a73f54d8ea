# As control_msgs/JointTolerance: 0 = not enforced, -1 = no tolerance at all (any error fails)
string name
float64 position
float64 velocity
float64 acceleration
