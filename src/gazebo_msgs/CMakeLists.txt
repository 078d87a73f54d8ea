cmake_minimum_required(VERSION 3.10)
project(gazebo_msgs)

# The subset of ROS 1 gazebo_msgs (noetic-devel wire format) agsim serves; md5-identical to upstream.
find_package(catkin REQUIRED COMPONENTS geometry_msgs message_generation std_msgs)

add_service_files(FILES ApplyBodyWrench.srv BodyRequest.srv)
generate_messages(DEPENDENCIES geometry_msgs std_msgs)

catkin_package(CATKIN_DEPENDS geometry_msgs message_runtime std_msgs)
