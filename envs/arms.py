"""Robot-arm tasks with learned gain schedules (thesis 6.5-6.7), MJX or native.

Each task learns, with PI2, a reference trajectory *and* a gain schedule per
joint: ``theta: [2 J, B]``, rows ``0 .. J-1`` the DMP weights of the joints'
reference trajectories (thesis eq. 6.10, the ``ijspeert2013`` DMP of
:mod:`pijax.dmp`), rows ``J .. 2J-1`` the proportional-gain weights. Gains are
a linear function approximator in time (thesis eq. 6.9 with a large time
constant ``alpha_K``, so ``K_P = Phi^T (theta + eps_t)``),

    K_P,t = clip(Phi_t^T (theta + eps_t), K_min, K_max),
    K_D,t = xi sqrt(K_P,t),                   (thesis 6.2, after eq. 6.9)
    Phi_t = psi_t / sum_b psi_t,b,  psi_t,b = exp(-(t - c_b)^2 / (2 w^2)),

with ``B`` Gaussians equally spaced over the movement (``w`` = ``gain_width``
times their spacing), so a constant ``theta`` gives a constant gain. The PD
law (eq. 6.8) tracks the DMP's ``q_d, qdot_d`` with those gains; how it runs
without per-step Python in either backend is in :mod:`pijax.envs.physics`.

``xi`` is chosen per joint as ``2 zeta sqrt(M_jj)`` at the start pose
(``M`` the joint-space inertia, armature included; ``zeta = damping_ratio``),
i.e. critically damped tracking for ``zeta = 1``: the thesis leaves ``xi``
"user determined".

Costs (``N`` steps, ``dt`` the 500 Hz servo period):

* way-point tasks, eq. 6.38: ``r_t = w_gain sum_i K_P,t^i + w_acc |xdd_t|
  + w_int C(t)`` with ``w_gain = w_acc = 1 / N``, ``w_int = 2000`` (thesis 6.6);
  ``xdd`` is the end-effector acceleration (second differences of the
  end-effector position, zero at the first and last step).
  ``arm3_waypoints`` (6.6.1): ``C(t) = delta(t - 0.4) |q_SR + 0.2| +
  delta(t - 0.8) |q_SFE - 0.4| + delta(t - 1.2) |q_EB - 1.5|``.
  ``arm6_waypoint`` (6.6.2, eq. 6.39): ``C(t) = delta(t - 0.5) |x - x_G|``,
  ``x_G = [0.7, 0.3, 0.1]`` (norm of the end-effector error).
* ``door`` (6.7.1): ``q_t = 1/N sum_i K_P,t^i``, ``phi = 1e4 (psi_max -
  min(psi_N, psi_max))``, ``psi_max = 0.3`` rad (clipped at zero cost once the
  door is open past ``psi_max``).

The parameter cost ``1/2 theta^T R theta`` of Table 6.1 is not part of these
costs (eq. 6.38 has none); ``R`` defaults to 0 (configurable).
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Sequence
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from pijax.envs import physics

from pijax import _validate, dmp
from pijax.task import RolloutResult, TaskSpec


@dataclasses.dataclass(frozen=True)
class ArmSettings:
    """Settings shared by the arm tasks (all static).

    Attributes:
        duration: movement duration in s; dt: servo period (= model timestep).
        n_basis: ``B``, for the DMPs and the gain schedules alike.
        alpha_z, beta_z, alpha_x, formulation: DMP constants (:mod:`pijax.dmp`).
        gain_width: width of the gain Gaussians in units of their spacing.
        damping_ratio: ``zeta`` of ``xi = 2 zeta sqrt(M_jj)``.
        physics: ``"native"`` (mujoco.rollout) or ``"mjx"``.
        nthread: native thread-pool size (``None``: all CPUs).
        init_noise: std of a per-run perturbation of the initial DMP weights.
    """

    duration: float = 2.0
    dt: float = 0.002
    n_basis: int = 10
    alpha_z: float = 25.0
    beta_z: float = 6.25
    alpha_x: float = 4.0
    formulation: str = "ijspeert2013"
    gain_width: float = 0.7
    damping_ratio: float = 1.0
    physics: str = "native"
    nthread: int | None = None
    init_noise: float = 0.0

    def __post_init__(self):
        if not 0 < self.dt < self.duration:  # before any step index is computed
            raise ValueError(f"need 0 < dt < duration, got {self.dt}, {self.duration}")

    def dmp_config(self, n_dof: int) -> dmp.DMPConfig:
        return dmp.config_from(self, n_dof)


class ArmSim(NamedTuple):
    """What the cost functions see of one rollout.

    Attributes:
        qpos: ``[N + 1, nq]`` states; q_ref, qd_ref: ``[N, J]`` DMP reference.
        ee: ``[N, 3]`` end-effector positions at ``t_0 .. t_{N-1}``.
        kp, kd: ``[N, J]`` applied (clipped) gains.
    """

    qpos: jax.Array
    q_ref: jax.Array
    qd_ref: jax.Array
    ee: jax.Array
    kp: jax.Array
    kd: jax.Array


def gain_activations(n_steps: int, dt: float, n_basis: int, width: float) -> np.ndarray:
    """Unnormalised Gaussians in time ``psi: [N, B]`` of the gain schedules."""
    t = np.arange(n_steps) * dt
    c = np.linspace(0.0, n_steps * dt, n_basis)
    w = width * (c[1] - c[0])
    return np.exp(-0.5 * ((t[:, None] - c[None]) / w) ** 2)


def gain_basis(psi: np.ndarray) -> np.ndarray:
    """Normalised gain basis ``Phi: [N, B]`` (rows sum to one)."""
    return psi / psi.sum(axis=1, keepdims=True)


def clipped_gains(phi, theta_gain, k_min, k_max):
    """``K_P = clip(Phi^T theta, K_min, K_max)``: ``[N, B] x [N, J, B] -> [N, J]``."""
    raw = jnp.einsum("nb,njb->nj", phi, theta_gain)
    return jnp.clip(raw, k_min, k_max)


def end_effector_acceleration(ee: jax.Array, dt: float) -> jax.Array:
    """``|xdd|: [N]`` by second differences, zero at both ends."""
    acc = (ee[2:] - 2.0 * ee[1:-1] + ee[:-2]) / dt**2
    mag = jnp.sqrt(jnp.sum(acc**2, axis=-1) + 1e-30)
    zero = jnp.zeros((1,), ee.dtype)
    return jnp.concatenate([zero, mag, zero])


class ArmTask:
    """A PD-controlled MuJoCo arm whose DMP references and gains PI2 learns.

    Args:
        name: registry name; settings: :class:`ArmSettings`.
        xml: MJCF file in ``envs/assets``.
        q_start, q_goal: ``[J]`` start and goal of the min-jerk reference.
        init_gains: ``[J]`` initial constant gains; k_min, k_max: ``[J]`` bounds.
        cost_fn: ``(ArmSim) -> (q [N], phi [])``.
        extra_qpos: initial positions of unactuated DOF (the door hinge).
        control_weight: ``R`` per block, ``[2 J]`` (default 0).
        info: constants for plots (way-points, ...).
        metrics_fn: ``(task, described) -> dict``, the task's own numbers of a
            ``describe`` output (way-point errors, gain statistics, door angle).
    """

    plot_kind = "arm_gains"

    def __init__(
        self,
        name: str,
        settings: ArmSettings,
        xml: str,
        q_start,
        q_goal,
        init_gains,
        k_min,
        k_max,
        cost_fn,
        extra_qpos=(),
        control_weight=None,
        info: dict[str, Any] | None = None,
        metrics_fn=None,
    ):
        self.name = name
        self.settings = settings
        self.model = physics.load_model(xml)
        J = self.model.nu // 3
        self.n_joints = J
        self.q_start = np.asarray(q_start, float)
        self.q_goal = np.asarray(q_goal, float)
        for label, v in (("q_start", self.q_start), ("q_goal", self.q_goal)):
            if v.shape != (J,):
                raise ValueError(
                    f"{name}: {label} must have {J} entries, got {v.shape}"
                )
        qpos0 = np.concatenate([self.q_start, np.asarray(extra_qpos, float)])
        self.physics = physics.ArmPhysics(
            self.model, qpos0, settings.physics, settings.nthread
        )
        if abs(self.model.opt.timestep - settings.dt) > 1e-12:
            raise ValueError(
                f"{name}: dt={settings.dt} must equal the model timestep "
                f"{self.model.opt.timestep} (one physics step per servo step)"
            )
        gains = {"k_min": k_min, "k_max": k_max, "init_gains": init_gains}
        for label, v in gains.items():
            if np.shape(v) not in ((), (J,)):
                raise ValueError(
                    f"{name}: {label} must be a number or {J} numbers (one per "
                    f"joint), got shape {list(np.shape(v))}"
                )
        self.k_min = np.broadcast_to(np.asarray(k_min, float), (J,)).copy()
        self.k_max = np.broadcast_to(np.asarray(k_max, float), (J,)).copy()
        self.init_gains = np.broadcast_to(np.asarray(init_gains, float), (J,)).copy()
        if np.any(self.k_min <= 0) or np.any(self.k_max < self.k_min):
            raise ValueError(f"{name}: need 0 < k_min <= k_max")
        self.dmp = settings.dmp_config(J)
        N, B = self.dmp.n_steps, settings.n_basis
        self.spec = TaskSpec(n_steps=N, n_dof=2 * J, n_basis=B, dt=settings.dt)
        R = (
            np.zeros(2 * J)
            if control_weight is None
            else np.asarray(control_weight, float)
        )
        self.control_weight = jnp.asarray(np.broadcast_to(R, (2 * J,)), float)
        psi_gain = gain_activations(N, settings.dt, B, settings.gain_width)
        self.gain_phi = jnp.asarray(gain_basis(psi_gain))
        psi_dmp = np.asarray(dmp.activations(self.dmp))
        self.activation = jnp.asarray(
            np.concatenate(
                [
                    np.broadcast_to(psi_dmp[:, None], (N, J, B)),
                    np.broadcast_to(psi_gain[:, None], (N, J, B)),
                ],
                axis=1,
            )
        )
        self.xi = self._damping_factors()
        self.cost_fn = cost_fn
        self.metrics_fn = metrics_fn
        self.info = dict(info or {})
        demo = dmp.min_jerk(self.q_start, self.q_goal, settings.duration, settings.dt)
        self.theta_traj0 = np.asarray(dmp.fit(self.dmp, demo))
        self.theta_gain0 = np.repeat(self.init_gains[:, None], B, axis=1)
        self.ee_sensor = self._sensor_slice("ee_pos")

    def _damping_factors(self) -> np.ndarray:
        d = mujoco.MjData(self.model)
        d.qpos[:] = self.physics.qpos0
        mujoco.mj_forward(self.model, d)
        M = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, d, M)
        diag = np.diag(M)[self.physics.joint_dof]
        return 2.0 * self.settings.damping_ratio * np.sqrt(diag)

    def _sensor_slice(self, name: str) -> slice:
        s = self.model.sensor(name)
        adr = int(s.adr[0]) if np.ndim(s.adr) else int(s.adr)
        return slice(adr, adr + 3)

    # ------------------------------------------------------------ interface
    def initial_theta(self, key: jax.Array) -> jax.Array:
        traj = jnp.asarray(self.theta_traj0)
        if self.settings.init_noise > 0:
            traj = traj + self.settings.init_noise * jax.random.normal(
                key, traj.shape, traj.dtype
            )
        return jnp.concatenate(
            [traj, jnp.asarray(self.theta_gain0, traj.dtype)], axis=0
        )

    def gains(self, theta_t: jax.Array) -> tuple[jax.Array, jax.Array]:
        """``K_P, K_D: [N, J]`` of ``theta_t: [N, 2 J, B]`` (clipped, eq. 6.9)."""
        J = self.n_joints
        kp = clipped_gains(
            self.gain_phi.astype(theta_t.dtype), theta_t[:, J:], self.k_min, self.k_max
        )
        return kp, jnp.asarray(self.xi, kp.dtype) * jnp.sqrt(kp)

    def reference(self, theta_t: jax.Array) -> dmp.DMPTrajectory:
        """The DMP reference of the trajectory blocks."""
        J = self.n_joints
        return dmp.rollout(self.dmp, self.q_start, self.q_goal, theta_t[:, :J])

    def controls(self, theta_t: jax.Array):
        """``(ctrl [N, 3 J], reference, K_P, K_D)`` of one rollout."""
        ref = self.reference(theta_t)
        kp, kd = self.gains(theta_t)
        ctrl = physics.pd_controls(kp, kd, ref.y[:-1], ref.yd[:-1])
        return ctrl, ref, kp, kd

    def simulate(self, theta_t: jax.Array) -> tuple[ArmSim, dmp.DMPTrajectory]:
        theta_t = jnp.asarray(theta_t)
        if theta_t.ndim == 2:
            theta_t = jnp.broadcast_to(theta_t, (self.spec.n_steps,) + theta_t.shape)
        ctrl, ref, kp, kd = self.controls(theta_t)
        traj = self.physics.rollout(ctrl)
        sim = ArmSim(
            qpos=traj.qpos,
            q_ref=ref.y[:-1],
            qd_ref=ref.yd[:-1],
            ee=traj.sensordata[:, self.ee_sensor],
            kp=kp,
            kd=kd,
        )
        return sim, ref

    def rollout(self, theta_t: jax.Array) -> RolloutResult:
        sim, ref = self.simulate(theta_t)
        q, phi = self.cost_fn(sim)
        N, J, B = self.spec.n_steps, self.n_joints, self.spec.n_basis
        gain_basis_t = jnp.broadcast_to(
            self.gain_phi[:, None, :].astype(ref.basis.dtype), (N, J, B)
        )
        basis = jnp.concatenate([ref.basis, gain_basis_t], axis=1)
        return RolloutResult(q=q, phi=phi, basis=basis)

    def cost_terms(self, theta: jax.Array) -> dict[str, jax.Array]:
        """Noiseless rollout's cost split: ``total``, ``gain``, ``task``."""
        return self._cost_terms(self.simulate(theta)[0])

    def _cost_terms(self, sim: ArmSim) -> dict[str, jax.Array]:
        q, phi = self.cost_fn(sim)
        gain = jnp.sum(sim.kp) / self.spec.n_steps
        total = jnp.sum(q) + phi
        return {"total": total, "gain": gain, "task": total - gain}

    def _noiseless(self, theta) -> ArmSim:
        """The noiseless rollout of ``theta: [D, B]`` (jit-compiled once)."""
        if not hasattr(self, "_noiseless_jit"):
            self._noiseless_jit = jax.jit(lambda th: self.simulate(th)[0])
        return self._noiseless_jit(jnp.asarray(theta))

    def metrics(self, theta: jax.Array) -> dict[str, Any]:
        """The task's numbers (``metrics_fn``) and the cost split of ``theta``."""
        sim = self._noiseless(theta)
        out = (
            {}
            if self.metrics_fn is None
            else self.metrics_fn(self, self._describe(sim))
        )
        out["cost"] = {k: float(v) for k, v in self._cost_terms(sim).items()}
        return out

    def describe(self, theta: jax.Array) -> dict[str, Any]:
        return self._describe(self._noiseless(theta))

    def _describe(self, sim: ArmSim) -> dict[str, Any]:
        N, dt, J = self.spec.n_steps, self.spec.dt, self.n_joints
        out = {
            "t": np.arange(N + 1) * dt,
            "q": np.asarray(sim.qpos[:, :J]),
            "q_ref": np.asarray(sim.q_ref),
            "kp": np.asarray(sim.kp),
            "ee": np.asarray(sim.ee),
            "qpos": np.asarray(sim.qpos),
            "joint_names": [
                self.model.joint(int(self.model.actuator_trnid[j, 0])).name
                for j in range(J)
            ],
            "k_min": self.k_min,
        }
        out.update(self.info)
        return out


