<?xml version="1.0"?>
<!-- Kinova Gen3 7-DOF, written for kinedec from Kinova's published kinematics (Gen3 user
     guide, "Kinematics": actuator-to-actuator lengths 156.4, 128.4, 5.4, 210.4, 6.4, 210.4,
     6.4, 208.4, 6.4, 105.9, 105.9 and 61.5 mm to the interface module; ranges of the
     datasheet: joints 1, 3, 5, 7 infinite, joint 2 +-128.9, joint 4 +-147.8, joint 6
     +-120.3 degrees) in the frame layout of Kinova's ROS description: every actuator frame
     is turned by pi or +-pi/2 about x, so the axes alternate in direction along the arm. -->
<robot name="gen3">
  <link name="base_link">
    <inertial><origin xyz="-0.000648 -0.000166 0.084487" rpy="0 0 0"/><mass value="1.697"/>
      <inertia ixx="0.004622" ixy="9E-06" ixz="6E-05" iyy="0.004495" iyz="9E-06" izz="0.002079"/></inertial>
    <visual><geometry><mesh filename="package://kortex_description/arms/gen3/7dof/meshes/base_link.STL"/></geometry>
      <material name=""><color rgba="0.75294 0.75294 0.75294 1"/></material></visual>
  </link>
  <link name="shoulder_link"/>
  <link name="half_arm_1_link"/>
  <link name="half_arm_2_link"/>
  <link name="forearm_link"/>
  <link name="spherical_wrist_1_link"/>
  <link name="spherical_wrist_2_link"/>
  <link name="bracelet_link"/>
  <link name="end_effector_link"/>
  <joint name="joint_1" type="continuous">
    <origin xyz="0 0 0.1564" rpy="3.141592653589793 0 0"/>
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="39" velocity="1.3963"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <origin xyz="0 0.0054 -0.1284" rpy="1.5707963267948966 0 0"/>
    <parent link="shoulder_link"/>
    <child link="half_arm_1_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.2497294058206907" upper="2.2497294058206907" effort="39" velocity="1.3963"/>
  </joint>
  <joint name="joint_3" type="continuous">
    <origin xyz="0 -0.2104 -0.0064" rpy="-1.5707963267948966 0 0"/>
    <parent link="half_arm_1_link"/>
    <child link="half_arm_2_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="39" velocity="1.3963"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <origin xyz="0 0.0064 -0.2104" rpy="1.5707963267948966 0 0"/>
    <parent link="half_arm_2_link"/>
    <child link="forearm_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5795966344476193" upper="2.5795966344476193" effort="39" velocity="1.3963"/>
  </joint>
  <joint name="joint_5" type="continuous">
    <origin xyz="0 -0.2084 -0.0064" rpy="-1.5707963267948966 0 0"/>
    <parent link="forearm_link"/>
    <child link="spherical_wrist_1_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="9" velocity="1.2218"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <origin xyz="0 0 -0.1059" rpy="1.5707963267948966 0 0"/>
    <parent link="spherical_wrist_1_link"/>
    <child link="spherical_wrist_2_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0996310901491784" upper="2.0996310901491784" effort="9" velocity="1.2218"/>
  </joint>
  <joint name="joint_7" type="continuous">
    <origin xyz="0 -0.1059 0" rpy="-1.5707963267948966 0 0"/>
    <parent link="spherical_wrist_2_link"/>
    <child link="bracelet_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="9" velocity="1.2218"/>
  </joint>
  <joint name="end_effector" type="fixed">
    <origin xyz="0 0 -0.0615" rpy="3.141592653589793 0 0"/>
    <parent link="bracelet_link"/>
    <child link="end_effector_link"/>
    <axis xyz="0 0 0"/>
  </joint>
</robot>
