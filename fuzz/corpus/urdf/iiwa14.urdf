<?xml version="1.0"?>
<!-- KUKA LBR iiwa 14 R820, written for kinedec from KUKA's published kinematics (LBR iiwa
     specification: link lengths 360 mm base to axis 2, 420 mm axis 2 to axis 4, 400 mm axis
     4 to axis 6, 126 mm axis 6 to the flange; axis ranges +-170, +-120, +-170, +-120, +-170,
     +-120, +-175 degrees; maximum speeds 85, 85, 100, 75, 130, 135, 135 degrees/s) in the
     frame layout of the iiwa_stack description: each link frame sits on its motor housing,
     so the published lengths are split between consecutive joints
     (0.1575 + 0.2025, 0.2045 + 0.2155, 0.1845 + 0.2155, 0.081 + 0.045 m). -->
<robot name="iiwa14">
  <link name="world"/>
  <joint name="world_iiwa_joint" type="fixed">
    <parent link="world"/>
    <child link="iiwa_link_0"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="iiwa_link_0">
    <inertial><origin xyz="0 0 0.07" rpy="0 0 0"/><mass value="2.7"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/></inertial>
    <visual><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_0.stl"/></geometry></visual>
  </link>
  <link name="iiwa_link_1">
    <inertial><origin xyz="0 0 0.07" rpy="0 0 0"/><mass value="2.7"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/></inertial>
    <visual><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_1.stl"/></geometry></visual>
  </link>
  <link name="iiwa_link_2">
    <inertial><origin xyz="0 0 0.07" rpy="0 0 0"/><mass value="2.7"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/></inertial>
    <visual><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_2.stl"/></geometry></visual>
  </link>
  <link name="iiwa_link_3">
    <inertial><origin xyz="0 0 0.07" rpy="0 0 0"/><mass value="2.7"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/></inertial>
    <visual><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_3.stl"/></geometry></visual>
  </link>
  <link name="iiwa_link_4">
    <inertial><origin xyz="0 0 0.07" rpy="0 0 0"/><mass value="2.7"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/></inertial>
    <visual><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_4.stl"/></geometry></visual>
  </link>
  <link name="iiwa_link_5">
    <inertial><origin xyz="0 0 0.07" rpy="0 0 0"/><mass value="2.7"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/></inertial>
    <visual><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_5.stl"/></geometry></visual>
  </link>
  <link name="iiwa_link_6">
    <inertial><origin xyz="0 0 0.07" rpy="0 0 0"/><mass value="2.7"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/></inertial>
    <visual><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_6.stl"/></geometry></visual>
  </link>
  <link name="iiwa_link_7">
    <inertial><origin xyz="0 0 0.07" rpy="0 0 0"/><mass value="2.7"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/></inertial>
    <visual><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_7.stl"/></geometry></visual>
  </link>
  <link name="iiwa_link_ee"/>
  <joint name="iiwa_joint_1" type="revolute">
    <parent link="iiwa_link_0"/>
    <child link="iiwa_link_1"/>
    <origin xyz="0 0 0.1575" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="320" velocity="1.4835298641951802"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="iiwa_joint_2" type="revolute">
    <parent link="iiwa_link_1"/>
    <child link="iiwa_link_2"/>
    <origin xyz="0 0 0.2025" rpy="1.5707963267948966 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="320" velocity="1.4835298641951802"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="iiwa_joint_3" type="revolute">
    <parent link="iiwa_link_2"/>
    <child link="iiwa_link_3"/>
    <origin xyz="0 0.2045 0" rpy="1.5707963267948966 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="176" velocity="1.7453292519943295"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="iiwa_joint_4" type="revolute">
    <parent link="iiwa_link_3"/>
    <child link="iiwa_link_4"/>
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="176" velocity="1.3089969389957472"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="iiwa_joint_5" type="revolute">
    <parent link="iiwa_link_4"/>
    <child link="iiwa_link_5"/>
    <origin xyz="0 0.1845 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="110" velocity="2.2689280275926285"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="iiwa_joint_6" type="revolute">
    <parent link="iiwa_link_5"/>
    <child link="iiwa_link_6"/>
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="40" velocity="2.356194490192345"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="iiwa_joint_7" type="revolute">
    <parent link="iiwa_link_6"/>
    <child link="iiwa_link_7"/>
    <origin xyz="0 0.081 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0543261909900763" upper="3.0543261909900763" effort="40" velocity="2.356194490192345"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="iiwa_joint_ee" type="fixed">
    <parent link="iiwa_link_7"/>
    <child link="iiwa_link_ee"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>
</robot>