# --------------------------------------------------------------------- tasks


def _step(settings: ArmSettings, t: float) -> int:
    idx = int(round(t / settings.dt))
    n = int(round(settings.duration / settings.dt))
    if not 0 <= idx < n:
        raise ValueError(f"way-point time {t} s outside [0, {settings.duration})")
    return idx


def _waypoint_cost(n_steps: int, dt: float, w_int: float, subgoal):
    """Eq. 6.38 with ``w_gain = w_acc = 1/N``; ``subgoal(sim) -> [N]`` is ``C(t)``."""

    def cost(sim: ArmSim):
        gain = jnp.sum(sim.kp, axis=-1) / n_steps
        acc = end_effector_acceleration(sim.ee, dt) / n_steps
        q = gain + acc + w_int * subgoal(sim)
        return q, jnp.zeros((), q.dtype)

    return cost


def _per_joint(d, values) -> dict[str, float]:
    return {n: float(v) for n, v in zip(d["joint_names"], values, strict=True)}


def _gain_statistics(d, after: float, label: str) -> dict[str, Any]:
    """When each gain peaks, and its mean and fraction of time at ``K_min`` after
    ``after`` seconds (the thesis: gains drop to their minimum once the
    way-points are passed)."""
    t, kp = d["t"][:-1], d["kp"]
    late = t >= after
    at_min = np.isclose(kp, d["k_min"], atol=1e-3)
    nan = np.full(kp.shape[1], np.nan)
    return {
        "gain_peak_times_s": _per_joint(d, t[np.argmax(kp, axis=0)]),
        f"mean_gain_after_{label}": _per_joint(
            d, kp[late].mean(0) if late.any() else nan
        ),
        f"frac_gain_at_min_after_{label}": _per_joint(
            d, at_min[late].mean(0) if late.any() else nan
        ),
    }


