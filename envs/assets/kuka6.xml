<!--
  6-DOF anthropomorphic arm in the style of the KUKA Light-Weight Robot
  (LWR 4; thesis 6.6.2 uses six of its joints). Joints A1..A6 alternate
  vertical-axis rotations and pitch axes: A1 (base, z), A2 (shoulder, y),
  A3 (upper-arm roll, z), A4 (elbow, y), A5 (forearm roll, z), A6 (wrist, y).
  Segment lengths as the LWR 4: base to shoulder 0.31 m, shoulder to elbow
  0.40 m, elbow to wrist 0.39 m, wrist to tool point 0.13 m (flange 0.078 m
  plus a short tool). The arm stands on a 0.4 m pedestal.

  Masses (kg): 2.7, 2.7, 2.5, 2.5, 1.7, 0.8 (LWR 4: about 16 kg in all).
  Joint limits (rad, as the LWR 4): A1, A3, A5 +-2.97 (170 deg); A2, A4, A6
  +-2.09 (120 deg). Reflected motor inertia (armature) 0.3 / 0.3 / 0.2 / 0.2
  / 0.05 / 0.05 kg m^2 (harmonic drives, ratio ~160), viscous friction
  0.5 N m s/rad.

  Gravity is on and compensated (gravcomp="1" on every link), as the LWR's
  own joint-impedance controller does (tau = K (q_d - q) - D qdot + g(q)); with
  pure PD and the thesis's gains of 60 N m/rad the shoulder would sag by
  ~0.5 rad under 16 kg.

  Actuators: [K_P x 6, K_D x 6, feed-forward x 6], see phantom3.xml.
-->
<mujoco model="kuka6">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="Euler" gravity="0 0 -9.81"/>
  <default>
    <joint type="hinge" damping="0.5"/>
    <geom contype="0" conaffinity="0" type="capsule" size="0.06" rgba="1.0 0.5 0.1 1"/>
    <general ctrllimited="false"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="1.2 1.2 0.01" pos="0 0 -0.4" rgba="0.5 0.5 0.5 1"/>
    <geom name="pedestal" type="box" size="0.12 0.12 0.2" pos="0 0 -0.2" rgba="0.25 0.25 0.3 1"/>
    <geom name="base" type="cylinder" size="0.08 0.055" pos="0 0 0.055" rgba="0.3 0.3 0.3 1"/>
    <site name="target" pos="0.7 0.3 0.1" size="0.02" rgba="0 0.8 0 0.6"/>
    <body name="link1" pos="0 0 0.11" gravcomp="1">
      <joint name="A1" axis="0 0 1" range="-2.97 2.97" armature="0.3"/>
      <geom fromto="0 0 0 0 0 0.2" mass="2.7"/>
      <body name="link2" pos="0 0 0.2" gravcomp="1">
        <joint name="A2" axis="0 1 0" range="-2.09 2.09" armature="0.3"/>
        <geom fromto="0 0 0 0 0 0.2" mass="2.7" rgba="0.6 0.6 0.6 1"/>
        <body name="link3" pos="0 0 0.2" gravcomp="1">
          <joint name="A3" axis="0 0 1" range="-2.97 2.97" armature="0.2"/>
          <geom fromto="0 0 0 0 0 0.2" mass="2.5"/>
          <body name="link4" pos="0 0 0.2" gravcomp="1">
            <joint name="A4" axis="0 -1 0" range="-2.09 2.09" armature="0.2"/>
            <geom fromto="0 0 0 0 0 0.19" size="0.055" mass="2.5" rgba="0.6 0.6 0.6 1"/>
            <body name="link5" pos="0 0 0.19" gravcomp="1">
              <joint name="A5" axis="0 0 1" range="-2.97 2.97" armature="0.05"/>
              <geom fromto="0 0 0 0 0 0.2" size="0.05" mass="1.7"/>
              <body name="link6" pos="0 0 0.2" gravcomp="1">
                <joint name="A6" axis="0 1 0" range="-2.09 2.09" armature="0.05"/>
                <geom fromto="0 0 0 0 0 0.13" size="0.035" mass="0.8" rgba="0.3 0.3 0.3 1"/>
                <site name="ee" pos="0 0 0.13"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <general name="A1_kp" joint="A1" gaintype="affine" gainprm="0 -1 0"/>
    <general name="A2_kp" joint="A2" gaintype="affine" gainprm="0 -1 0"/>
    <general name="A3_kp" joint="A3" gaintype="affine" gainprm="0 -1 0"/>
    <general name="A4_kp" joint="A4" gaintype="affine" gainprm="0 -1 0"/>
    <general name="A5_kp" joint="A5" gaintype="affine" gainprm="0 -1 0"/>
    <general name="A6_kp" joint="A6" gaintype="affine" gainprm="0 -1 0"/>
    <general name="A1_kd" joint="A1" gaintype="affine" gainprm="0 0 -1"/>
    <general name="A2_kd" joint="A2" gaintype="affine" gainprm="0 0 -1"/>
    <general name="A3_kd" joint="A3" gaintype="affine" gainprm="0 0 -1"/>
    <general name="A4_kd" joint="A4" gaintype="affine" gainprm="0 0 -1"/>
    <general name="A5_kd" joint="A5" gaintype="affine" gainprm="0 0 -1"/>
    <general name="A6_kd" joint="A6" gaintype="affine" gainprm="0 0 -1"/>
    <general name="A1_ff" joint="A1" gainprm="1"/>
    <general name="A2_ff" joint="A2" gainprm="1"/>
    <general name="A3_ff" joint="A3" gainprm="1"/>
    <general name="A4_ff" joint="A4" gainprm="1"/>
    <general name="A5_ff" joint="A5" gainprm="1"/>
    <general name="A6_ff" joint="A6" gainprm="1"/>
  </actuator>
  <sensor>
    <framepos name="ee_pos" objtype="site" objname="ee"/>
  </sensor>
</mujoco>
