<?xml version="1.0"?>
<!-- The Stanford arm (Scheinman, 1969), written for kinedec from its published standard DH
     table (as in Corke's Robotics Toolbox: d1 = 0.412, d2 = 0.154 m, a prismatic boom with
     theta3 = -90 degrees and a stroke of 12 to 50 in, a3 = 0.0203 m, a spherical wrist;
     alpha = [-pi/2, pi/2, 0, -pi/2, pi/2, 0]). The boom's fixed twist is a fixed joint
     inside the chain (boom_mount); a two-finger gripper branches off the wrist. -->
<robot name="stanford">
  <link name="base"/>
  <link name="trunk"/>
  <link name="shoulder"/>
  <link name="boom_housing"/>
  <link name="boom"/>
  <link name="wrist_1"/>
  <link name="wrist_2"/>
  <link name="wrist_3"/>
  <link name="flange"/>
  <link name="finger_left"/>
  <link name="finger_right"/>
  <joint name="waist" type="revolute">
    <parent link="base"/>
    <child link="trunk"/>
    <origin xyz="0 0 0.412"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="1"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="trunk"/>
    <child link="shoulder"/>
    <origin xyz="0 0.154 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="1"/>
  </joint>
  <joint name="boom_mount" type="fixed">
    <parent link="shoulder"/>
    <child link="boom_housing"/>
    <origin rpy="1.5707963267948966 0 0"/>
  </joint>
  <joint name="boom_slide" type="prismatic">
    <parent link="boom_housing"/>
    <child link="boom"/>
    <origin xyz="0 0 0" rpy="0 0 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.30479999999999996" upper="1.27" effort="500" velocity="0.5"/>
  </joint>
  <joint name="wrist_roll" type="revolute">
    <parent link="boom"/>
    <child link="wrist_1"/>
    <origin xyz="0.0203 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="20" velocity="2"/>
  </joint>
  <joint name="wrist_pitch" type="revolute">
    <parent link="wrist_1"/>
    <child link="wrist_2"/>
    <origin rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="20" velocity="2"/>
  </joint>
  <joint name="wrist_yaw" type="revolute">
    <parent link="wrist_2"/>
    <child link="wrist_3"/>
    <origin rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="20" velocity="2"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3"/>
    <child link="flange"/>
  </joint>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="wrist_3"/>
    <child link="finger_left"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.03" effort="10" velocity="0.1"/>
  </joint>
  <joint name="finger_right_joint" type="prismatic">
    <parent link="wrist_3"/>
    <child link="finger_right"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.03" effort="10" velocity="0.1"/>
    <mimic joint="finger_left_joint"/>
  </joint>
</robot>
