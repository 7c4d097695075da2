<!-- Test model written for robot-dyngen (no third-party data): a 7-dof arm with fullinertia
     (products of inertia), xyaxes/axisangle/euler body frames, a joint with ref, radians. -->
<mujoco model="arm7">
  <compiler angle="radian"/>
  <option gravity="0.3 -0.2 -9.7"/>
  <default><joint damping="0.2" armature="0.01"/></default>
  <worldbody>
    <body name="b1" pos="0 0 0.2">
      <joint name="j1" axis="0 0 1" range="-2.9 2.9"/>
      <inertial pos="0 0.01 0.1" mass="4" fullinertia="0.05 0.045 0.02 0.001 -0.002 0.003"/>
      <body name="b2" pos="0 0 0.2" euler="-1.5707963267948966 0 0">
        <joint name="j2" axis="0 0 1" ref="0.3"/>
        <inertial pos="0.0 -0.03 0.05" mass="3.5" fullinertia="0.04 0.03 0.02 -0.002 0.001 0.0015"/>
        <body name="b3" pos="0 -0.3 0" axisangle="1 0 0 1.5707963267948966">
          <joint name="j3" axis="0 0 1" pos="0 0 0.02"/>
          <inertial pos="0.03 0.02 -0.05" mass="3" fullinertia="0.03 0.028 0.012 0.001 0.0005 -0.001"/>
          <body name="b4" pos="0.08 0 0" xyaxes="1 0 0 0 0 -1">
            <joint name="j4" axis="0 0 -1"/>
            <inertial pos="-0.03 0.04 0.02" mass="2.5" fullinertia="0.02 0.018 0.01 0.0008 -0.0004 0.0002"/>
            <body name="b5" pos="-0.08 0.35 0" euler="1.5707963267948966 0 0">
              <joint name="j5" axis="0 0 1"/>
              <inertial pos="0 0.02 -0.1" mass="2" fullinertia="0.03 0.025 0.006 -0.001 0.0003 0.0006"/>
              <body name="b6" pos="0 0 0" quat="0.7071067811865476 -0.7071067811865476 0 0">
                <joint name="j6" axis="0 0 1" range="-0.1 3.7"/>
                <inertial pos="0.05 -0.01 0.005" mass="1.5" fullinertia="0.005 0.007 0.008 0.0002 -0.0001 0.0001"/>
                <body name="b7" pos="0.088 0 0" euler="1.5707963267948966 0.2 0.1">
                  <joint name="j7" axis="0.2 0.1 1"/>
                  <inertial pos="0 0 0.08" mass="0.7" fullinertia="0.002 0.002 0.001 0.0001 0 0"/>
                  <body name="flange" pos="0 0 0.107"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
