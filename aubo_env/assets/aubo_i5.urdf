<?xml version="1.0"?>
<robot name="aubo_i5">
  <material name="grey"><color rgba="0.75 0.75 0.78 1"/></material>
  <!-- collision envelope: fitted to AUBO's collision meshes (aubo_description 1.3.3) -->
  <link name="base_link">
    <inertial><mass value="1.0"/><origin xyz="0 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.002977" rpy="0 0 0"/><geometry><sphere radius="0.087444"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 -0.002977" rpy="0 0 0"/><geometry><sphere radius="0.087444"/></geometry></collision>
  </link>
  <link name="shoulder_link">
    <inertial><mass value="1.0"/><origin xyz="0 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="5.05e-05 0.000122 -0.002594" rpy="3.12104389679 -0.0105436239853 -0.948128527013"/><geometry><capsule radius="0.089933" length="0.0110969594"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="5.05e-05 0.000122 -0.002594" rpy="3.12104389679 -0.0105436239853 -0.948128527013"/><geometry><capsule radius="0.089933" length="0.0110969594"/></geometry></collision>
  </link>
  <link name="upper_arm_link">
    <inertial><mass value="1.0"/><origin xyz="0 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.204 0 -0.020108" rpy="1.57079632677 1.57078656208 1.57078656206"/><geometry><capsule radius="0.068444" length="0.409638"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.204 0 -0.020108" rpy="1.57079632677 1.57078656208 1.57078656206"/><geometry><capsule radius="0.068444" length="0.409638"/></geometry></collision>
    <visual><origin xyz="0.204 0 0.055636" rpy="0 1.57079632679 0"/><geometry><capsule radius="0.073403" length="0.409634"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.204 0 0.055636" rpy="0 1.57079632679 0"/><geometry><capsule radius="0.073403" length="0.409634"/></geometry></collision>
  </link>
  <link name="forearm_link">
    <inertial><mass value="1.0"/><origin xyz="0 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.1929635 0.000296 0.0842005" rpy="0.0169693883776 1.47578139282 0.0154291252789"/><geometry><capsule radius="0.069409" length="0.36773769"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.1929635 0.000296 0.0842005" rpy="0.0169693883776 1.47578139282 0.0154291252789"/><geometry><capsule radius="0.069409" length="0.36773769"/></geometry></collision>
  </link>
  <link name="wrist1_link">
    <inertial><mass value="1.0"/><origin xyz="0 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 8.65e-05 -0.0040965" rpy="-1.51820431893 0 0"/><geometry><capsule radius="0.057691" length="0.0352497377"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 8.65e-05 -0.0040965" rpy="-1.51820431893 0 0"/><geometry><capsule radius="0.057691" length="0.0352497377"/></geometry></collision>
  </link>
  <link name="wrist2_link">
    <inertial><mass value="1.0"/><origin xyz="0 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 -8.65e-05 -0.0040965" rpy="1.51820431893 0 0"/><geometry><capsule radius="0.057691" length="0.0352497377"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 -8.65e-05 -0.0040965" rpy="1.51820431893 0 0"/><geometry><capsule radius="0.057691" length="0.0352497377"/></geometry></collision>
  </link>
  <link name="wrist3_link">
    <inertial><mass value="1.0"/><origin xyz="0 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 -0.025" rpy="0 0 0"/><geometry><sphere radius="0.045291"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 -0.025" rpy="0 0 0"/><geometry><sphere radius="0.045291"/></geometry></collision>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.0985" rpy="0 0 3.14159265359"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05432619" upper="3.05432619" velocity="2.5964" effort="100"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0.1215 7.4397293e-18" rpy="-1.57079632679 -1.57079632679 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05432619" upper="3.05432619" velocity="2.5964" effort="100"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="0.408 0 0" rpy="3.14159265359 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05432619" upper="3.05432619" velocity="2.5964" effort="100"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="forearm_link"/><child link="wrist1_link"/>
    <origin xyz="0.376 0 0" rpy="3.14159265359 0 1.57079632679"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05432619" upper="3.05432619" velocity="3.1105" effort="100"/>
  </joint>
  <joint name="joint5" type="revolute">
    <parent link="wrist1_link"/><child link="wrist2_link"/>
    <origin xyz="0 0.1025 6.27631485e-18" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05432619" upper="3.05432619" velocity="3.1105" effort="100"/>
  </joint>
  <joint name="joint6" type="revolute">
    <parent link="wrist2_link"/><child link="wrist3_link"/>
    <origin xyz="0 -0.094 5.75583996e-18" rpy="1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05432619" upper="3.05432619" velocity="3.1105" effort="100"/>
  </joint>
</robot>
