<?xml version="1.0"?>
<!-- Test data written for robot-dyngen: a joint macro, included through package://xarm_pkg. -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="hinge" params="name parent child z axis:='0 1 0' roll:=0">
    <joint name="${name}" type="revolute">
      <parent link="${parent}"/>
      <child link="${child}"/>
      <origin xyz="0 0 ${z}" rpy="${roll} 0 0"/>
      <axis xyz="${axis}"/>
      <limit lower="${-pi/2}" upper="${pi/2}" effort="${effort}" velocity="2.0"/>
      <dynamics damping="0.1" friction="0.05"/>
    </joint>
  </xacro:macro>
</robot>
