<?xml version="1.0"?>
<!-- A deliberately awkward robot for the FK cross-check: a mobile base (floating joint) at
     the root, the arm's base link two fixed joints below it, slanted and negative axes that
     are not unit length, rpy origins with all three angles (and pitch = pi/2), fixed joints
     inside the chain, a continuous and a prismatic joint, a joint without <axis> and
     without <origin>, and branches (a side arm, a camera, mimic fingers) off the chain. -->
<robot name="hostile">
  <link name="odom"/>
  <link name="base_footprint"/>
  <link name="arm_mount"/>
  <link name="arm_base"/>
  <link name="link_a"/>
  <link name="spacer_a"/>
  <link name="spacer_b"/>
  <link name="link_b"/>
  <link name="link_c"/>
  <link name="link_d"/>
  <link name="link_e"/>
  <link name="tool"/>
  <link name="camera_link"/>
  <link name="side_link"/>
  <link name="finger_1"/>
  <link name="finger_2"/>
  <joint name="mobile_base_joint" type="floating">
    <parent link="odom"/>
    <child link="base_footprint"/>
  </joint>
  <joint name="mount_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="arm_mount"/>
    <origin xyz="0.2 -0.1 0.35" rpy="0 0 0.5"/>
  </joint>
  <joint name="arm_base_joint" type="fixed">
    <parent link="arm_mount"/>
    <child link="arm_base"/>
    <origin xyz="0 0 0.05" rpy="0.1 -0.2 0.3"/>
  </joint>
  <joint name="joint_a" type="revolute">
    <parent link="arm_base"/>
    <child link="link_a"/>
    <origin xyz="0.1 -0.05 0.2" rpy="0.3 -0.7 1.9"/>
    <axis xyz="0.3 -0.5 0.8"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="1"/>
  </joint>
  <joint name="spacer_1" type="fixed">
    <parent link="link_a"/>
    <child link="spacer_a"/>
    <origin xyz="0 0.02 0.15" rpy="-1.2 0.4 2.5"/>
  </joint>
  <joint name="spacer_2" type="fixed">
    <parent link="spacer_a"/>
    <child link="spacer_b"/>
    <origin xyz="0.05 0 0"/>
  </joint>
  <joint name="joint_b" type="continuous">
    <parent link="spacer_b"/>
    <child link="link_b"/>
    <origin xyz="0 0 0.1" rpy="3.0 0.2 -0.4"/>
    <axis xyz="-1 0 0"/>
  </joint>
  <joint name="joint_c" type="prismatic">
    <parent link="link_b"/>
    <child link="link_c"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 -0.6 0.8"/>
    <limit lower="0" upper="0.4" effort="100" velocity="0.2"/>
  </joint>
  <joint name="joint_d" type="revolute">
    <parent link="link_c"/>
    <child link="link_d"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/>
  </joint>
  <joint name="joint_e" type="revolute">
    <parent link="link_d"/>
    <child link="link_e"/>
    <origin xyz="0 0 0.12" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 0 -2"/>
    <limit lower="-3" upper="1" effort="10" velocity="1"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link_e"/>
    <child link="tool"/>
    <origin xyz="0.01 0.02 0.09" rpy="0.1 0.2 0.3"/>
  </joint>
  <joint name="camera_joint" type="fixed">
    <parent link="link_b"/>
    <child link="camera_link"/>
    <origin xyz="0 0.05 0" rpy="0 0.5 0"/>
  </joint>
  <joint name="side_arm_joint" type="revolute">
    <parent link="arm_base"/>
    <child link="side_link"/>
    <origin xyz="0 0.3 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="finger_1_joint" type="prismatic">
    <parent link="link_e"/>
    <child link="finger_1"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.02" effort="1" velocity="1"/>
  </joint>
  <joint name="finger_2_joint" type="prismatic">
    <parent link="link_e"/>
    <child link="finger_2"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.02" effort="1" velocity="1"/>
    <mimic joint="finger_1_joint" multiplier="1" offset="0"/>
  </joint>
</robot>
