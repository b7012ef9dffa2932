<!-- A planar 2-link arm in the vertical x-z plane (the default model of
     task=mjcf / task=mjcf_dmp): hanging down at qpos = 0, two hinges about y,
     torque motors |u| <= 5 N m, semi-implicit Euler at dt = 0.01 s.
     Site "tip" at the end of the second link. -->
<mujoco model="arm2">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="0.01" gravity="0 0 -9.81" integrator="Euler"/>
  <default>
    <joint type="hinge" axis="0 1 0" damping="0.1" armature="0.01"/>
    <geom type="capsule" size="0.02" contype="0" conaffinity="0" density="1000"/>
    <motor ctrlrange="-5 5" ctrllimited="true" gear="1"/>
  </default>
  <worldbody>
    <body name="upper" pos="0 0 0">
      <joint name="shoulder"/>
      <geom fromto="0 0 0 0 0 -0.25"/>
      <body name="fore" pos="0 0 -0.25">
        <joint name="elbow"/>
        <geom fromto="0 0 0 0 0 -0.25"/>
        <site name="tip" pos="0 0 -0.25" size="0.01"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="shoulder" joint="shoulder"/>
    <motor name="elbow" joint="elbow"/>
  </actuator>
</mujoco>