def arm3_metrics(task: ArmTask, d: dict, gains_after: float = 1.6) -> dict:
    """Way-point errors ``q_j(t_j) - G_j`` [rad] and gain statistics (Fig. 6.8)."""
    errors = [
        d["q"][int(round(tv / task.spec.dt)), j] - g
        for j, (tv, g) in enumerate(zip(d["via_times"], d["via_angles"], strict=True))
    ]
    out = {
        "waypoint_errors_rad": _per_joint(d, errors),
        "max_abs_waypoint_error_rad": float(np.max(np.abs(errors))),
    }
    return out | _gain_statistics(d, gains_after, f"{gains_after:g}s")


def arm6_metrics(task: ArmTask, d: dict) -> dict:
    """End-effector way-point error [m] at 0.5 s and gain statistics (Fig. 6.11)."""
    dist = np.linalg.norm(d["ee"] - d["via_point"], axis=-1)
    i = int(round(d["via_time"] / task.spec.dt))
    out = {
        "waypoint_error_m": float(dist[i]),
        "waypoint_min_distance_m": float(dist.min()),
    }
    return out | _gain_statistics(d, d["via_time"] + 0.05, "via")


def door_metrics(task: ArmTask, d: dict) -> dict:
    """Door angle ``psi_N`` [rad] against ``psi_max`` and the learned gains (6.7.1)."""
    psi_n = float(d["qpos"][-1, task.n_joints])
    mean_gain = d["kp"].mean(0)
    return {
        "door_angle_rad": psi_n,
        "door_opened": bool(psi_n >= d["psi_max"]),
        "mean_gain": _per_joint(d, mean_gain),
        "mean_gain_over_initial": float(mean_gain.mean() / task.init_gains.mean()),
    }


