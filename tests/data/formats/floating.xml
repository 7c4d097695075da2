<!-- Test model written for robot-dyngen: a free joint on the chain (an error). -->
<mujoco model="floating">
  <worldbody>
    <body name="torso" pos="0 0 1">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <body name="leg" pos="0 0 -0.2">
        <joint name="hip" axis="0 1 0"/>
        <inertial pos="0 0 -0.1" mass="0.5" diaginertia="0.001 0.001 0.0005"/>
      </body>
    </body>
  </worldbody>
</mujoco>
