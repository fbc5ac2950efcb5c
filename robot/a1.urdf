<?xml version="1.0"?>
<!--
  Unitree A1 for the gait-energetics pipeline: the single description read by both MuJoCo and Pinocchio.

  Written for this project from the numbers of Unitree's a1_description xacro as spawned in the paper's
  Gazebo runs (see shared/reference/a1_model.md, section 9.2): total mass 12.777 kg, primitive collision
  shapes only (no meshes), joint damping and friction 0 (an actuator model adds them where wanted).
  Units: m, kg, kg m^2, rad, N m, rad/s.  Frames: x forward, y left, z up.
  Leg order FR, FL, RR, RL.  The foot link is fixed 0.2 m below the knee at the foot-sphere centre.
-->
<robot name="a1">
  <mujoco>
    <!-- MuJoCo's URDF importer: keep the trunk free of fused visuals; fixed links (feet, IMU) stay bodies without joints. -->
    <compiler discardvisual="true" fusestatic="false" balanceinertia="false" angle="radian"/>
  </mujoco>
  <link name="trunk">
    <inertial>
      <origin xyz="0 0.0041 -0.0005" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.0158533" ixy="-3.66e-05" ixz="-6.11e-05" iyy="0.0377999" iyz="-2.75e-05" izz="0.0456542"/>
    </inertial>
    <collision name="trunk_box">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.267 0.194 0.114"/></geometry>
    </collision>
  </link>
  <joint name="imu_joint" type="fixed">
    <parent link="trunk"/>
    <child link="imu_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="imu_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>

  <!-- FR leg: front_hind = +1, mirror (left +1, right -1) = -1 -->
  <joint name="FR_hip_joint" type="revolute">
    <parent link="trunk"/>
    <child link="FR_hip"/>
    <origin xyz="0.1805 -0.047 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <dynamics damping="0" friction="0"/>
    <limit lower="-0.802851455917" upper="0.802851455917" effort="33.5" velocity="21"/>
  </joint>
  <link name="FR_hip">
    <inertial>
      <origin xyz="-0.003875 -0.001622 4.2e-05" rpy="0 0 0"/>
      <mass value="0.595"/>
      <inertia ixx="0.000402747" ixy="8.709e-06" ixz="-2.97e-07" iyy="0.000691123" iyz="5.45e-07" izz="0.000487919"/>
    </inertial>
    <collision name="FR_hip_cyl">
      <origin xyz="0 0 0" rpy="1.57079633 0 0"/>
      <geometry><cylinder length="0.04" radius="0.046"/></geometry>
    </collision>
    <collision name="FR_thigh_shoulder_cyl">
      <origin xyz="0 -0.081 0" rpy="1.57079633 0 0"/>
      <geometry><cylinder length="0.032" radius="0.041"/></geometry>
    </collision>
  </link>
  <joint name="FR_thigh_joint" type="revolute">
    <parent link="FR_hip"/>
    <child link="FR_thigh"/>
    <origin xyz="0 -0.0838 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0" friction="0"/>
    <limit lower="-1.0471975512" upper="4.18879020479" effort="33.5" velocity="21"/>
  </joint>
  <link name="FR_thigh">
    <inertial>
      <origin xyz="-0.003574 0.019529 -0.030323" rpy="0 0 0"/>
      <mass value="0.888"/>
      <inertia ixx="0.005251806" ixy="2.168e-06" ixz="0.000346889" iyy="0.005000475" iyz="2.8174e-05" izz="0.0011102"/>
    </inertial>
    <collision name="FR_thigh_box">
      <origin xyz="0 0 -0.1" rpy="0 1.57079633 0"/>
      <geometry><box size="0.2 0.0245 0.034"/></geometry>
    </collision>
  </link>
  <joint name="FR_calf_joint" type="revolute">
    <parent link="FR_thigh"/>
    <child link="FR_calf"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0" friction="0"/>
    <limit lower="-2.69653369433" upper="-0.916297857297" effort="33.5" velocity="21"/>
  </joint>
  <link name="FR_calf">
    <inertial>
      <origin xyz="0.007105 -0.000239 -0.096933" rpy="0 0 0"/>
      <mass value="0.151"/>
      <inertia ixx="0.002344758" ixy="0" ixz="-0.000141275" iyy="0.002360755" iyz="0" izz="3.1158e-05"/>
    </inertial>
    <collision name="FR_calf_box">
      <origin xyz="0 0 -0.1" rpy="0 1.57079633 0"/>
      <geometry><box size="0.2 0.016 0.016"/></geometry>
    </collision>
  </link>
  <joint name="FR_foot_fixed" type="fixed">
    <parent link="FR_calf"/>
    <child link="FR_foot"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
  </joint>
  <link name="FR_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <collision name="FR_foot_sphere">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>

  <!-- FL leg: front_hind = +1, mirror (left +1, right -1) = +1 -->
  <joint name="FL_hip_joint" type="revolute">
    <parent link="trunk"/>
    <child link="FL_hip"/>
    <origin xyz="0.1805 0.047 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <dynamics damping="0" friction="0"/>
    <limit lower="-0.802851455917" upper="0.802851455917" effort="33.5" velocity="21"/>
  </joint>
  <link name="FL_hip">
    <inertial>
      <origin xyz="-0.003875 0.001622 4.2e-05" rpy="0 0 0"/>
      <mass value="0.595"/>
      <inertia ixx="0.000402747" ixy="-8.709e-06" ixz="-2.97e-07" iyy="0.000691123" iyz="-5.45e-07" izz="0.000487919"/>
    </inertial>
    <collision name="FL_hip_cyl">
      <origin xyz="0 0 0" rpy="1.57079633 0 0"/>
      <geometry><cylinder length="0.04" radius="0.046"/></geometry>
    </collision>
    <collision name="FL_thigh_shoulder_cyl">
      <origin xyz="0 0.081 0" rpy="1.57079633 0 0"/>
      <geometry><cylinder length="0.032" radius="0.041"/></geometry>
    </collision>
  </link>
  <joint name="FL_thigh_joint" type="revolute">
    <parent link="FL_hip"/>
    <child link="FL_thigh"/>
    <origin xyz="0 0.0838 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0" friction="0"/>
    <limit lower="-1.0471975512" upper="4.18879020479" effort="33.5" velocity="21"/>
  </joint>
  <link name="FL_thigh">
    <inertial>
      <origin xyz="-0.003574 -0.019529 -0.030323" rpy="0 0 0"/>
      <mass value="0.888"/>
      <inertia ixx="0.005251806" ixy="-2.168e-06" ixz="0.000346889" iyy="0.005000475" iyz="-2.8174e-05" izz="0.0011102"/>
    </inertial>
    <collision name="FL_thigh_box">
      <origin xyz="0 0 -0.1" rpy="0 1.57079633 0"/>
      <geometry><box size="0.2 0.0245 0.034"/></geometry>
    </collision>
  </link>
  <joint name="FL_calf_joint" type="revolute">
    <parent link="FL_thigh"/>
    <child link="FL_calf"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0" friction="0"/>
    <limit lower="-2.69653369433" upper="-0.916297857297" effort="33.5" velocity="21"/>
  </joint>
  <link name="FL_calf">
    <inertial>
      <origin xyz="0.007105 -0.000239 -0.096933" rpy="0 0 0"/>
      <mass value="0.151"/>
      <inertia ixx="0.002344758" ixy="0" ixz="-0.000141275" iyy="0.002360755" iyz="0" izz="3.1158e-05"/>
    </inertial>
    <collision name="FL_calf_box">
      <origin xyz="0 0 -0.1" rpy="0 1.57079633 0"/>
      <geometry><box size="0.2 0.016 0.016"/></geometry>
    </collision>
  </link>
  <joint name="FL_foot_fixed" type="fixed">
    <parent link="FL_calf"/>
    <child link="FL_foot"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
  </joint>
  <link name="FL_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <collision name="FL_foot_sphere">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>

  <!-- RR leg: front_hind = -1, mirror (left +1, right -1) = -1 -->
  <joint name="RR_hip_joint" type="revolute">
    <parent link="trunk"/>
    <child link="RR_hip"/>
    <origin xyz="-0.1805 -0.047 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <dynamics damping="0" friction="0"/>
    <limit lower="-0.802851455917" upper="0.802851455917" effort="33.5" velocity="21"/>
  </joint>
  <link name="RR_hip">
    <inertial>
      <origin xyz="0.003875 -0.001622 4.2e-05" rpy="0 0 0"/>
      <mass value="0.595"/>
      <inertia ixx="0.000402747" ixy="-8.709e-06" ixz="2.97e-07" iyy="0.000691123" iyz="5.45e-07" izz="0.000487919"/>
    </inertial>
    <collision name="RR_hip_cyl">
      <origin xyz="0 0 0" rpy="1.57079633 0 0"/>
      <geometry><cylinder length="0.04" radius="0.046"/></geometry>
    </collision>
    <collision name="RR_thigh_shoulder_cyl">
      <origin xyz="0 -0.081 0" rpy="1.57079633 0 0"/>
      <geometry><cylinder length="0.032" radius="0.041"/></geometry>
    </collision>
  </link>
  <joint name="RR_thigh_joint" type="revolute">
    <parent link="RR_hip"/>
    <child link="RR_thigh"/>
    <origin xyz="0 -0.0838 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0" friction="0"/>
    <limit lower="-1.0471975512" upper="4.18879020479" effort="33.5" velocity="21"/>
  </joint>
  <link name="RR_thigh">
    <inertial>
      <origin xyz="-0.003574 0.019529 -0.030323" rpy="0 0 0"/>
      <mass value="0.888"/>
      <inertia ixx="0.005251806" ixy="2.168e-06" ixz="0.000346889" iyy="0.005000475" iyz="2.8174e-05" izz="0.0011102"/>
    </inertial>
    <collision name="RR_thigh_box">
      <origin xyz="0 0 -0.1" rpy="0 1.57079633 0"/>
      <geometry><box size="0.2 0.0245 0.034"/></geometry>
    </collision>
  </link>
  <joint name="RR_calf_joint" type="revolute">
    <parent link="RR_thigh"/>
    <child link="RR_calf"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0" friction="0"/>
    <limit lower="-2.69653369433" upper="-0.916297857297" effort="33.5" velocity="21"/>
  </joint>
  <link name="RR_calf">
    <inertial>
      <origin xyz="0.007105 -0.000239 -0.096933" rpy="0 0 0"/>
      <mass value="0.151"/>
      <inertia ixx="0.002344758" ixy="0" ixz="-0.000141275" iyy="0.002360755" iyz="0" izz="3.1158e-05"/>
    </inertial>
    <collision name="RR_calf_box">
      <origin xyz="0 0 -0.1" rpy="0 1.57079633 0"/>
      <geometry><box size="0.2 0.016 0.016"/></geometry>
    </collision>
  </link>
  <joint name="RR_foot_fixed" type="fixed">
    <parent link="RR_calf"/>
    <child link="RR_foot"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
  </joint>
  <link name="RR_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <collision name="RR_foot_sphere">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>

  <!-- RL leg: front_hind = -1, mirror (left +1, right -1) = +1 -->
  <joint name="RL_hip_joint" type="revolute">
    <parent link="trunk"/>
    <child link="RL_hip"/>
    <origin xyz="-0.1805 0.047 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <dynamics damping="0" friction="0"/>
    <limit lower="-0.802851455917" upper="0.802851455917" effort="33.5" velocity="21"/>
  </joint>
  <link name="RL_hip">
    <inertial>
      <origin xyz="0.003875 0.001622 4.2e-05" rpy="0 0 0"/>
      <mass value="0.595"/>
      <inertia ixx="0.000402747" ixy="8.709e-06" ixz="2.97e-07" iyy="0.000691123" iyz="-5.45e-07" izz="0.000487919"/>
    </inertial>
    <collision name="RL_hip_cyl">
      <origin xyz="0 0 0" rpy="1.57079633 0 0"/>
      <geometry><cylinder length="0.04" radius="0.046"/></geometry>
    </collision>
    <collision name="RL_thigh_shoulder_cyl">
      <origin xyz="0 0.081 0" rpy="1.57079633 0 0"/>
      <geometry><cylinder length="0.032" radius="0.041"/></geometry>
    </collision>
  </link>
  <joint name="RL_thigh_joint" type="revolute">
    <parent link="RL_hip"/>
    <child link="RL_thigh"/>
    <origin xyz="0 0.0838 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0" friction="0"/>
    <limit lower="-1.0471975512" upper="4.18879020479" effort="33.5" velocity="21"/>
  </joint>
  <link name="RL_thigh">
    <inertial>
      <origin xyz="-0.003574 -0.019529 -0.030323" rpy="0 0 0"/>
      <mass value="0.888"/>
      <inertia ixx="0.005251806" ixy="-2.168e-06" ixz="0.000346889" iyy="0.005000475" iyz="-2.8174e-05" izz="0.0011102"/>
    </inertial>
    <collision name="RL_thigh_box">
      <origin xyz="0 0 -0.1" rpy="0 1.57079633 0"/>
      <geometry><box size="0.2 0.0245 0.034"/></geometry>
    </collision>
  </link>
  <joint name="RL_calf_joint" type="revolute">
    <parent link="RL_thigh"/>
    <child link="RL_calf"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0" friction="0"/>
    <limit lower="-2.69653369433" upper="-0.916297857297" effort="33.5" velocity="21"/>
  </joint>
  <link name="RL_calf">
    <inertial>
      <origin xyz="0.007105 -0.000239 -0.096933" rpy="0 0 0"/>
      <mass value="0.151"/>
      <inertia ixx="0.002344758" ixy="0" ixz="-0.000141275" iyy="0.002360755" iyz="0" izz="3.1158e-05"/>
    </inertial>
    <collision name="RL_calf_box">
      <origin xyz="0 0 -0.1" rpy="0 1.57079633 0"/>
      <geometry><box size="0.2 0.016 0.016"/></geometry>
    </collision>
  </link>
  <joint name="RL_foot_fixed" type="fixed">
    <parent link="RL_calf"/>
    <child link="RL_foot"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
  </joint>
  <link name="RL_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <collision name="RL_foot_sphere">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
</robot>
