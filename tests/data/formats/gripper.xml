<!-- Test model written for robot-dyngen (no third-party data): a 3-dof arm whose last link carries
     a welded hand with two finger bodies on slide joints and a camera body (merged into the last
     chain link at qpos0), a body welded to the world (dropped) and a ball-jointed bob. -->
<mujoco model="gripper">
  <compiler angle="radian"/>
  <worldbody>
    <body name="pedestal" pos="0 0 0.1">
      <inertial pos="0 0 0" mass="10" diaginertia="1 1 1"/>
      <body name="l1" pos="0 0 0.2">
        <joint name="a1" axis="0 0 1"/>
        <inertial pos="0 0 0.1" mass="2" diaginertia="0.02 0.02 0.01"/>
        <body name="l2" pos="0 0 0.15" euler="1.5707963267948966 0 0">
          <joint name="a2" axis="0 0 1"/>
          <inertial pos="0.15 0 0" mass="1.5" diaginertia="0.002 0.01 0.01"/>
          <body name="l3" pos="0.3 0 0">
            <joint name="a3" axis="0 0 1"/>
            <inertial pos="0.1 0 0" mass="1" diaginertia="0.001 0.004 0.004"/>
            <body name="hand" pos="0.2 0 0" euler="0 1.5707963267948966 0">
              <inertial pos="0 0 0.03" mass="0.6" diaginertia="0.001 0.0008 0.0006"/>
              <body name="finger_left" pos="0 0.02 0.06">
                <joint name="f_left" type="slide" axis="0 1 0" ref="0.01"/>
                <inertial pos="0 0 0.02" mass="0.1" diaginertia="1e-5 1e-5 5e-6"/>
              </body>
              <body name="finger_right" pos="0 -0.02 0.06" euler="0 0 3.141592653589793">
                <joint name="f_right" type="slide" axis="0 1 0"/>
                <inertial pos="0 0 0.02" mass="0.1" diaginertia="1e-5 1e-5 5e-6"/>
              </body>
              <body name="bob" pos="0.03 0 0">
                <joint name="bob_ball" type="ball"/>
                <inertial pos="0 0 -0.05" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
