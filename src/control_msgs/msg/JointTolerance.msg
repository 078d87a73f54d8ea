# How far position, velocity and acceleration may deviate from the set point.
# 0: unspecified (the server's default stays); -1: erased (no limit on this joint).
string name
float64 position      # rad or m
float64 velocity      # rad/s or m/s
float64 acceleration  # rad/s^2 or m/s^2
