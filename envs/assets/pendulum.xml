<mujoco model="pendulum">
  <!-- Torque-limited pendulum; qpos = 0 hangs down, qpos = pi is upright.
       Point-like mass m = 1 at l = 0.5 (explicit inertial), so
       I = m l^2 + 1e-4 and qacc = (u - m g l sin q) / I exactly. -->
  <option timestep="0.02" integrator="Euler" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="pole" pos="0 0 1">
      <joint name="hinge" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 -0.5" mass="1" diaginertia="1e-4 1e-4 1e-4"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.02" mass="0"
            contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="torque" joint="hinge" gear="1" ctrllimited="true" ctrlrange="-2 2"/>
  </actuator>
</mujoco>
