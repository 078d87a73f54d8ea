<launch>
  <!-- AICO planning node for the arm-gantry (services ~plan_reach, ~plan_tracking) -->
  <node pkg="agsim_aico" type="aico_node" name="aico_node" output="screen"/>
</launch>
