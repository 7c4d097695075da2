<?xml version="1.0"?>
<!-- Test robot: arbitrary joint axes, inertial rpy, fixed joints on the chain, a continuous and a
     prismatic joint, links hanging off the chain (through fixed and moving joints) and a link
     fixed to the base. (Sawyer covers a link and a joint that share a name.) Invented numbers. -->
<robot name="odd_chain">
  <link name="world"/>
  <link name="pedestal">
    <inertial><origin xyz="0 0 0.2"/><mass value="10"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="fix_pedestal" type="fixed"><parent link="world"/><child link="pedestal"/><origin xyz="0 0 0.1" rpy="0 0 0.3"/></joint>
  <link name="l1">
    <inertial><origin xyz="0.02 0.01 0.15" rpy="0.3 -0.2 0.5"/><mass value="2.5"/>
      <inertia ixx="0.03" iyy="0.025" izz="0.012" ixy="0.001" ixz="-0.002" iyz="0.0015"/></inertial>
  </link>
  <joint name="j1" type="revolute"><parent link="pedestal"/><child link="l1"/>
    <origin xyz="0.05 0 0.4" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="50" velocity="2"/>
    <dynamics damping="0.3" friction="0.05"/></joint>
  <link name="l1_cover">
    <inertial><origin xyz="0 0.05 0"/><mass value="0.3"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="cover_fix" type="fixed"><parent link="l1"/><child link="l1_cover"/><origin xyz="0 0 0.2" rpy="0.4 0 0"/></joint>
  <link name="l1b"/>
  <joint name="l1_offset" type="fixed"><parent link="l1"/><child link="l1b"/><origin xyz="0 0.03 0.25" rpy="1.5708 0 0.1"/></joint>
  <link name="elbow">
    <inertial><origin xyz="0.2 0 0.01" rpy="0 0.4 0"/><mass value="1.8"/>
      <inertia ixx="0.004" iyy="0.03" izz="0.031" ixy="0" ixz="0.0005" iyz="0"/></inertial>
  </link>
  <joint name="j2" type="continuous"><parent link="l1b"/><child link="elbow"/>
    <origin xyz="0 0 0.05" rpy="0 0.2 0"/><axis xyz="0.3 0.9 -0.2"/></joint>
  <link name="slider">
    <inertial><origin xyz="0 0 0.05"/><mass value="0.9"/><inertia ixx="0.002" iyy="0.002" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="slide" type="prismatic"><parent link="elbow"/><child link="slider"/>
    <origin xyz="0.3 0 0" rpy="0 0 0.2"/><axis xyz="1 0 0"/><limit lower="-0.1" upper="0.2" effort="100" velocity="0.5"/></joint>
  <link name="finger">
    <inertial><origin xyz="0.02 0 0"/><mass value="0.1"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="finger_joint" type="revolute"><parent link="slider"/><child link="finger"/>
    <origin xyz="0.05 0.02 0" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="wrist">
    <inertial><origin xyz="0 0.01 0.03" rpy="0.1 0.2 0.3"/><mass value="0.6"/>
      <inertia ixx="0.0008" iyy="0.0007" izz="0.0005" ixy="0.00001" ixz="0" iyz="0.00002"/></inertial>
  </link>
  <joint name="j4" type="revolute"><parent link="slider"/><child link="wrist"/>
    <origin xyz="0.1 0 0" rpy="0.3 0.1 -0.2"/><axis xyz="0 -1 0"/><limit lower="-2" upper="2" effort="10" velocity="3"/></joint>
  <link name="tool_tip"/>
  <joint name="tool_fix" type="fixed"><parent link="wrist"/><child link="tool_tip"/><origin xyz="0 0 0.08" rpy="0 0 0.7"/></joint>
</robot>
