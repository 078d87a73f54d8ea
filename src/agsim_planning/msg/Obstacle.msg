# An extra collision obstacle in the world frame, added at run time.
uint8 BOX=0
uint8 SPHERE=1
string name                   # unique, not a link name
uint8 type                    # BOX or SPHERE
float64[] dimensions          # BOX: size x, y, z (m); SPHERE: radius (m)
geometry_msgs/Pose pose       # centre and orientation in world
