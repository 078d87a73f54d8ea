<?xml version="1.0"?>
<!--
  agsim: Yaskawa Motoman SIA10D 7-DOF arm on a 2-axis XY gantry above a tow tank.
  Plain URDF with primitives only (no meshes). Kinematics, limits and inertias from
  shared/reference/arm_gantry_facts.md (thesis Figs. 9-10); geometry sized from the CAD
  bounding boxes there. World frame: z up, x along the tank and the x-gantry travel.
-->
<robot name="arm_gantry">

  <material name="steel"><color rgba="0.30 0.30 0.30 1.0"/></material>
  <material name="aluminium"><color rgba="0.70 0.72 0.75 1.0"/></material>
  <material name="motoman_blue"><color rgba="0.05 0.28 0.63 1.0"/></material>
  <material name="motoman_white"><color rgba="0.92 0.92 0.92 1.0"/></material>
  <material name="tank_glass"><color rgba="0.45 0.70 0.90 0.55"/></material>

  <link name="world"/>

  <!-- ===================== tow tank (fixed, open top) ===================== -->
  <!-- outer box x [-0.985, 4.015], y [-2.852, -1.250], z [0, 1.286]; walls 0.05 m -->
  <joint name="tank_to_world" type="fixed">
    <origin xyz="1.515 -2.051 0" rpy="0 0 0"/>
    <parent link="world"/>
    <child link="tank"/>
  </joint>
  <link name="tank">
    <visual name="floor">
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><box size="5.0 1.602 0.05"/></geometry>
      <material name="tank_glass"/>
    </visual>
    <visual name="wall_x_min">
      <origin xyz="-2.475 0 0.643" rpy="0 0 0"/>
      <geometry><box size="0.05 1.602 1.286"/></geometry>
      <material name="tank_glass"/>
    </visual>
    <visual name="wall_x_max">
      <origin xyz="2.475 0 0.643" rpy="0 0 0"/>
      <geometry><box size="0.05 1.602 1.286"/></geometry>
      <material name="tank_glass"/>
    </visual>
    <visual name="wall_y_min">
      <origin xyz="0 -0.776 0.643" rpy="0 0 0"/>
      <geometry><box size="5.0 0.05 1.286"/></geometry>
      <material name="tank_glass"/>
    </visual>
    <visual name="wall_y_max">
      <origin xyz="0 0.776 0.643" rpy="0 0 0"/>
      <geometry><box size="5.0 0.05 1.286"/></geometry>
      <material name="tank_glass"/>
    </visual>
    <collision name="floor">
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><box size="5.0 1.602 0.05"/></geometry>
    </collision>
    <collision name="wall_x_min">
      <origin xyz="-2.475 0 0.643" rpy="0 0 0"/>
      <geometry><box size="0.05 1.602 1.286"/></geometry>
    </collision>
    <collision name="wall_x_max">
      <origin xyz="2.475 0 0.643" rpy="0 0 0"/>
      <geometry><box size="0.05 1.602 1.286"/></geometry>
    </collision>
    <collision name="wall_y_min">
      <origin xyz="0 -0.776 0.643" rpy="0 0 0"/>
      <geometry><box size="5.0 0.05 1.286"/></geometry>
    </collision>
    <collision name="wall_y_max">
      <origin xyz="0 0.776 0.643" rpy="0 0 0"/>
      <geometry><box size="5.0 0.05 1.286"/></geometry>
    </collision>
  </link>

  <!-- ===================== XY gantry ===================== -->
  <joint name="xystagebase_link_to_world" type="fixed">
    <origin xyz="0 0 3.0" rpy="0 0 1.5707963"/>
    <parent link="world"/>
    <child link="xystagebase_link"/>
  </joint>

  <!-- x slides: two rails along the travel (link -y), at the x ends of the CAD box
       x [-5.051, 0.060], y [-4.974, 0.055], z [-0.102, 0.058] -->
  <link name="xystagebase_link">
    <inertial>
      <origin xyz="-2.4957 -2.5004 -0.031256" rpy="0 0 0"/>
      <mass value="76.947"/>
      <inertia ixx="126.91" ixy="6.262e-06" ixz="0.00018024" iyy="0.21414" iyz="-0.00083152" izz="126.92"/>
    </inertial>
    <visual name="rail_a">
      <origin xyz="-4.976 -2.4595 -0.022" rpy="0 0 0"/>
      <geometry><box size="0.15 5.029 0.16"/></geometry>
      <material name="steel"/>
    </visual>
    <visual name="rail_b">
      <origin xyz="-0.015 -2.4595 -0.022" rpy="0 0 0"/>
      <geometry><box size="0.15 5.029 0.16"/></geometry>
      <material name="steel"/>
    </visual>
    <collision name="rail_a">
      <origin xyz="-4.976 -2.4595 -0.022" rpy="0 0 0"/>
      <geometry><box size="0.15 5.029 0.16"/></geometry>
    </collision>
    <collision name="rail_b">
      <origin xyz="-0.015 -2.4595 -0.022" rpy="0 0 0"/>
      <geometry><box size="0.15 5.029 0.16"/></geometry>
    </collision>
  </link>

  <joint name="xgantry_baselink" type="prismatic">
    <origin xyz="-2.4956 -0.44133 0.004434" rpy="-1.5708 0 -1.5708"/>
    <parent link="xystagebase_link"/>
    <child link="xystagexgantry"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.25" upper="3.0" velocity="1.0" effort="2900"/>
  </joint>

  <!-- bridge: CAD box x [0.030, 0.645], y [-0.205, 0.101], z [-2.585, 2.585] -->
  <link name="xystagexgantry">
    <inertial>
      <origin xyz="-2.5159 -0.77243 0.072707" rpy="0 0 0"/>
      <mass value="408.084"/>
      <inertia ixx="0.9196" ixy="-0.026539" ixz="0.24074" iyy="179.13" iyz="0.00037916" izz="179.86"/>
    </inertial>
    <visual>
      <origin xyz="0.3375 -0.052 0" rpy="0 0 0"/>
      <geometry><box size="0.615 0.306 5.17"/></geometry>
      <material name="aluminium"/>
    </visual>
    <collision>
      <origin xyz="0.3375 -0.052 0" rpy="0 0 0"/>
      <geometry><box size="0.615 0.306 5.17"/></geometry>
    </collision>
  </link>

  <joint name="ytrackplate_xgantry" type="prismatic">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="xystagexgantry"/>
    <child link="xystageytrackplate"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="0.75" velocity="1.0" effort="1300"/>
  </joint>

  <!-- carriage plate: CAD box x [0.163, 0.630], y [-0.305, 0.649], z [0.338, 0.846] -->
  <link name="xystageytrackplate">
    <inertial>
      <origin xyz="-1.9035 -0.76172 -0.31360" rpy="0 0 0"/>
      <mass value="113.22"/>
      <inertia ixx="5.91515" ixy="0.002199" ixz="-0.006674" iyy="5.10940" iyz="1.46597" izz="2.09488"/>
    </inertial>
    <visual>
      <origin xyz="0.3965 0.172 0.592" rpy="0 0 0"/>
      <geometry><box size="0.467 0.954 0.508"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0.3965 0.172 0.592" rpy="0 0 0"/>
      <geometry><box size="0.467 0.954 0.508"/></geometry>
    </collision>
  </link>

  <joint name="motomantoxystage" type="fixed">
    <origin xyz="0.29 0.645 0.6" rpy="-1.577 -1.557 0"/>
    <parent link="xystageytrackplate"/>
    <child link="xystagesia10dbase_link"/>
  </joint>

  <!-- ===================== Motoman SIA10D (hangs from the carriage) ===================== -->
  <link name="xystagesia10dbase_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="400"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.10" length="0.28"/></geometry>
      <material name="motoman_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.10" length="0.28"/></geometry>
    </collision>
  </link>

  <joint name="joint_s" type="revolute">
    <origin xyz="0 0 0.36" rpy="0 0 0"/>
    <parent link="xystagesia10dbase_link"/>
    <child link="xystagelink_s"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1415" upper="3.1415" velocity="2.9670" effort="100"/>
  </joint>
  <link name="xystagelink_s">
    <inertial>
      <origin xyz="0 0.004645 -0.018976" rpy="0 0 0"/>
      <mass value="13.746057"/>
      <inertia ixx="0.070028" ixy="0" ixz="0" iyy="0.077808" iyz="0" izz="0.043655"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.12"/></geometry>
      <material name="motoman_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.12"/></geometry>
    </collision>
  </link>

  <joint name="joint_l" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="xystagelink_s"/>
    <child link="xystagelink_l"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.9198" upper="1.9198" velocity="2.9670" effort="100"/>
  </joint>
  <link name="xystagelink_l">
    <inertial>
      <origin xyz="0.114221 0 0.018935" rpy="0 0 0"/>
      <mass value="5.227999"/>
      <inertia ixx="0.016063" ixy="0" ixz="0" iyy="0.105229" iyz="0" izz="0.102509"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.18" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.20"/></geometry>
      <material name="motoman_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.18" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.20"/></geometry>
    </collision>
  </link>

  <joint name="joint_e" type="revolute">
    <origin xyz="0 0 0.36" rpy="0 0 0"/>
    <parent link="xystagelink_l"/>
    <child link="xystagelink_e"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670" upper="2.9670" velocity="2.9670" effort="100"/>
  </joint>
  <link name="xystagelink_e">
    <inertial>
      <origin xyz="0 -0.011901 -0.036024" rpy="0 0 0"/>
      <mass value="4.7092004"/>
      <inertia ixx="0.030190" ixy="0" ixz="0" iyy="0.030943" iyz="0" izz="0.009676"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.085"/></geometry>
      <material name="motoman_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.085"/></geometry>
    </collision>
  </link>

  <joint name="joint_u" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="xystagelink_e"/>
    <child link="xystagelink_u"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.3561" upper="2.3561" velocity="2.9670" effort="100"/>
  </joint>
  <link name="xystagelink_u">
    <inertial>
      <origin xyz="0 -0.015659 0.135258" rpy="0 0 0"/>
      <mass value="3.1488649"/>
      <inertia ixx="0.083840" ixy="0" ixz="0" iyy="0.006164" iyz="0" izz="0.083292"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.18" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.20"/></geometry>
      <material name="motoman_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.18" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.20"/></geometry>
    </collision>
  </link>

  <joint name="joint_r" type="revolute">
    <origin xyz="0 0 0.36" rpy="0 0 0"/>
    <parent link="xystagelink_u"/>
    <child link="xystagelink_r"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.1415" upper="3.1415" velocity="3.4906" effort="100"/>
  </joint>
  <link name="xystagelink_r">
    <inertial>
      <origin xyz="0 -0.011272 -0.0416" rpy="0 0 0"/>
      <mass value="3.0270943"/>
      <inertia ixx="0.017471" ixy="0" ixz="0" iyy="0.017175" iyz="0" izz="0.004901"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="motoman_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
  </link>

  <joint name="joint_b" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="xystagelink_r"/>
    <child link="xystagelink_b"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.9198" upper="1.9198" velocity="3.4906" effort="100"/>
  </joint>
  <link name="xystagelink_b">
    <inertial>
      <origin xyz="0 0.007436 0.078721" rpy="0 0 0"/>
      <mass value="2.3902999"/>
      <inertia ixx="0.080" ixy="0" ixz="0" iyy="0.003838" iyz="0" izz="0.080"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.08"/></geometry>
      <material name="motoman_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.08"/></geometry>
    </collision>
  </link>

  <joint name="joint_t" type="revolute">
    <origin xyz="0 0 0.155" rpy="0 0 0"/>
    <parent link="xystagelink_b"/>
    <child link="xystagelink_t"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.1415" upper="3.1415" velocity="6.9813" effort="100"/>
  </joint>
  <!-- tool flange; its origin is the end effector -->
  <link name="xystagelink_t">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.63670412"/>
      <inertia ixx="0.000585" ixy="0" ixz="0" iyy="0.000593" iyz="0" izz="0.001081"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.025"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.025"/></geometry>
    </collision>
  </link>

  <!-- ===================== ros_control transmissions (thesis Fig. 9) ===================== -->
  <transmission name="transmission_xgantry_baselink">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="xgantry_baselink">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="xgantry_baselink_motor">
      <mechanicalReduction>1</mechanicalReduction>
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </actuator>
  </transmission>
  <transmission name="transmission_ytrackplate_xgantry">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="ytrackplate_xgantry">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="ytrackplate_xgantry_motor">
      <mechanicalReduction>1</mechanicalReduction>
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </actuator>
  </transmission>
  <transmission name="transmission_joint_s">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_s">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_s_motor">
      <mechanicalReduction>1</mechanicalReduction>
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </actuator>
  </transmission>
  <transmission name="transmission_joint_l">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_l">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_l_motor">
      <mechanicalReduction>1</mechanicalReduction>
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </actuator>
  </transmission>
  <transmission name="transmission_joint_e">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_e">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_e_motor">
      <mechanicalReduction>1</mechanicalReduction>
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </actuator>
  </transmission>
  <transmission name="transmission_joint_u">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_u">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_u_motor">
      <mechanicalReduction>1</mechanicalReduction>
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </actuator>
  </transmission>
  <transmission name="transmission_joint_r">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_r">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_r_motor">
      <mechanicalReduction>1</mechanicalReduction>
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </actuator>
  </transmission>
  <transmission name="transmission_joint_b">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_b">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_b_motor">
      <mechanicalReduction>1</mechanicalReduction>
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </actuator>
  </transmission>
  <transmission name="transmission_joint_t">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_t">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_t_motor">
      <mechanicalReduction>1</mechanicalReduction>
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </actuator>
  </transmission>
</robot>
