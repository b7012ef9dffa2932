"""The robot-dog gap jump (thesis 6.4.4), native MuJoCo or MJX physics.

A LittleDog-like quadruped (:mod:`pijax.envs.gap_jump_model`: 2.44 kg, 12 actuated
DOF, floating base) stands with its front feet at the edge of a ``gap`` wide
gap and must jump across. Each DOF is a DMP with 50 basis functions
(``theta: [12, 50]``, the ``ijspeert2013`` DMP of :mod:`pijax.dmp`: a jump
starts and ends in the same pose, ``g = y0``, where the thesis form
degenerates); the DMPs' positions and velocities are tracked by PD servos with
constant gains through the three-actuator layout of :mod:`pijax.envs.physics`, so a
rollout is one open-loop control sequence for either backend.

The seed is a demonstration (thesis 6.4.4: "manual adjustment of spline nodes
in a spline-based trajectory plan for each leg"): per leg, a monotone cubic
(PCHIP) spline of the foot position relative to the hip through the nodes of
:data:`DEMO_NODES` (stand, crouch, push-off, tuck, landing, stand), mapped to
hip and knee angles by the leg's inverse kinematics, abduction held at 0, and
fitted into the 12 DMPs by :func:`pijax.dmp.fit`. The nodes were picked once
from a random search (400 samples, seed 2, within +-30 % of each node's range
around the earlier demonstrations, crouch end ``t_crouch`` in [0.2, 0.3] s),
each fitted into the DMPs and simulated on native physics, by a rule fixed
before any learning: among the jumps that land upright, with no roll or yaw
penalty, all four feet past the far edge and the tail still over the gap (the
jump "barely reaches the other side without falling into the gap"), the one
with the smallest forcing term ``a1 sum f^2`` (39 under the DMP constants of
that search, ``tau = 1`` s, ``alpha_x = 4``; nose progress 0.412 m, hind feet
2.8 cm past the edge, tail 0.8 cm short of it). The nodes are kept under the
lab2010 constants of rule 2 below: the fit reproduces the same joint motion
(to 7e-3 rad) and the jump ends within 1 mm of the same place.

Cost (thesis eqs 6.34-6.37), summed over the ``N = duration / dmp_dt`` DMP
steps and multiplied by ``dmp_dt / 0.01 s`` (:data:`COST_STEP`):

    r_t = r_roll + r_yaw + sum_i (a1 f_i,t^2 + 0.5 a2 theta_i^T theta_i)
    r_roll = 100 (|roll_t| - 0.3)^2 if |roll_t| > 0.3, else 0
    r_yaw  = 100 (|yaw_t| - 0.1)^2  if |yaw_t| > 0.1, else 0
    phi    = 50000 (goal - x_nose(t_N))^2

The printed constants stay (issue 30, rule 1): ``a2 = 1e-8``, the roll / yaw
weights 100 and thresholds, ``w_goal = 50000``, 12 DMPs x 50 basis functions,
PI2 with 10 roll-outs then 5 kept + 5 new, eq. 6.27 as written. The
constants the thesis leaves unstated are fixed by three rules, each applied
before any learning (issue 30; results/gap_jump/README.md, "The rules"):

* **Rule 2, the lab2010 DMP time constants** (the rest of chapter 6,
  :mod:`pijax.envs.kinematic`'s ``lab2010`` preset, the CLMC lab's ``dcp.m``):
  ``time_constant = duration / 0.5`` (2 s for the 1 s jump) and
  ``alpha_x = alpha_z / 3``; the running terms (roll, yaw, forcing and
  parameter terms) are multiplied by ``dmp_dt / 0.01 s``, so that their
  weight against ``phi`` does not depend on the integration step (the lab's
  10 ms step gives the factor 1 and the thesis's absorbed-``dt`` sum).
* **Rule 3, "slightly penalized"** (thesis 6.4.4): on the demonstration,
  before learning, the forcing and parameter terms together are at most 20 %
  of the cost. ``f_i,t`` is DMP ``i``'s forcing term in the units of eq. 6.1
  (the ``tau z'`` equation: ``tau^2 y'' + ...``, rad / s^2 times ``tau^2``);
  the printed ``a1 = 1e-6`` in these units gives more, so ``a1`` is
  multiplied by one unit factor ``a1_unit``, the largest power of ten
  (``10^-k``, ``k >= 0``) for which the share is at most 20 % (
  :func:`a1_unit_by_rule`; the committed default is checked by a test).
* **Rule 4, the goal line from geometry**: the thesis's success is "the
  entire robot's body comes to rest on the other side of the gap", so the goal
  is the nose position at which the rearmost point of the robot, standing in
  its rest pose (the DMPs' end pose, ``g = y0``), is at the far edge:
  ``goal = gap + L_rest`` with ``L_rest`` the nose-to-rearmost length of the
  model's geoms in that pose (:func:`rest_length`; 0.30 m, the body box's
  length: the tail is behind the hind feet), unless ``goal_beyond`` is given.

The DMPs, PI2 and the running cost use ``dmp_dt = 10`` ms, the step of the
CLMC lab's PI2 code, while the PD servo and the physics run at ``dt = 2`` ms on
the DMP reference interpolated linearly (:func:`servo_reference`); roll and
yaw are taken at the DMP steps. Falling into the gap shows as a low
``x_nose`` (the dog is caught by a plane 0.25 m below) and, mostly, a large
roll or yaw.
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from pijax.envs import gap_jump_model as gm
from pijax.envs import physics

from pijax import _validate, dmp
from pijax.task import RolloutResult, TaskSpec, noiseless_cost

# Rule 2: the running terms are weighted by dmp_dt / COST_STEP (the lab's 10 ms)
COST_STEP = 0.01
# Rule 3: the unit factor of a1 that a1_unit_by_rule gives on the committed
# demonstration (tests/test_gap_jump.py checks it; results/gap_jump/README.md)
A1_UNIT = 1e-4
# Rule 3: "slightly penalized" = forcing + parameter terms <= this share of the
# demonstration's cost
SLIGHT_SHARE = 0.2

# Spline nodes of the demonstration: foot position (x forward, z up) relative
# to the hip, in metres, at the node times (s); ``z_stand`` is the standing
# height. The push-off / tuck / landing numbers are the searched ones.
DEMO_NODES = {
    "hind_push": (-0.109, -0.115),
    "front_push": (-0.049, -0.136),
    "front_delay": -0.007,  # front legs push this much later than the hind legs
    "front_crouch": -0.096,
    "hind_crouch": -0.071,
    "front_reach": 0.074,
    "hind_reach": 0.006,
    "t_push": 0.356,
    "t_crouch": 0.224,  # end of the crouch, start of the push-off
}


@dataclasses.dataclass(frozen=True)
class GapJumpSettings:
    """Settings of the gap-jump task (all static).

    Attributes:
        duration, dt: movement duration and servo period (= model timestep).
        dmp_dt: time step of the DMPs, of PI2 and of the running cost (a
            multiple of ``dt``); the servo interpolates the DMP reference.
        n_basis, alpha_z, beta_z, formulation: DMP constants.
        alpha_x: canonical decay; ``None``: ``alpha_z / 3`` (rule 2, lab2010).
        time_constant: ``tau`` of eq. 6.1, s; ``None``: ``duration / 0.5``
            (rule 2, lab2010).
        physics: ``"native"`` (mujoco.rollout) or ``"mjx"``; nthread: native pool.
        gap: gap width in m; goal_beyond: goal line beyond the far edge, m;
            ``None``: :func:`rest_length` of the model (rule 4).
        start_x: initial x of the body centre (front feet 2.7 cm behind the edge).
        kp, kd: PD gains of every joint (N m / rad, N m s / rad).
        torque_limit: per-joint torque bound, N m.
        a1, a2: weights of eq. 6.34 as printed; a1_unit: unit factor of
            ``a1`` (rule 3, :func:`a1_unit_by_rule`); w_roll, w_yaw,
            roll_max, yaw_max: eqs 6.35-6.36; w_goal: eq. 6.37.
        init_noise: std of a per-run perturbation of the demonstration weights.
    """

    duration: float = 1.0
    dt: float = 0.002
    dmp_dt: float = 0.01
    n_basis: int = 50
    alpha_z: float = 25.0
    beta_z: float = 6.25
    alpha_x: float | None = None
    time_constant: float | None = None
    formulation: str = "ijspeert2013"
    physics: str = "native"
    nthread: int | None = None
    gap: float = 0.14
    goal_beyond: float | None = None
    start_x: float = -0.13
    kp: float = 30.0
    kd: float = 0.3
    torque_limit: float = 5.0
    a1: float = 1e-6
    a2: float = 1e-8
    a1_unit: float = A1_UNIT
    w_roll: float = 100.0
    w_yaw: float = 100.0
    roll_max: float = 0.3
    yaw_max: float = 0.1
    w_goal: float = 50000.0
    init_noise: float = 0.0

    def __post_init__(self):
        checks = {
            "gap": (self.gap, 0.0, 1.0),
            "a1_unit": (self.a1_unit, 1e-12, 1.0),
            "kp": (self.kp, 1e-9, 1e4),
            "kd": (self.kd, 0.0, 1e3),
            "torque_limit": (self.torque_limit, 1e-9, 1e3),
            "duration": (self.duration, 0.1, 10.0),
            "init_noise": (self.init_noise, 0.0, 1e3),
            "dt": (self.dt, 1e-4, 0.01),
            "dmp_dt": (self.dmp_dt, 1e-4, 0.05),
        }
        optional = {
            "goal_beyond": (self.goal_beyond, 0.0, 1.5),
            "alpha_x": (self.alpha_x, 1e-3, 100.0),
            "time_constant": (self.time_constant, 1e-3, 100.0),
        }
        checks.update({k: c for k, c in optional.items() if c[0] is not None})
        for key, (v, lo, hi) in checks.items():
            if not (_is_real(v) and np.isfinite(v) and lo <= v <= hi):
                raise ValueError(f"task.{key} must be in [{lo}, {hi}], got {v!r}")
        # rule 2 (module doc): the lab2010 DMP constants where none is given
        if self.alpha_x is None:
            object.__setattr__(self, "alpha_x", self.alpha_z / 3.0)
        if self.time_constant is None:
            object.__setattr__(self, "time_constant", self.duration / 0.5)
        if self.physics not in physics.BACKENDS:
            raise ValueError(
                f"task.physics must be one of {', '.join(physics.BACKENDS)}, "
                f"got {self.physics!r}"
            )
        ratio = self.dmp_dt / self.dt
        if abs(ratio - round(ratio)) > 1e-6:
            raise ValueError(
                f"task.dmp_dt must be a whole multiple of task.dt = {self.dt}, "
                f"got {self.dmp_dt}"
            )

    def dmp_config(self) -> dmp.DMPConfig:
        return dataclasses.replace(dmp.config_from(self, 12), dt=self.dmp_dt)

    @property
    def substeps(self) -> int:
        """Servo (physics) steps per DMP step."""
        return int(round(self.dmp_dt / self.dt))

    @property
    def cost_scale(self) -> float:
        """Multiplier of every running term, ``dmp_dt / 0.01 s`` (rule 2)."""
        return self.dmp_dt / COST_STEP

    @property
    def a1_effective(self) -> float:
        """``a1`` in this model's units: ``a1 * a1_unit`` (rule 3)."""
        return self.a1 * self.a1_unit


