<!--
  7-DOF left arm in the style of the CBi humanoid's (thesis 6.7.1), base and
  torso fixed, in front of a hinged door (a push-bar door) that has static
  friction (frictionloss) and viscous damping.

  Arm joints (rad): SFE shoulder flexion [-1.0, 2.5], SAA shoulder abduction
  [-0.3, 1.5], HR humeral rotation [-1.5, 1.5], EB elbow [0.0, 2.4], WR wrist
  rotation [-1.5, 1.5], WFE wrist flexion [-1.0, 1.0], WAA wrist abduction
  [-0.5, 0.5]. Zero pose: arm hanging down; the task starts with the upper arm
  parallel to the body and the forearm pointing forward (EB = pi/2).
  Segments: upper arm 0.28 m, forearm 0.26 m, hand 0.10 m (human size, as CBi).
  Masses (kg): upper arm 2.0, forearm 1.2, wrist links 0.2 + 0.2, hand 0.5.
  Reflected actuator inertia (armature) 0.05 / 0.05 / 0.03 / 0.03 / 5e-3 x 3
  kg m^2, viscous friction 0.2 N m s/rad. Gravity on, compensated on the arm
  (gravcomp="1", as SL's controllers for CBi do); not on the door.

  Door: vertical hinge 0.45 m in front of the shoulder, 0.30 m to its right;
  panel 0.60 m wide, 5 kg; hinge static friction 20 N m (frictionloss; at a tenth of the default gains the
  arm barely moves it, psi_N ~ 0.05) and
  damping 2 N m s/rad; opening range [0, 1.0] rad (psi_max = 0.3 of the task
  is where the hand's reach ends). The hand sphere is the only geom that
  collides, and only with the three horizontal push bars (frictionless
  contacts, condim 1).

  Actuators: [K_P x 7, K_D x 7, feed-forward x 7], see phantom3.xml.
-->
<mujoco model="door7">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="Euler" gravity="0 0 -9.81"/>
  <default>
    <joint type="hinge" damping="0.2"/>
    <geom contype="0" conaffinity="0" type="capsule" size="0.04" rgba="0.8 0.8 0.85 1"/>
    <general ctrllimited="false"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="1.5 1.5 0.01" pos="0 0 0" rgba="0.5 0.5 0.5 1"/>
    <geom name="torso" type="box" size="0.1 0.15 0.3" pos="0 -0.2 1.05" rgba="0.3 0.3 0.35 1"/>
    <body name="upper_arm" pos="0 0 1.2" gravcomp="1">
      <joint name="SFE" axis="0 -1 0" range="-1.0 2.5" armature="0.05"/>
      <joint name="SAA" axis="1 0 0" range="-0.3 1.5" armature="0.05"/>
      <joint name="HR" axis="0 0 1" range="-1.5 1.5" armature="0.03"/>
      <geom fromto="0 0 0 0 0 -0.28" mass="2.0"/>
      <body name="forearm" pos="0 0 -0.28" gravcomp="1">
        <joint name="EB" axis="0 -1 0" range="0.0 2.4" armature="0.03"/>
        <geom fromto="0 0 0 0 0 -0.26" size="0.035" mass="1.2"/>
        <body name="wrist1" pos="0 0 -0.26" gravcomp="1">
          <joint name="WR" axis="0 0 1" range="-1.5 1.5" armature="0.005"/>
          <geom type="sphere" size="0.03" mass="0.2"/>
          <body name="wrist2" pos="0 0 0" gravcomp="1">
            <joint name="WFE" axis="0 -1 0" range="-1.0 1.0" armature="0.005"/>
            <geom type="sphere" size="0.025" mass="0.2"/>
            <body name="hand" pos="0 0 0" gravcomp="1">
              <joint name="WAA" axis="1 0 0" range="-0.5 0.5" armature="0.005"/>
              <geom fromto="0 0 0 0 0 -0.065" size="0.025" mass="0.2"/>
              <geom name="palm" type="sphere" pos="0 0 -0.1" size="0.035" mass="0.3"
                    contype="1" conaffinity="0" condim="1" rgba="0.9 0.5 0.2 1"/>
              <site name="ee" pos="0 0 -0.1"/>
            </body>
          </body>
        </body>
      </body>
    </body>
    <body name="door" pos="0.45 -0.30 0.9">
      <joint name="door_hinge" axis="0 0 -1" range="0 1.0" frictionloss="20" damping="2"/>
      <geom name="panel" type="box" size="0.01 0.30 0.40" pos="0.03 0.30 0" mass="5.0"
            rgba="0.55 0.35 0.2 1"/>
      <geom name="bar_low" fromto="0 0 -0.06 0 0.6 -0.06" size="0.02" mass="0.1"
            contype="0" conaffinity="1" condim="1" rgba="0.7 0.7 0.7 1"/>
      <geom name="bar_mid" fromto="0 0 0.02 0 0.6 0.02" size="0.02" mass="0.1"
            contype="0" conaffinity="1" condim="1" rgba="0.7 0.7 0.7 1"/>
      <geom name="bar_high" fromto="0 0 0.10 0 0.6 0.10" size="0.02" mass="0.1"
            contype="0" conaffinity="1" condim="1" rgba="0.7 0.7 0.7 1"/>
      <site name="door_edge" pos="0 0.6 0"/>
    </body>
  </worldbody>
  <actuator>
    <general name="SFE_kp" joint="SFE" gaintype="affine" gainprm="0 -1 0"/>
    <general name="SAA_kp" joint="SAA" gaintype="affine" gainprm="0 -1 0"/>
    <general name="HR_kp" joint="HR" gaintype="affine" gainprm="0 -1 0"/>
    <general name="EB_kp" joint="EB" gaintype="affine" gainprm="0 -1 0"/>
    <general name="WR_kp" joint="WR" gaintype="affine" gainprm="0 -1 0"/>
    <general name="WFE_kp" joint="WFE" gaintype="affine" gainprm="0 -1 0"/>
    <general name="WAA_kp" joint="WAA" gaintype="affine" gainprm="0 -1 0"/>
    <general name="SFE_kd" joint="SFE" gaintype="affine" gainprm="0 0 -1"/>
    <general name="SAA_kd" joint="SAA" gaintype="affine" gainprm="0 0 -1"/>
    <general name="HR_kd" joint="HR" gaintype="affine" gainprm="0 0 -1"/>
    <general name="EB_kd" joint="EB" gaintype="affine" gainprm="0 0 -1"/>
    <general name="WR_kd" joint="WR" gaintype="affine" gainprm="0 0 -1"/>
    <general name="WFE_kd" joint="WFE" gaintype="affine" gainprm="0 0 -1"/>
    <general name="WAA_kd" joint="WAA" gaintype="affine" gainprm="0 0 -1"/>
    <general name="SFE_ff" joint="SFE" gainprm="1"/>
    <general name="SAA_ff" joint="SAA" gainprm="1"/>
    <general name="HR_ff" joint="HR" gainprm="1"/>
    <general name="EB_ff" joint="EB" gainprm="1"/>
    <general name="WR_ff" joint="WR" gainprm="1"/>
    <general name="WFE_ff" joint="WFE" gainprm="1"/>
    <general name="WAA_ff" joint="WAA" gainprm="1"/>
  </actuator>
  <sensor>
    <framepos name="ee_pos" objtype="site" objname="ee"/>
  </sensor>
</mujoco>
