<?xml version="1.0"?>
<!-- written by hilo-model 0.1.0 -->
<robot name="a1" xmlns:hilo="https://github.com/hilo-robotics/hilo/urdf">
  <hilo:defaults standing_height="0.2686439873082658" joint_pos="0 0.9 -1.8 0 0.9 -1.8 0 0.9 -1.8 0 0.9 -1.8" gravity="0 0 -9.81"/>
  <link name="trunk">
    <inertial>
      <origin xyz="0.012731 0.002186 0.000515" rpy="0 0 0"/>
      <mass value="8.483"/>
      <inertia ixx="0.01683993" ixy="0.000083902" ixz="0.000597679" iyy="0.056579028" iyz="0.000025134" izz="0.064713601"/>
    </inertial>
    <collision name="trunk_box">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.267 0.194 0.114"/></geometry>
    </collision>
  </link>
  <link name="FR_hip">
    <inertial>
      <origin xyz="-0.003311 -0.000635 0.000031" rpy="0 0 0"/>
      <mass value="0.696"/>
      <inertia ixx="0.000469246" ixy="0.000009409" ixz="-0.000000342" iyy="0.00080749" iyz="0.000000466" izz="0.000552929"/>
    </inertial>
  </link>
  <link name="FR_thigh">
    <inertial>
      <origin xyz="-0.003237 0.022327 -0.027326" rpy="0 0 0"/>
      <mass value="1.013"/>
      <inertia ixx="0.005529065" ixy="-0.000004825" ixz="0.000343869" iyy="0.005139339" iyz="-0.000022448" izz="0.001367788"/>
    </inertial>
  </link>
  <link name="FR_calf">
    <inertial>
      <origin xyz="0.004726592920353982 0 -0.13197525663716814" rpy="0 0 0"/>
      <mass value="0.226"/>
      <inertia ixx="0.0033855664519391146" ixy="0" ixz="-0.00016742735341238938" iyy="0.0034034413894656634" iyz="0" izz="0.000043850937526548665"/>
    </inertial>
    <collision name="FR_foot">
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
    <collision name="FR_knee">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
  <link name="FL_hip">
    <inertial>
      <origin xyz="-0.003311 0.000635 0.000031" rpy="0 0 0"/>
      <mass value="0.696"/>
      <inertia ixx="0.000469246" ixy="-0.000009409" ixz="-0.000000342" iyy="0.00080749" iyz="-0.000000466" izz="0.000552929"/>
    </inertial>
  </link>
  <link name="FL_thigh">
    <inertial>
      <origin xyz="-0.003237 -0.022327 -0.027326" rpy="0 0 0"/>
      <mass value="1.013"/>
      <inertia ixx="0.005529065" ixy="0.000004825" ixz="0.000343869" iyy="0.005139339" iyz="0.000022448" izz="0.001367788"/>
    </inertial>
  </link>
  <link name="FL_calf">
    <inertial>
      <origin xyz="0.004726592920353982 0 -0.13197525663716814" rpy="0 0 0"/>
      <mass value="0.226"/>
      <inertia ixx="0.0033855664519391146" ixy="0" ixz="-0.00016742735341238938" iyy="0.0034034413894656634" iyz="0" izz="0.000043850937526548665"/>
    </inertial>
    <collision name="FL_foot">
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
    <collision name="FL_knee">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
  <link name="RR_hip">
    <inertial>
      <origin xyz="0.003311 -0.000635 0.000031" rpy="0 0 0"/>
      <mass value="0.696"/>
      <inertia ixx="0.000469246" ixy="-0.000009409" ixz="0.000000342" iyy="0.00080749" iyz="0.000000466" izz="0.000552929"/>
    </inertial>
  </link>
  <link name="RR_thigh">
    <inertial>
      <origin xyz="-0.003237 0.022327 -0.027326" rpy="0 0 0"/>
      <mass value="1.013"/>
      <inertia ixx="0.005529065" ixy="-0.000004825" ixz="0.000343869" iyy="0.005139339" iyz="-0.000022448" izz="0.001367788"/>
    </inertial>
  </link>
  <link name="RR_calf">
    <inertial>
      <origin xyz="0.004726592920353982 0 -0.13197525663716814" rpy="0 0 0"/>
      <mass value="0.226"/>
      <inertia ixx="0.0033855664519391146" ixy="0" ixz="-0.00016742735341238938" iyy="0.0034034413894656634" iyz="0" izz="0.000043850937526548665"/>
    </inertial>
    <collision name="RR_foot">
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
    <collision name="RR_knee">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
  <link name="RL_hip">
    <inertial>
      <origin xyz="0.003311 0.000635 0.000031" rpy="0 0 0"/>
      <mass value="0.696"/>
      <inertia ixx="0.000469246" ixy="0.000009409" ixz="0.000000342" iyy="0.00080749" iyz="-0.000000466" izz="0.000552929"/>
    </inertial>
  </link>
  <link name="RL_thigh">
    <inertial>
      <origin xyz="-0.003237 -0.022327 -0.027326" rpy="0 0 0"/>
      <mass value="1.013"/>
      <inertia ixx="0.005529065" ixy="0.000004825" ixz="0.000343869" iyy="0.005139339" iyz="0.000022448" izz="0.001367788"/>
    </inertial>
  </link>
  <link name="RL_calf">
    <inertial>
      <origin xyz="0.004726592920353982 0 -0.13197525663716814" rpy="0 0 0"/>
      <mass value="0.226"/>
      <inertia ixx="0.0033855664519391146" ixy="0" ixz="-0.00016742735341238938" iyy="0.0034034413894656634" iyz="0" izz="0.000043850937526548665"/>
    </inertial>
    <collision name="RL_foot">
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
    <collision name="RL_knee">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
  <joint name="FR_hip_joint" type="revolute">
    <origin xyz="0.183 -0.047 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="FR_hip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.802851455917" upper="0.802851455917" effort="33.5" velocity="16"/>
    <dynamics damping="1" friction="0.2"/>
    <hilo:motor armature="0.01" gear_ratio="1" torque_speed="flat"/>
  </joint>
  <joint name="FR_thigh_joint" type="revolute">
    <origin xyz="0 -0.08505 0" rpy="0 0 0"/>
    <parent link="FR_hip"/>
    <child link="FR_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0471975512" upper="4.18879020479" effort="33.5" velocity="16"/>
    <dynamics damping="2" friction="0.2"/>
    <hilo:motor armature="0.01" gear_ratio="1" torque_speed="flat"/>
  </joint>
  <joint name="FR_calf_joint" type="revolute">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="FR_thigh"/>
    <child link="FR_calf"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.69653369433" upper="-0.916297857297" effort="33.5" velocity="16"/>
    <dynamics damping="2" friction="0.2"/>
    <hilo:motor armature="0.01" gear_ratio="1" torque_speed="flat"/>
  </joint>
  <link name="FR_foot"/>
  <joint name="FR_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="FR_calf"/>
    <child link="FR_foot"/>
  </joint>
  <joint name="FL_hip_joint" type="revolute">
    <origin xyz="0.183 0.047 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="FL_hip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.802851455917" upper="0.802851455917" effort="33.5" velocity="16"/>
    <dynamics damping="1" friction="0.2"/>
    <hilo:motor armature="0.01" gear_ratio="1" torque_speed="flat"/>
  </joint>
  <joint name="FL_thigh_joint" type="revolute">
    <origin xyz="0 0.08505 0" rpy="0 0 0"/>
    <parent link="FL_hip"/>
    <child link="FL_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0471975512" upper="4.18879020479" effort="33.5" velocity="16"/>
    <dynamics damping="2" friction="0.2"/>
    <hilo:motor armature="0.01" gear_ratio="1" torque_speed="flat"/>
  </joint>
  <joint name="FL_calf_joint" type="revolute">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="FL_thigh"/>
    <child link="FL_calf"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.69653369433" upper="-0.916297857297" effort="33.5" velocity="16"/>
    <dynamics damping="2" friction="0.2"/>
    <hilo:motor armature="0.01" gear_ratio="1" torque_speed="flat"/>
  </joint>
  <link name="FL_foot"/>
  <joint name="FL_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="FL_calf"/>
    <child link="FL_foot"/>
  </joint>
  <joint name="RR_hip_joint" type="revolute">
    <origin xyz="-0.183 -0.047 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="RR_hip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.802851455917" upper="0.802851455917" effort="33.5" velocity="16"/>
    <dynamics damping="1" friction="0.2"/>
    <hilo:motor armature="0.01" gear_ratio="1" torque_speed="flat"/>
  </joint>
  <joint name="RR_thigh_joint" type="revolute">
    <origin xyz="0 -0.08505 0" rpy="0 0 0"/>
    <parent link="RR_hip"/>
    <child link="RR_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0471975512" upper="4.18879020479" effort="33.5" velocity="16"/>
    <dynamics damping="2" friction="0.2"/>
    <hilo:motor armature="0.01" gear_ratio="1" torque_speed="flat"/>
  </joint>
  <joint name="RR_calf_joint" type="revolute">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="RR_thigh"/>
    <child link="RR_calf"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.69653369433" upper="-0.916297857297" effort="33.5" velocity="16"/>
    <dynamics damping="2" friction="0.2"/>
    <hilo:motor armature="0.01" gear_ratio="1" torque_speed="flat"/>
  </joint>
  <link name="RR_foot"/>
  <joint name="RR_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="RR_calf"/>
    <child link="RR_foot"/>
  </joint>
  <joint name="RL_hip_joint" type="revolute">
    <origin xyz="-0.183 0.047 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="RL_hip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.802851455917" upper="0.802851455917" effort="33.5" velocity="16"/>
    <dynamics damping="1" friction="0.2"/>
    <hilo:motor armature="0.01" gear_ratio="1" torque_speed="flat"/>
  </joint>
  <joint name="RL_thigh_joint" type="revolute">
    <origin xyz="0 0.08505 0" rpy="0 0 0"/>
    <parent link="RL_hip"/>
    <child link="RL_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0471975512" upper="4.18879020479" effort="33.5" velocity="16"/>
    <dynamics damping="2" friction="0.2"/>
    <hilo:motor armature="0.01" gear_ratio="1" torque_speed="flat"/>
  </joint>
  <joint name="RL_calf_joint" type="revolute">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="RL_thigh"/>
    <child link="RL_calf"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.69653369433" upper="-0.916297857297" effort="33.5" velocity="16"/>
    <dynamics damping="2" friction="0.2"/>
    <hilo:motor armature="0.01" gear_ratio="1" torque_speed="flat"/>
  </joint>
  <link name="RL_foot"/>
  <joint name="RL_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="RL_calf"/>
    <child link="RL_foot"/>
  </joint>
  <link name="imu"/>
  <joint name="imu_fixed" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="imu"/>
  </joint>
  <link name="camera"/>
  <joint name="camera_fixed" type="fixed">
    <origin xyz="0.1335 0 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="camera"/>
  </joint>
</robot>
