<?xml version="1.0"?>
<robot name="mini">
  <link name="base"/>
  <joint name="floating_base" type="fixed"><parent link="base"/><child link="trunk"/></joint>
  <link name="trunk">
    <inertial><origin xyz="0.01 0 0"/><mass value="5"/><inertia ixx="0.02" iyy="0.06" izz="0.07"/></inertial>
    <collision><geometry><box size="0.3 0.1 0.1"/></geometry></collision>
    <visual><geometry><mesh filename="trunk.stl"/></geometry></visual>
  </link>
  <joint name="FR_hip_joint" type="revolute">
    <origin xyz="0.19 -0.05 0"/><parent link="trunk"/><child link="FR_hip"/><axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="0.8" effort="20" velocity="30"/>
  </joint>
  <link name="FR_hip"><inertial><mass value="0.5"/><inertia ixx="0.001" iyy="0.001" izz="0.001"/></inertial></link>
  <joint name="FR_thigh_joint" type="revolute">
    <origin xyz="0 -0.08 0"/><parent link="FR_hip"/><child link="FR_thigh"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="4" effort="20" velocity="30"/><dynamics damping="0.5" friction="0.1"/>
  </joint>
  <link name="FR_thigh"><inertial><mass value="1"/><inertia ixx="0.004" iyy="0.004" izz="0.001"/></inertial></link>
  <joint name="FR_calf_joint" type="revolute">
    <origin xyz="0 0 -0.2"/><parent link="FR_thigh"/><child link="FR_calf"/><axis xyz="0 1 0"/>
    <limit lower="-2.7" upper="-0.9" effort="30" velocity="20"/>
  </joint>
  <link name="FR_calf"><inertial><mass value="0.2"/><inertia ixx="0.001" iyy="0.001" izz="0.0001"/></inertial></link>
  <joint name="FR_foot_fixed" type="fixed"><origin xyz="0 0 -0.2"/><parent link="FR_calf"/><child link="FR_foot"/></joint>
  <link name="FR_foot">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5"/></inertial>
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
</robot>