def arm3_waypoints(
    settings: ArmSettings = ArmSettings(),
    q_start: Sequence[float] = (0.0, 0.3, 2.0),
    q_goal: Sequence[float] = (-0.6, 0.8, 1.4),
    via_times: tuple[float, float, float] = (0.4, 0.8, 1.2),
    via_angles: tuple[float, float, float] = (-0.2, 0.4, 1.5),
    init_gain: float = 6.0,
    k_min: float = 1.0,
    k_max: float = 30.0,
    w_int: float = 2000.0,
    control_weight: float | None = None,
) -> ArmTask:
    """3-DOF Phantom-like arm through joint-space way-points (thesis 6.6.1).

    Joint ``j`` (SR, SFE, EB) must be at ``via_angles[j]`` at ``via_times[j]``.
    """
    idx = [_step(settings, t) for t in via_times]
    N = settings.dmp_config(3).n_steps
    via = jnp.asarray(via_angles, float)

    def subgoal(sim):
        c = jnp.zeros(N, sim.qpos.dtype)
        for j, i in enumerate(idx):  # delta(t - t_j) |q_j(t) - G_j|
            c = c.at[i].add(jnp.abs(sim.qpos[i, j] - via[j]))
        return c

    info = {"via_times": np.asarray(via_times), "via_angles": np.asarray(via_angles)}
    task = ArmTask(
        "arm3_waypoints",
        settings,
        "phantom3.xml",
        q_start,
        q_goal,
        init_gain,
        k_min,
        k_max,
        _waypoint_cost(N, settings.dt, w_int, subgoal),
        control_weight=control_weight,
        info=info,
        metrics_fn=arm3_metrics,
    )
    task.subgoal, task.w_int = subgoal, w_int  # C(t) and its weight, for Brax
    return task


