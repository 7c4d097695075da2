<?xml version="1.0"?>
<!-- Test data written for robot-dyngen: a 3-joint arm in xacro (macros, properties, an arg,
     includes through $(find) and package://). Its expansion with the default arg is xarm.urdf. -->
<robot name="xarm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="tool_length" default="0.1"/>
  <xacro:property name="effort" value="50"/>
  <xacro:property name="l" value="0.3"/>
  <xacro:include filename="$(find xarm_pkg)/urdf/link_macro.xacro"/>
  <xacro:include filename="package://xarm_pkg/urdf/joint_macro.xacro"/>
  <link name="base_link"/>
  <xacro:rod_link name="link1" mass="2.0" length="${l}"/>
  <xacro:rod_link name="link2" mass="1.5" length="${l}"/>
  <xacro:rod_link name="link3" mass="${0.5 + 0.5}" length="${l * 2 / 3}"/>
  <xacro:hinge name="joint1" parent="base_link" child="link1" z="0.1" axis="0 0 1"/>
  <xacro:hinge name="joint2" parent="link1" child="link2" z="${l}"/>
  <xacro:hinge name="joint3" parent="link2" child="link3" z="${l}" roll="${pi/4}"/>
  <link name="tool"/>
  <joint name="tool_joint" type="fixed">
    <parent link="link3"/>
    <child link="tool"/>
    <origin xyz="0 0 $(arg tool_length)" rpy="0 0 0"/>
  </joint>
</robot>
