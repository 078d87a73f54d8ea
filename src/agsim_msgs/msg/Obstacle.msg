# An extra collision obstacle in the world frame, added at run time (as a MoveIt CollisionObject's
# primitive): shape.type BOX = 1 (dimensions x, y, z), SPHERE = 2 (radius), CYLINDER = 3 (height, radius;
# axis along the pose's z). Other shape types are refused.
string name                       # unique, not a link name
shape_msgs/SolidPrimitive shape
geometry_msgs/Pose pose           # centre and orientation in world