def arm6_waypoint(
    settings: ArmSettings = ArmSettings(duration=1.0),
    q_start: Sequence[float] = (-0.2, 0.6, 0.0, -0.6, 0.0, 0.8),
    q_goal: Sequence[float] = (1.0, 1.5, 0.0, -0.9, 0.0, 1.2),
    via: tuple[float, float, float] = (0.7, 0.3, 0.1),
    via_time: float = 0.5,
    init_gains: float | Sequence[float] = (60.0, 60.0, 60.0, 60.0, 25.0, 6.0),
    k_min: float | Sequence[float] = (6.0, 6.0, 6.0, 6.0, 2.5, 0.6),
    k_max: float | Sequence[float] = (300.0, 300.0, 300.0, 300.0, 125.0, 30.0),
    w_int: float = 2000.0,
    control_weight: float | None = None,
) -> ArmTask:
    """6-DOF KUKA-like arm, end effector through ``via`` at 0.5 s (6.6.2, eq. 6.39).

    The min-jerk reference from ``q_start`` to ``q_goal`` passes ~0.2 m from
    the way-point at 0.5 s; gain bounds are a tenth and five times the
    initial gains.
    """
    i = _step(settings, via_time)
    N = settings.dmp_config(6).n_steps
    target = jnp.asarray(via, float)

    def subgoal(sim):
        err = jnp.sqrt(jnp.sum((sim.ee[i] - target) ** 2))  # |x - [0.7 0.3 0.1]|
        return jnp.zeros(N, sim.ee.dtype).at[i].set(err)

    info = {"via_time": via_time, "via_point": np.asarray(via)}
    task = ArmTask(
        "arm6_waypoint",
        settings,
        "kuka6.xml",
        q_start,
        q_goal,
        init_gains,
        k_min,
        k_max,
        _waypoint_cost(N, settings.dt, w_int, subgoal),
        control_weight=control_weight,
        info=info,
        metrics_fn=arm6_metrics,
    )
    task.subgoal, task.w_int = subgoal, w_int  # C(t) and its weight, for Brax
    return task


