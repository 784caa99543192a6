<?xml version="1.0"?>
<robot name="aubo_i5">
  <material name="grey"><color rgba="0.75 0.75 0.78 1"/></material>
  <material name="blue"><color rgba="0.15 0.35 0.75 1"/></material>
  <link name="base_link">
    <inertial><mass value="1.0"/><origin xyz="0 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry><material name="blue"/></visual>
    <visual><origin xyz="0 0 0.04925" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.0985"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.04925" rpy="0 0 0"/><geometry><capsule radius="0.05" length="0.0985"/></geometry></collision>
  </link>
  <link name="shoulder_link">
    <inertial><mass value="1.0"/><origin xyz="0 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry><material name="blue"/></visual>
    <visual><origin xyz="0 0.06075 0" rpy="-1.57079632679 0 0"/><geometry><cylinder radius="0.06" length="0.1215"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0.06075 0" rpy="-1.57079632679 0 0"/><geometry><capsule radius="0.05" length="0.1215"/></geometry></collision>
  </link>
  <link name="upper_arm_link">
    <inertial><mass value="1.0"/><origin xyz="0 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry><material name="blue"/></visual>
    <visual><origin xyz="0.204 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.0435" length="0.408"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.204 0 0" rpy="0 1.57079632679 0"/><geometry><capsule radius="0.05" length="0.408"/></geometry></collision>
  </link>
  <link name="forearm_link">
    <inertial><mass value="1.0"/><origin xyz="0 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry><material name="blue"/></visual>
    <visual><origin xyz="0.188 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.0375" length="0.376"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.188 0 0" rpy="0 1.57079632679 0"/><geometry><capsule radius="0.05" length="0.376"/></geometry></collision>
  </link>
  <link name="wrist1_link">
    <inertial><mass value="1.0"/><origin xyz="0 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry><material name="blue"/></visual>
    <visual><origin xyz="0 0.05125 0" rpy="-1.57079632679 0 0"/><geometry><cylinder radius="0.045" length="0.1025"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0.05125 0" rpy="-1.57079632679 0 0"/><geometry><capsule radius="0.05" length="0.1025"/></geometry></collision>
  </link>
  <link name="wrist2_link">
    <inertial><mass value="1.0"/><origin xyz="0 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry><material name="blue"/></visual>
    <visual><origin xyz="0 -0.047 0" rpy="1.57079632679 0 0"/><geometry><cylinder radius="0.045" length="0.094"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 -0.047 0" rpy="1.57079632679 0 0"/><geometry><capsule radius="0.05" length="0.094"/></geometry></collision>
  </link>
  <link name="wrist3_link">
    <inertial><mass value="1.0"/><origin xyz="0 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry><material name="blue"/></visual>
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
