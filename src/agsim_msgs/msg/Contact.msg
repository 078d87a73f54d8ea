# One contact between two links (link_b is "tank" for the tow tank), penetration depth >= 0 in m
string link_a
string link_b
float64 depth
geometry_msgs/Point position