DOOR_DEFAULT_GAINS = (300.0, 300.0, 150.0, 150.0, 50.0, 50.0, 50.0)


def door(
    settings: ArmSettings = ArmSettings(),
    q_start: Sequence[float] = (0.0, 0.0, 0.0, 1.5708, 0.0, 0.0, 0.0),
    q_goal: Sequence[float] = (0.8, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0),
    default_gains: Sequence[float] = DOOR_DEFAULT_GAINS,
    gain_fraction: float = 0.1,
    k_min: float = 5.0,
    psi_max: float = 0.3,
    w_door: float = 1e4,
    control_weight: float | None = None,
) -> ArmTask:
    """7-DOF arm pushing open a door with friction (thesis 6.7.1).

    Gains start at ``gain_fraction`` of ``default_gains`` (at least ``k_min``)
    and may rise to the defaults.
    """
    J = 7
    N = settings.dmp_config(J).n_steps
    default = _validate.vector("default_gains", default_gains, J, "joint")
    init = np.maximum(gain_fraction * default, k_min)

    def cost(sim: ArmSim):
        q = jnp.sum(sim.kp, axis=-1) / N  # q_t = 1/N sum_i K_P^i
        psi_n = sim.qpos[-1, J]  # door hinge angle at t_N
        phi = w_door * (psi_max - jnp.minimum(psi_n, psi_max))  # 1e4 (psi_max - psi_N)
        return q, phi

    return ArmTask(
        "door",
        settings,
        "door7.xml",
        q_start,
        q_goal,
        init,
        k_min,
        default,
        cost,
        extra_qpos=(0.0,),
        control_weight=control_weight,
        info={"psi_max": psi_max},
        metrics_fn=door_metrics,
    )


def door_angle(task: ArmTask, theta) -> np.ndarray:
    """Door hinge angle ``psi: [N + 1]`` of the noiseless rollout of ``theta``."""
    sim, _ = task.simulate(theta)
    return np.asarray(sim.qpos[:, task.n_joints])


ARM_TASKS = {
    "arm3_waypoints": arm3_waypoints,
    "arm6_waypoint": arm6_waypoint,
    "door": door,
}


def make_arm_task(factory, **kw) -> ArmTask:
    """Build a task from flat config keys (settings fields are picked out)."""
    kw.pop("pi2", None)  # PI2 settings live next to the task; not for the task
    fields = {f.name for f in dataclasses.fields(ArmSettings)}
    default = _default_settings(factory)
    given = {k: kw.pop(k) for k in list(kw) if k in fields}
    given = _validate.settings(ArmSettings, given, factory.__name__)
    return factory(dataclasses.replace(default, **given), **kw)


def _default_settings(factory) -> ArmSettings:
    return inspect.signature(factory).parameters["settings"].default
