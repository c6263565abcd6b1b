<?xml version="1.0"?>
<!-- A 7-DoF arm with the geometry, masses and limits of a Kinova Gen3 (no vision
     module) as an outside URDF gives them: a light last link (0.364 kg, 2.4e-4 kg m^2
     about its axis) on a 9 N m drive. Written for the tests; no meshes. -->
<robot name="light_wrist_arm">
  <link name="base_link"><inertial><origin xyz="-0.000648 -0.000166 0.084487" rpy="0 0 0"/><mass value="1.697"/><inertia ixx="0.004622" ixy="9e-06" ixz="6e-05" iyy="0.004495" iyz="9e-06" izz="0.002079"/></inertial></link>
  <link name="shoulder_link"><inertial><origin xyz="-2.3e-05 -0.010364 -0.07336" rpy="0 0 0"/><mass value="1.3773"/><inertia ixx="0.00457" ixy="1e-06" ixz="2e-06" iyy="0.004831" iyz="0.000448" izz="0.001409"/></inertial></link>
  <link name="half_arm_1_link"><inertial><origin xyz="-4.4e-05 -0.09958 -0.013278" rpy="0 0 0"/><mass value="1.1636"/><inertia ixx="0.011088" ixy="5e-06" ixz="0.0" iyy="0.001072" iyz="-0.000691" izz="0.011255"/></inertial></link>
  <link name="half_arm_2_link"><inertial><origin xyz="-4.4e-05 -0.006641 -0.117892" rpy="0 0 0"/><mass value="1.1636"/><inertia ixx="0.010932" ixy="0.0" ixz="-7e-06" iyy="0.011127" iyz="0.000606" izz="0.001043"/></inertial></link>
  <link name="forearm_link"><inertial><origin xyz="-1.8e-05 -0.075478 -0.015006" rpy="0 0 0"/><mass value="0.9302"/><inertia ixx="0.008147" ixy="-1e-06" ixz="0.0" iyy="0.000631" iyz="-0.0005" izz="0.008316"/></inertial></link>
  <link name="spherical_wrist_1_link"><inertial><origin xyz="1e-06 -0.009432 -0.063883" rpy="0 0 0"/><mass value="0.6781"/><inertia ixx="0.001596" ixy="0.0" ixz="0.0" iyy="0.001607" iyz="0.000256" izz="0.000399"/></inertial></link>
  <link name="spherical_wrist_2_link"><inertial><origin xyz="1e-06 -0.045483 -0.00965" rpy="0 0 0"/><mass value="0.6781"/><inertia ixx="0.001641" ixy="0.0" ixz="0.0" iyy="0.00041" iyz="-0.000278" izz="0.001641"/></inertial></link>
  <link name="bracelet_link"><inertial><origin xyz="-9.3e-05 0.000132 -0.022905" rpy="0 0 0"/><mass value="0.364"/><inertia ixx="0.000214" ixy="0.0" ixz="-1e-06" iyy="0.000223" iyz="1e-06" izz="0.00024"/></inertial></link>
  <joint name="joint_1" type="continuous"><origin xyz="0 0 0.15643" rpy="3.141593 0 0"/><parent link="base_link"/><child link="shoulder_link"/><axis xyz="0 0 1"/><limit effort="39" velocity="1.3963"/></joint>
  <joint name="joint_2" type="revolute"><origin xyz="0 0.005375 -0.12838" rpy="1.570796 0 0"/><parent link="shoulder_link"/><child link="half_arm_1_link"/><axis xyz="0 0 1"/><limit lower="-2.41" upper="2.41" effort="39" velocity="1.3963"/></joint>
  <joint name="joint_3" type="continuous"><origin xyz="0 -0.21038 -0.006375" rpy="-1.570796 0 0"/><parent link="half_arm_1_link"/><child link="half_arm_2_link"/><axis xyz="0 0 1"/><limit effort="39" velocity="1.3963"/></joint>
  <joint name="joint_4" type="revolute"><origin xyz="0 0.006375 -0.21038" rpy="1.570796 0 0"/><parent link="half_arm_2_link"/><child link="forearm_link"/><axis xyz="0 0 1"/><limit lower="-2.66" upper="2.66" effort="39" velocity="1.3963"/></joint>
  <joint name="joint_5" type="continuous"><origin xyz="0 -0.20843 -0.006375" rpy="-1.570796 0 0"/><parent link="forearm_link"/><child link="spherical_wrist_1_link"/><axis xyz="0 0 1"/><limit effort="9" velocity="1.2218"/></joint>
  <joint name="joint_6" type="revolute"><origin xyz="0 0.00017505 -0.10593" rpy="1.570796 0 0"/><parent link="spherical_wrist_1_link"/><child link="spherical_wrist_2_link"/><axis xyz="0 0 1"/><limit lower="-2.23" upper="2.23" effort="9" velocity="1.2218"/></joint>
  <joint name="joint_7" type="continuous"><origin xyz="0 -0.10593 -0.00017505" rpy="-1.570796 0 0"/><parent link="spherical_wrist_2_link"/><child link="bracelet_link"/><axis xyz="0 0 1"/><limit effort="9" velocity="1.2218"/></joint>
</robot>
