<mujoco model="cart_double_pendulum">
  <!-- Cart on a rail carrying a double pendulum; qpos = [cart x, angle of the
       first link from upright, angle of the second link relative to the
       first]: qpos = 0 is both links upright. Force on the cart is the
       control. Fourth-order Runge-Kutta, as many published models (MuJoCo's
       finite differences refuse RK4, so derivatives=auto picks mjx_autodiff). -->
  <option timestep="0.02" integrator="RK4" gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0"/>
    <joint damping="0.01"/>
  </default>
  <worldbody>
    <body name="cart" pos="0 0 1">
      <joint name="slider" type="slide" axis="1 0 0" damping="0.1"/>
      <geom name="cart" type="box" size="0.2 0.1 0.05" mass="1"/>
      <body name="link1">
        <joint name="hinge1" type="hinge" axis="0 1 0"/>
        <geom name="link1" type="capsule" fromto="0 0 0 0 0 0.5" size="0.02"
              mass="0.3"/>
        <body name="link2" pos="0 0 0.5">
          <joint name="hinge2" type="hinge" axis="0 1 0"/>
          <geom name="link2" type="capsule" fromto="0 0 0 0 0 0.5" size="0.02"
                mass="0.3"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="force" joint="slider" gear="1" ctrllimited="true" ctrlrange="-30 30"/>
  </actuator>
</mujoco>
