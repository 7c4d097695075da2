<?xml version="1.0"?>
<!-- Test data written for robot-dyngen: xarm.urdf.xacro expanded by hand (default tool_length). -->
<robot name="xarm">
  <link name="base_link"/>
  <link name="link1">
    <inertial><origin xyz="0 0 0.15" rpy="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.015" ixy="0" ixz="0" iyy="0.015" iyz="0" izz="0.002"/></inertial>
  </link>
  <link name="link2">
    <inertial><origin xyz="0 0 0.15" rpy="0 0 0"/><mass value="1.5"/>
      <inertia ixx="0.01125" ixy="0" ixz="0" iyy="0.01125" iyz="0" izz="0.0015"/></inertial>
  </link>
  <link name="link3">
    <inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.0033333333333333335" ixy="0" ixz="0" iyy="0.0033333333333333335" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="50" velocity="2.0"/>
    <dynamics damping="0.1" friction="0.05"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="50" velocity="2.0"/>
    <dynamics damping="0.1" friction="0.05"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 0 0.3" rpy="0.7853981633974483 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="50" velocity="2.0"/>
    <dynamics damping="0.1" friction="0.05"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_joint" type="fixed">
    <parent link="link3"/><child link="tool"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
</robot>
