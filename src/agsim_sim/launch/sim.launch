<launch>
  <!-- The arm-gantry simulator (replaces Gazebo + ros_control): sim node, robot_state_publisher (tf).
       roslaunch agsim_sim sim.launch gravity:=false real_time_factor:=0 -->
  <arg name="gravity" default="true"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="paused" default="false"/>
  <param name="/use_sim_time" value="true"/>
  <param name="robot_description" textfile="$(find agsim_description)/urdf/arm_gantry.urdf"/>
  <rosparam file="$(find agsim_description)/config/controllers.yaml" command="load"/>
  <node pkg="agsim_sim" type="sim_node" name="agsim_sim" output="screen" required="true">
    <param name="gravity" value="$(arg gravity)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="paused" value="$(arg paused)"/>
  </node>
  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher"/>
</launch>
