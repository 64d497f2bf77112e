<?xml version="1.0"?>
<!-- A gantry: three prismatic axes (one negative), a continuous spindle and a tilting head
     with a slanted axis; no fixed joint before the first moving one, and the tip is the
     only leaf (the default chain is the whole robot). -->
<robot name="gantry">
  <link name="frame"/>
  <link name="bridge"/>
  <link name="carriage"/>
  <link name="ram"/>
  <link name="spindle"/>
  <link name="head"/>
  <link name="nozzle"/>
  <joint name="x_axis" type="prismatic">
    <parent link="frame"/>
    <child link="bridge"/>
    <origin xyz="0 0 1.5"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="3" effort="1000" velocity="1"/>
  </joint>
  <joint name="y_axis" type="prismatic">
    <parent link="bridge"/>
    <child link="carriage"/>
    <origin xyz="0 0.1 0.2" rpy="0 0 0.02"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1000" velocity="1"/>
  </joint>
  <joint name="z_axis" type="prismatic">
    <parent link="carriage"/>
    <child link="ram"/>
    <origin xyz="0.05 0 -0.1"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="1.2" effort="1000" velocity="1"/>
  </joint>
  <joint name="spindle_joint" type="continuous">
    <parent link="ram"/>
    <child link="spindle"/>
    <origin xyz="0 0 -0.3" rpy="3.141592653589793 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="tilt_joint" type="revolute">
    <parent link="spindle"/>
    <child link="head"/>
    <origin xyz="0.02 0 0.15" rpy="0.2 0 0"/>
    <axis xyz="0.70710678 0.70710678 0"/>
    <limit lower="-1.2" upper="1.2" effort="50" velocity="2"/>
  </joint>
  <joint name="nozzle_joint" type="fixed">
    <parent link="head"/>
    <child link="nozzle"/>
    <origin xyz="0 0 0.08" rpy="0 -0.3 0"/>
  </joint>
</robot>
