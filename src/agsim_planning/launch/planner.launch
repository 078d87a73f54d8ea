<launch>
  <!-- agsim planning node (OMPL, replaces MoveIt's move_group for the RRT comparisons) -->
  <arg name="default_planning_time" default="5.0"/>
  <!-- scaling used when a request leaves it at 0 (MoveIt's default_*_scaling_factor) -->
  <arg name="default_velocity_scaling_factor" default="1.0"/>
  <arg name="default_acceleration_scaling_factor" default="1.0"/>
  <rosparam command="load" file="$(find agsim_description)/config/robot.yaml"/>
  <node pkg="agsim_planning" type="planner_node" name="agsim_planner" output="screen">
    <param name="urdf_file" value="$(find agsim_description)/urdf/arm_gantry.urdf"/>
    <param name="joint_limits_file" value="$(find agsim_description)/config/joint_limits.yaml"/>
    <param name="collision_file" value="$(find agsim_description)/config/collision.yaml"/>
    <param name="default_planning_time" value="$(arg default_planning_time)"/>
    <param name="default_velocity_scaling_factor" value="$(arg default_velocity_scaling_factor)"/>
    <param name="default_acceleration_scaling_factor" value="$(arg default_acceleration_scaling_factor)"/>
  </node>
</launch>
