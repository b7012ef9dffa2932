<!--
  3-DOF arm in the style of the SensAble Phantom Premium 1.5 (thesis 6.6.1):
  two rotations at the base (SR about the vertical axis, SFE about a
  horizontal axis) and one in the arm (EB, the elbow). Link lengths 0.21 m
  (the Premium 1.5 has a 38 x 27 x 19 cm workspace); light aluminium links.

  Masses (kg): turret 0.30, upper arm 0.10, forearm 0.08, end point 0.02.
  Joint limits (rad): SR [-1.0, 1.0], SFE [-0.6, 1.6], EB [0.3, 2.8].
  Reflected motor inertia (armature) 2e-3 kg m^2 and viscous friction 0.01
  N m s/rad per joint. Gravity is on and NOT compensated (eq. 6.7 with v(q)).

  Actuation (shared by all pijax arm models, see envs/physics.py): each joint
  has three `general` actuators, in the order [K_P for all joints, K_D for all
  joints, feed-forward for all joints]:
    *_kp: gaintype affine, gainprm "0 -1 0": force = -q    * ctrl, ctrl = K_P(t)
    *_kd: gaintype affine, gainprm "0 0 -1": force = -qdot * ctrl, ctrl = K_D(t)
    *_ff: fixed gain 1:                      force = ctrl,  ctrl = K_P q_d + K_D qdot_d
  so the sum is the PD law of eq. 6.8, u = K_P (q_d - q) + K_D (qdot_d - qdot),
  with every control known before the rollout.
-->
<mujoco model="phantom3">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="Euler" gravity="0 0 -9.81"/>
  <default>
    <joint damping="0.01" armature="0.002"/>
    <geom contype="0" conaffinity="0" rgba="0.7 0.7 0.75 1"/>
    <general ctrllimited="false"/>
  </default>
  <worldbody>
    <geom name="table" type="box" size="0.15 0.15 0.01" pos="0 0 -0.06" rgba="0.3 0.3 0.3 1"/>
    <body name="turret" pos="0 0 0">
      <joint name="SR" type="hinge" axis="0 0 1" range="-1.0 1.0"/>
      <geom type="cylinder" size="0.04 0.03" mass="0.30"/>
      <body name="upper_arm" pos="0 0 0.04">
        <joint name="SFE" type="hinge" axis="0 -1 0" range="-0.6 1.6"/>
        <geom type="capsule" fromto="0 0 0 0.21 0 0" size="0.01" mass="0.10"/>
        <body name="forearm" pos="0.21 0 0">
          <joint name="EB" type="hinge" axis="0 -1 0" range="0.3 2.8"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.21" size="0.008" mass="0.08"/>
          <geom type="sphere" pos="0 0 -0.21" size="0.012" mass="0.02" rgba="0.9 0.5 0.2 1"/>
          <site name="ee" pos="0 0 -0.21"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <general name="SR_kp" joint="SR" gaintype="affine" gainprm="0 -1 0"/>
    <general name="SFE_kp" joint="SFE" gaintype="affine" gainprm="0 -1 0"/>
    <general name="EB_kp" joint="EB" gaintype="affine" gainprm="0 -1 0"/>
    <general name="SR_kd" joint="SR" gaintype="affine" gainprm="0 0 -1"/>
    <general name="SFE_kd" joint="SFE" gaintype="affine" gainprm="0 0 -1"/>
    <general name="EB_kd" joint="EB" gaintype="affine" gainprm="0 0 -1"/>
    <general name="SR_ff" joint="SR" gainprm="1"/>
    <general name="SFE_ff" joint="SFE" gainprm="1"/>
    <general name="EB_ff" joint="EB" gainprm="1"/>
  </actuator>
  <sensor>
    <framepos name="ee_pos" objtype="site" objname="ee"/>
  </sensor>
</mujoco>