def _is_real(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def leg_ik(x, z, knee_sign: float, g: gm.DogGeometry = gm.DOG):
    """Hip flexion and knee angles putting the foot at ``(x, z)`` from the hip.

    ``knee_sign`` is -1 for the front legs (knee behind), +1 for the hind legs.
    """
    L1, L2 = g.upper_len, g.lower_len
    c2 = np.clip((x * x + z * z - L1**2 - L2**2) / (2 * L1 * L2), -1.0, 1.0)
    knee = knee_sign * np.arccos(c2)
    hip = np.arctan2(-x, -z) - np.arctan2(L2 * np.sin(knee), L1 + L2 * np.cos(knee))
    return hip, knee


def demonstration(settings: GapJumpSettings, nodes=None) -> np.ndarray:
    """The spline jump ``[N + 1, 12]`` at the DMP step ``settings.dmp_dt``
    (joint order of :data:`gm.LEGS` x JOINTS)."""
    from scipy.interpolate import PchipInterpolator  # lazy: scipy (0.3 s) only here

    p = dict(DEMO_NODES if nodes is None else nodes)
    g = gm.DOG
    dt = settings.dmp_dt
    n = int(round(settings.duration / dt))
    t = np.arange(n + 1) * dt
    tp = p["t_push"]
    # nodes end standing at T; a shorter task truncates the same jump
    T = max(settings.duration, tp + 0.55)
    zs = STAND_FOOT_Z
    tf = tp + p["front_delay"]
    tc = p.get("t_crouch", 0.30)
    times = {
        "F": [0, tc / 2, tc, tf, tf + 0.1, tp + 0.25, tp + 0.45, T],
        "H": [0, tc / 2, tc, tp, tp + 0.1, tp + 0.25, tp + 0.45, T],
    }
    stand = (0.0, zs)
    nodes_xz = {
        "F": [
            stand,
            stand,
            (0.0, p["front_crouch"]),
            p["front_push"],
            (p["front_reach"], -0.10),
            (0.04, -0.12),
            stand,
            stand,
        ],
        "H": [
            stand,
            stand,
            (0.02, p["hind_crouch"]),
            p["hind_push"],
            (p["hind_reach"], -0.09),
            (0.02, -0.12),
            stand,
            stand,
        ],
    }
    q = np.zeros((n + 1, 12))
    for i, leg in enumerate(gm.LEGS):
        _, _, knee_sign = gm._leg_sign(leg)
        xz = np.asarray(nodes_xz[leg[0]])
        x = PchipInterpolator(times[leg[0]], xz[:, 0])(t)
        z = PchipInterpolator(times[leg[0]], xz[:, 1])(t)
        q[:, 3 * i + 1], q[:, 3 * i + 2] = leg_ik(x, z, knee_sign, g)
    return q


def servo_reference(a: jax.Array, substeps: int) -> jax.Array:
    """Linear interpolation of DMP samples ``a: [N + 1, D]`` onto the servo
    steps ``[N * substeps, D]`` (the values at the start of each servo step)."""
    frac = jnp.arange(substeps, dtype=a.dtype) / substeps  # [S]
    lo, hi = a[:-1, None], a[1:, None]  # [N, 1, D]
    out = lo + frac[None, :, None] * (hi - lo)  # [N, S, D]
    return out.reshape((-1, a.shape[-1]))


# metrics only: after the jump's 1.0 s the servos hold the final pose this long
# (the learned jumps still move at 1.0 s: 0.08-0.34 m/s at the nose)
REST_HOLD = 0.5

STAND_FOOT_Z = -0.126  # standing: foot centre 12.6 cm below the hip


def stance_height() -> float:
    """Hip height above the ground in the standing pose."""
    return -STAND_FOOT_Z + gm.DOG.foot_radius


def quat_roll_yaw(quat: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Roll and yaw (ZYX Euler angles) of unit quaternions ``[..., 4]`` (w, x, y, z)."""
    w, x, y, z = (quat[..., k] for k in range(4))
    roll = jnp.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    yaw = jnp.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, yaw


def nose_x(qpos: jax.Array, half_length: float) -> jax.Array:
    """Forward position of the nose site, ``qpos: [..., nq]`` -> ``[...]``."""
    y, z = qpos[..., 5], qpos[..., 6]
    return qpos[..., 0] + half_length * (1 - 2 * (y * y + z * z))


class JumpSim(NamedTuple):
    """One simulated jump: ``qpos [N + 1, 19]``, ``ref`` the DMP reference."""

    qpos: jax.Array
    ref: dmp.DMPTrajectory


class GapJumpTask:
    """The gap jump as an :class:`pijax.task.EpisodicTask` (``theta: [12, 50]``).

    Args:
        settings: :class:`GapJumpSettings`.
    """

    plot_kind = "dmp"

    def __init__(self, settings: GapJumpSettings = GapJumpSettings()):
        s = settings
        self.name = "gap_jump"
        self.settings = s
        self.geometry = gm.DOG
        self.model = gm.build_model(s.gap, s.torque_limit, s.dt, self.geometry)
        self.dmp = s.dmp_config()
        N, B = self.dmp.n_steps, s.n_basis
        self.spec = TaskSpec(n_steps=N, n_dof=12, n_basis=B, dt=s.dmp_dt)
        self.substeps = s.substeps  # servo steps per DMP step
        self.demo = demonstration(s)
        self.q_start = self.demo[0].copy()
        self.goal_q = self.q_start.copy()  # a jump ends in the pose it starts in
        g = self.geometry
        qpos0 = np.zeros(self.model.nq)
        qpos0[:3] = [s.start_x, 0.0, stance_height() + g.body_size[2] + 0.001]
        qpos0[3] = 1.0
        qpos0[7:] = self.q_start
        self.physics = physics.ArmPhysics(self.model, qpos0, s.physics, s.nthread)
        # rule 4: the goal line where the resting body's rear reaches the far edge
        self.rest_length = rest_length(self.model, qpos0)
        beyond = self.rest_length if s.goal_beyond is None else s.goal_beyond
        self.goal = s.gap + beyond
        # 0.5 a2 theta^T theta per DMP step, times dmp_dt / 0.01 s (rule 2)
        self.control_weight = jnp.full((12,), s.a2 * s.cost_scale)
        psi = np.asarray(dmp.activations(self.dmp))
        self.activation = jnp.asarray(np.broadcast_to(psi[:, None], (N, 12, B)))
        self.theta_demo = np.asarray(dmp.fit(self.dmp, self.demo, goal=self.goal_q))
        self.kp = np.full((N * s.substeps, 12), s.kp)
        self.kd = np.full((N * s.substeps, 12), s.kd)
        self.info = {"gap": s.gap, "goal": self.goal}

    # ------------------------------------------------------------ interface
    def initial_theta(self, key: jax.Array) -> jax.Array:
        theta = jnp.asarray(self.theta_demo)
        if self.settings.init_noise > 0:
            theta = theta + self.settings.init_noise * jax.random.normal(
                key, theta.shape, theta.dtype
            )
        return theta

    def reference(self, theta_t: jax.Array) -> dmp.DMPTrajectory:
        return dmp.rollout(self.dmp, self.q_start, self.goal_q, theta_t)

    def simulate(self, theta_t: jax.Array, hold: float = 0.0) -> JumpSim:
        """The jump of ``theta_t: [N, D, B]`` (or ``[D, B]``), ``qpos [N + 1, 19]``
        at the servo steps; ``hold`` s more with the servos holding the DMP's
        final pose (zero velocity) extend ``qpos`` (for the pose at rest)."""
        theta_t = jnp.asarray(theta_t)
        if theta_t.ndim == 2:
            theta_t = jnp.broadcast_to(theta_t, (self.spec.n_steps,) + theta_t.shape)
        ref = self.reference(theta_t)
        y, yd = (servo_reference(a, self.substeps) for a in (ref.y, ref.yd))
        n_hold = int(round(hold / self.settings.dt))
        kp, kd = self.kp, self.kd
        if n_hold:
            y = jnp.concatenate([y, jnp.broadcast_to(ref.y[-1], (n_hold, 12))])
            yd = jnp.concatenate([yd, jnp.zeros((n_hold, 12), yd.dtype)])
            kp, kd = (
                np.concatenate([g, np.repeat(g[-1:], n_hold, 0)]) for g in (kp, kd)
            )
        kp = jnp.asarray(kp, ref.y.dtype)
        kd = jnp.asarray(kd, ref.y.dtype)
        ctrl = physics.pd_controls(kp, kd, y, yd)
        return JumpSim(self.physics.rollout(ctrl).qpos, ref)

    def running_terms(self, sim: JumpSim) -> dict[str, jax.Array]:
        """Eqs 6.34-6.36 per DMP step, each ``[N]``, times ``dmp_dt / 0.01``:
        ``roll``, ``yaw`` and ``acceleration`` (``a1 sum_i f_i,t^2``)."""
        s = self.settings
        at_dmp_steps = sim.qpos[self.substeps :: self.substeps]  # t_1 .. t_N
        roll, yaw = quat_roll_yaw(at_dmp_steps[:, 3:7])
        c = s.cost_scale
        return {
            "roll": c * s.w_roll * jnp.maximum(jnp.abs(roll) - s.roll_max, 0.0) ** 2,
            "yaw": c * s.w_yaw * jnp.maximum(jnp.abs(yaw) - s.yaw_max, 0.0) ** 2,
            "acceleration": c * s.a1_effective * jnp.sum(sim.ref.f**2, axis=-1),
        }

    def cost_terms(self, sim: JumpSim) -> tuple[jax.Array, jax.Array]:
        """``(q [N], phi [])`` of eqs 6.34-6.37 (parameter cost excluded)."""
        terms = self.running_terms(sim)
        q = terms["roll"] + terms["yaw"] + terms["acceleration"]  # eq. 6.34
        x_nose = nose_x(sim.qpos[-1], self.geometry.body_size[0])
        phi = self.settings.w_goal * (self.goal - x_nose) ** 2  # eq. 6.37
        return q, phi

    def cost_breakdown(self, theta) -> dict[str, float]:
        """The noiseless cost of ``theta: [D, B]`` term by term: ``terminal``
        (eq. 6.37), ``acceleration``, ``parameter`` (the two of eq. 6.34),
        ``roll``, ``yaw`` (eqs 6.35-6.36), each summed over the steps, and
        ``total``; ``slight_share`` = (acceleration + parameter) / total."""
        th = jnp.asarray(theta)
        sim = self.simulate(th)
        out = {k: float(jnp.sum(v)) for k, v in self.running_terms(sim).items()}
        x_nose = nose_x(sim.qpos[-1], self.geometry.body_size[0])
        out["terminal"] = float(self.settings.w_goal * (self.goal - x_nose) ** 2)
        per_step = 0.5 * jnp.sum(self.control_weight * jnp.sum(th**2, axis=-1))
        out["parameter"] = float(self.spec.n_steps * per_step)
        out["total"] = float(sum(out[k] for k in COST_TERMS))
        out["slight_share"] = (out["acceleration"] + out["parameter"]) / out["total"]
        return out

    def rollout(self, theta_t: jax.Array) -> RolloutResult:
        sim = self.simulate(theta_t)
        q, phi = self.cost_terms(sim)
        return RolloutResult(q=q, phi=phi, basis=sim.ref.basis)

    def describe(self, theta: jax.Array) -> dict[str, Any]:
        sim = self.simulate(theta)
        qpos = np.asarray(sim.qpos)
        x = np.asarray(nose_x(sim.qpos, self.geometry.body_size[0]))
        dt = self.settings.dt
        out = {
            "t": np.arange(len(qpos)) * dt,  # servo steps
            "y": x[:, None],  # nose forward position, m
            "yd": np.gradient(x, dt)[:, None],
            "qpos": qpos,
            "q_ref": np.asarray(sim.ref.y),  # at the DMP steps
        }
        out.update(self.info)
        return out

    def metrics(self, theta) -> dict[str, Any]:
        """Jump numbers of the noiseless rollout of ``theta: [D, B]`` or ``[R, D, B]``.

        ``cost_terms`` holds :meth:`cost_breakdown` at the ``start`` (the
        demonstration) and at the ``end`` (``theta``).

        Returns (per run where ``theta`` has a run axis): ``nose_progress`` and
        ``body_progress`` (forward travel of the nose and of the body centre,
        m), ``x_nose`` (final), ``whole_body_beyond`` (all four feet and the
        tail past the far edge, body above the platform and tilted less than
        0.5 rad, i.e. on its feet), ``fell`` (body
        centre below the platform top or upside down), ``max_roll``,
        ``max_yaw`` (rad), ``cost`` (total noiseless cost); the same jump
        with the servos holding the final pose :data:`REST_HOLD` s longer:
        ``nose_progress_at_rest``, ``whole_body_beyond_at_rest`` and
        ``nose_settle`` (nose motion during the hold, m); plus counts.
        """
        theta = np.asarray(theta)
        if theta.ndim == 2:
            return self._metrics_one(theta)
        per = [self._metrics_one(th) for th in theta]
        out = {k: [p[k] for p in per] for k in per[0]}
        out["runs_whole_body_beyond"] = int(sum(p["whole_body_beyond"] for p in per))
        out["runs_fell"] = int(sum(p["fell"] for p in per))
        out["nose_progress_mean"] = float(np.mean(out["nose_progress"]))
        return out

    def _metrics_one(self, theta: np.ndarray) -> dict[str, Any]:
        th = jnp.asarray(theta)
        # one simulation with the hold: its first steps are the jump itself
        # (the same controls, so the same states)
        rest = np.asarray(self.simulate(th, hold=REST_HOLD).qpos, float)
        qpos = rest[: len(rest) - int(round(REST_HOLD / self.settings.dt))]
        at_rest = {
            "nose_progress_at_rest": float("nan"),
            "whole_body_beyond_at_rest": False,
            "nose_settle": float("nan"),
        }
        if not np.all(np.isfinite(qpos)):
            return {
                "nose_progress": float("nan"),
                **at_rest,
                "body_progress": float("nan"),
                "x_nose": float("nan"),
                "whole_body_beyond": False,
                "fell": True,
                "max_roll": float("nan"),
                "max_yaw": float("nan"),
                "cost": float("nan"),
            }
        end = self.pose_metrics(qpos)
        if np.all(np.isfinite(rest)):
            m = self.pose_metrics(rest)
            at_rest = {
                "nose_progress_at_rest": m["nose_progress"],
                "whole_body_beyond_at_rest": m["whole_body_beyond"],
                "nose_settle": m["x_nose"] - end["x_nose"],
            }
        return {
            **end,
            **at_rest,
            "cost": float(noiseless_cost(self, th)),
            "cost_terms": {
                "start": self._start_terms(),
                "end": self.cost_breakdown(th),
            },
        }

    def _start_terms(self) -> dict[str, float]:
        if not hasattr(self, "_start"):
            self._start = self.cost_breakdown(self.theta_demo)
        return self._start

    def pose_metrics(self, qpos: np.ndarray) -> dict[str, Any]:
        """Metrics of a state trajectory ``qpos: [N + 1, 19]`` (see :meth:`metrics`)."""
        m, d = self.model, mujoco.MjData(self.model)
        s = self.settings

        def sites(q):
            d.qpos[:] = q
            mujoco.mj_kinematics(m, d)
            names = ["nose", "tail"] + [f"{leg}_foot" for leg in gm.LEGS]
            return {n: d.site(n).xpos.copy() for n in names}

        first, last = sites(qpos[0]), sites(qpos[-1])
        roll, yaw = (np.asarray(a) for a in quat_roll_yaw(jnp.asarray(qpos[:, 3:7])))
        up = 1 - 2 * (qpos[-1, 4] ** 2 + qpos[-1, 5] ** 2)  # body z-axis, world z
        fell = bool(qpos[-1, 2] < 0.0 or up < 0.0)
        edge = s.gap + self.geometry.foot_radius
        beyond = all(last[f"{leg}_foot"][0] > edge for leg in gm.LEGS)
        level = up > np.cos(0.5)  # resting on its feet, not rearing or tipped
        beyond = bool(beyond and last["tail"][0] > s.gap and level and not fell)
        return {
            "nose_progress": float(last["nose"][0] - first["nose"][0]),
            "body_progress": float(qpos[-1, 0] - qpos[0, 0]),
            "x_nose": float(last["nose"][0]),
            "whole_body_beyond": beyond,
            "fell": fell,
            "max_roll": float(np.max(np.abs(roll))),
            "max_yaw": float(np.max(np.abs(yaw))),
        }


COST_TERMS = ("terminal", "acceleration", "parameter", "roll", "yaw")


def rest_length(model: mujoco.MjModel, qpos: np.ndarray) -> float:
    """Forward distance from the robot's rearmost point to its nose in the pose
    ``qpos`` (rule 4: the rest pose), from the model's geoms.

    Each robot geom's rear extent along world x is its centre minus its
    half-extent along x (box: ``sum_j |R_xj| size_j``; sphere: radius;
    capsule: ``|R_xz| half_length + radius``).
    """
    d = mujoco.MjData(model)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(model, d)
    rear = np.inf
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == 0:  # the world: platforms, catch plane
            continue
        size, rot = model.geom_size[g], d.geom_xmat[g].reshape(3, 3)
        kind = model.geom_type[g]
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            half = float(np.abs(rot[0]) @ size)
        elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            half = float(size[0])
        elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            half = float(abs(rot[0, 2]) * size[1] + size[0])
        else:
            raise ValueError(f"rest_length: unsupported geom type {kind}")
        rear = min(rear, d.geom_xpos[g, 0] - half)
    return float(d.site("nose").xpos[0] - rear)


def a1_unit_by_rule(settings: GapJumpSettings = GapJumpSettings()) -> float:
    """Rule 3: the largest ``10^-k`` (``k >= 0``) for which the forcing and
    parameter terms of the demonstration are at most :data:`SLIGHT_SHARE` of
    its cost (the printed ``a1`` times that factor).

    Raises:
        ValueError: the parameter term alone exceeds the share.
    """
    for k in range(13):
        task = GapJumpTask(dataclasses.replace(settings, a1_unit=10.0**-k))
        if task.cost_breakdown(task.theta_demo)["slight_share"] <= SLIGHT_SHARE:
            return 10.0**-k
    raise ValueError("the parameter term alone exceeds the 'slightly penalized' share")


def make_gap_jump(**kw) -> GapJumpTask:
    """Build the task from flat config keys (the ``task`` config group)."""
    kw.pop("pi2", None)
    kw = _validate.settings(GapJumpSettings, kw, "gap_jump")
    return GapJumpTask(GapJumpSettings(**kw))
