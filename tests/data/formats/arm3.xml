<!-- Test model written for robot-dyngen (no third-party data): a 3-link arm with diaginertia
     and quat on every inertial, joint anchors away from the body origin, tilted axes, armature,
     damping, frictionloss, ranges in degrees and a motor with a force range. -->
<mujoco model="arm3">
  <compiler angle="degree"/>
  <option gravity="0 0 -9.81"/>
  <worldbody>
    <body name="link1" pos="0.1 0 0.3" euler="0 0 30">
      <joint name="shoulder_yaw" type="hinge" axis="0 0 1" pos="0 0 -0.05" range="-170 170"
             armature="0.1" damping="0.5" frictionloss="0.2"/>
      <inertial pos="0.01 0.02 0.1" mass="3.0" diaginertia="0.05 0.04 0.02" quat="0.9 0.1 0.3 0.2"/>
      <body name="link2" pos="0 0.05 0.25" euler="90 0 0">
        <joint name="shoulder_pitch" type="hinge" axis="0 0.6 0.8" pos="0.02 0 0"
               armature="0.05" damping="0.3"/>
        <inertial pos="0.15 0 0.01" mass="2.0" diaginertia="0.02 0.015 0.01" quat="0.7 0 0.7 0.1"/>
        <body name="link3" pos="0.3 0 0" euler="0 -45 0">
          <joint name="elbow" type="hinge" axis="1 1 0" range="-120 120"/>
          <inertial pos="0.1 0.01 0" mass="1.0" diaginertia="0.006 0.005 0.003" quat="0.5 0.5 -0.5 0.5"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="shoulder_yaw" gear="2" forcerange="-40 40"/>
    <motor joint="elbow" gear="3" ctrlrange="-2 2" ctrllimited="true"/>
  </actuator>
</mujoco>
