"""A LittleDog-like quadruped and a gap between two platforms, built with MjSpec.

The model (thesis 6.4.4 names the robot, not its numbers; the numbers below
are LittleDog-sized and stated here once):

* floating base (free joint): a box body 0.30 x 0.12 x 0.06 m of 1.7 kg with a
  ``nose`` site at its front tip and a ``tail`` site at its rear;
* four legs, hips at ``x = +-0.10, y = +-0.065`` from the body centre, each
  with hip abduction (axis x, +-0.6 rad), hip flexion (axis y, +-2.0 rad) and
  knee (axis y; front knees point backwards, ``[-2.6, 0]`` rad, hind knees
  forwards, ``[0, 2.6]`` rad, the "elbows-in" layout of LittleDog); upper leg
  0.08 m / 0.12 kg, lower leg 0.085 m / 0.06 kg, foot sphere of radius
  0.012 m and 5 g; total mass 2.44 kg;
* joints: armature 0.002 kg m^2 (reflected rotor inertia), damping 0.02 N m s,
  actuator torque limited to +-``torque_limit`` (5 N m) per joint
  (``actuatorfrcrange``: the limit applies to the sum of the three PD
  actuators below, so native MuJoCo and MJX clip the same total torque);
* PD position control by the three-actuator layout of :mod:`pijax.envs.physics`
  (``[K_P x 12, K_D x 12, feed-forward x 12]``, the "affine-actuator trick"):
  a whole closed-loop rollout is an open-loop control sequence;
* floor: two boxes (platforms, top at ``z = 0``) with a gap of ``gap`` metres
  between ``x = 0`` and ``x = gap``, and a plane 0.25 m below that catches
  anything that falls into the gap.

Contacts are only between the robot (foot spheres, body box) and the
platforms / the catch plane, pairs for which MJX has collision functions
(sphere-box, box-box, sphere-plane, box-plane; ``mujoco.mjx`` collision
driver). Leg links do not collide.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

LEGS = ("FL", "FR", "HL", "HR")  # front-left, front-right, hind-left, hind-right
JOINTS = ("abd", "hip", "knee")  # per leg, in this order


@dataclasses.dataclass(frozen=True)
class DogGeometry:
    """Numbers of the LittleDog-like robot (SI units)."""

    body_size: tuple = (0.15, 0.06, 0.03)  # half sizes of the body box
    body_mass: float = 1.7
    hip_x: float = 0.10
    hip_y: float = 0.065
    upper_len: float = 0.08
    upper_mass: float = 0.12
    lower_len: float = 0.085
    lower_mass: float = 0.06
    foot_radius: float = 0.012
    abd_range: tuple = (-0.6, 0.6)
    hip_range: tuple = (-2.0, 2.0)
    knee_range: float = 2.6  # front [-2.6, 0], hind [0, 2.6]
    armature: float = 0.002
    damping: float = 0.02
    friction: float = 0.8


DOG = DogGeometry()  # the default robot


def _leg_sign(leg: str) -> tuple[float, float, float]:
    """``(x side, y side, knee sign)``: front knees bend backwards (negative)."""
    return (
        1.0 if leg[0] == "F" else -1.0,
        1.0 if leg[1] == "L" else -1.0,
        -1.0 if leg[0] == "F" else 1.0,
    )


def build_spec(
    gap: float = 0.14,
    torque_limit: float = 5.0,
    dt: float = 0.002,
    geometry: DogGeometry = DOG,
) -> mujoco.MjSpec:
    """The robot and the platforms as an ``MjSpec`` (see module docstring)."""
    g = geometry
    spec = mujoco.MjSpec()
    spec.modelname = "gap_jump_dog"
    spec.compiler.degree = False  # joint ranges in radians
    spec.option.timestep = dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    world = spec.worldbody

    spec.add_material(name="platform", rgba=[0.55, 0.55, 0.6, 1])
    spec.add_material(name="dog", rgba=[0.85, 0.55, 0.2, 1])
    spec.add_material(name="leg", rgba=[0.25, 0.25, 0.3, 1])
    light = world.add_light()
    light.pos = [0.0, -1.0, 2.0]
    light.dir = [0.0, 0.5, -1.0]

    # floor: two platforms of depth 0.2 (top at z = 0) and a catch plane below
    near_len, far_len, depth = 1.0, 1.5, 0.2
    for name, x0, x1 in (("near", -near_len, 0.0), ("far", gap, gap + far_len)):
        geom = world.add_geom()
        geom.name = f"platform_{name}"
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.size = [(x1 - x0) / 2, 0.4, depth / 2]
        geom.pos = [(x0 + x1) / 2, 0.0, -depth / 2]
        geom.material = "platform"
        geom.contype, geom.conaffinity = 0, 1
        geom.friction = [g.friction, 0.005, 0.0001]
    catch = world.add_geom()
    catch.name = "catch_plane"
    catch.type = mujoco.mjtGeom.mjGEOM_PLANE
    catch.size = [3.0, 1.0, 0.1]
    catch.pos = [0.0, 0.0, -0.25]
    catch.rgba = [0.2, 0.2, 0.25, 1]
    catch.contype, catch.conaffinity = 0, 1

    body = world.add_body()
    body.name = "torso"
    body.add_freejoint().name = "root"
    torso = body.add_geom()
    torso.name = "torso"
    torso.type = mujoco.mjtGeom.mjGEOM_BOX
    torso.size = list(g.body_size)
    torso.mass = g.body_mass
    torso.material = "dog"
    torso.contype, torso.conaffinity = 1, 0
    torso.friction = [g.friction, 0.005, 0.0001]
    nose = body.add_site()
    nose.name = "nose"
    nose.pos = [g.body_size[0], 0.0, 0.0]
    nose.size = [0.01, 0.01, 0.01]
    tail = body.add_site()
    tail.name = "tail"
    tail.pos = [-g.body_size[0], 0.0, 0.0]
    tail.size = [0.01, 0.01, 0.01]

    for leg in LEGS:
        sx, sy, sk = _leg_sign(leg)
        hip = body.add_body()
        hip.name = f"{leg}_hip"
        hip.pos = [sx * g.hip_x, sy * g.hip_y, -g.body_size[2]]
        _hinge(hip, f"{leg}_abd", [1, 0, 0], g.abd_range, g)
        _hinge(hip, f"{leg}_hip", [0, 1, 0], g.hip_range, g)
        _link(hip, g.upper_len, g.upper_mass, 0.01, f"{leg}_upper")
        shank = hip.add_body()
        shank.name = f"{leg}_shank"
        shank.pos = [0.0, 0.0, -g.upper_len]
        knee = (-g.knee_range, 0.0) if sk < 0 else (0.0, g.knee_range)
        _hinge(shank, f"{leg}_knee", [0, 1, 0], knee, g)
        _link(shank, g.lower_len, g.lower_mass, 0.008, f"{leg}_lower")
        foot = shank.add_geom()
        foot.name = f"{leg}_foot"
        foot.type = mujoco.mjtGeom.mjGEOM_SPHERE
        foot.size = [g.foot_radius, 0, 0]
        foot.pos = [0.0, 0.0, -g.lower_len]
        foot.mass = 0.005
        foot.material = "leg"
        foot.contype, foot.conaffinity = 1, 0
        foot.friction = [g.friction, 0.005, 0.0001]
        site = shank.add_site()
        site.name = f"{leg}_foot"
        site.pos = [0.0, 0.0, -g.lower_len]

    names = [f"{leg}_{j}" for leg in LEGS for j in JOINTS]
    for jname in names:
        joint = spec.joint(jname)
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
        joint.actfrcrange = [-torque_limit, torque_limit]
    # the affine-actuator PD layout of envs.physics: [K_P x J, K_D x J, ff x J]
    for group, prm in (("kp", (0, -1, 0)), ("kd", (0, 0, -1)), ("ff", (1, 0, 0))):
        for jname in names:
            act = spec.add_actuator()
            act.name = f"{jname}_{group}"
            act.target = jname
            act.trntype = mujoco.mjtTrn.mjTRN_JOINT
            act.gaintype = (
                mujoco.mjtGain.mjGAIN_FIXED
                if group == "ff"
                else mujoco.mjtGain.mjGAIN_AFFINE
            )
            act.biastype = mujoco.mjtBias.mjBIAS_NONE
            gain = np.zeros(10)
            gain[:3] = prm
            act.gainprm = gain
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    return spec


def _hinge(body, name, axis, limits, g: DogGeometry):
    j = body.add_joint()
    j.name = name
    j.type = mujoco.mjtJoint.mjJNT_HINGE
    j.axis = axis
    j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    j.range = list(limits)
    j.armature = g.armature
    j.damping = [g.damping, 0.0, 0.0]
    return j


def _link(body, length, mass, radius, name):
    geom = body.add_geom()
    geom.name = name
    geom.type = mujoco.mjtGeom.mjGEOM_CAPSULE
    geom.fromto = [0, 0, 0, 0, 0, -length]
    geom.size = [radius, 0, 0]
    geom.mass = mass
    geom.material = "leg"
    geom.contype, geom.conaffinity = 0, 0  # legs do not collide; feet do
    return geom


def build_model(
    gap: float = 0.14,
    torque_limit: float = 5.0,
    dt: float = 0.002,
    geometry: DogGeometry = DOG,
) -> mujoco.MjModel:
    """Compile :func:`build_spec` into an ``MjModel``."""
    return build_spec(gap, torque_limit, dt, geometry).compile()


def stance_height(q_hip: float, q_knee: float, g: DogGeometry = DOG):
    """Height of the hip above the foot's bottom for a sagittal leg pose."""
    return (
        g.upper_len * np.cos(q_hip)
        + g.lower_len * np.cos(q_hip + q_knee)
        + g.foot_radius
    )


def foot_offset(q_hip: float, q_knee: float, g: DogGeometry = DOG):
    """Forward offset of the foot from the hip for a sagittal leg pose."""
    return -g.upper_len * np.sin(q_hip) - g.lower_len * np.sin(q_hip + q_knee)
