<?xml version="1.0"?>
<!-- Test data written for robot-dyngen: a link macro, included through $(find xarm_pkg). -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="rod_link" params="name mass length">
    <link name="${name}">
      <inertial>
        <origin xyz="0 0 ${length / 2}" rpy="0 0 0"/>
        <mass value="${mass}"/>
        <inertia ixx="${mass * length**2 / 12}" ixy="0" ixz="0"
                 iyy="${mass * length**2 / 12}" iyz="0" izz="${mass * 0.001}"/>
      </inertial>
      <visual><geometry><mesh filename="package://xarm_pkg/meshes/${name}.stl"/></geometry></visual>
    </link>
  </xacro:macro>
</robot>
