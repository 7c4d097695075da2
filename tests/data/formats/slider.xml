<!-- Test model written for robot-dyngen (no third-party data): a slide joint (with ref), a hinge,
     a body with two joints (slide then hinge), gravity along -y. -->
<mujoco model="slider">
  <compiler angle="radian"/>
  <option gravity="0 -9.81 0"/>
  <worldbody>
    <body name="carriage" pos="0 0 0.5" euler="0 0.3 0">
      <joint name="rail" type="slide" axis="1 0 0" range="-0.5 0.5" ref="0.1" damping="2" armature="0.2"/>
      <inertial pos="0 0 0.02" mass="5" diaginertia="0.1 0.08 0.05"/>
      <body name="arm" pos="0.1 0 0.1">
        <joint name="lift" type="slide" axis="0 0.6 0.8"/>
        <joint name="swing" type="hinge" axis="0 1 0" pos="0 0 0.05"/>
        <inertial pos="0.2 0 0" mass="1.2" diaginertia="0.001 0.02 0.02" quat="0.96 0 0 0.28"/>
        <body name="tool" pos="0.4 0 0" euler="0 0 0.5">
          <joint name="wrist" type="hinge" axis="0 0 1" pos="-0.01 0.02 0"/>
          <inertial pos="0.03 0 0" mass="0.4" diaginertia="0.0004 0.0005 0.0006"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
