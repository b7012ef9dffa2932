"""A rhythmic task: a 2-DOF periodic movement through a via-point once per cycle.

The policy is a 2-DOF rhythmic DMP (thesis eqs 6.4-6.6,
:func:`pijax.dmp.rhythmic_rollout`) imitating a circle of radius 0.5 about the
origin, ``y(t) = 0.5 (cos 2 pi t, sin 2 pi t)`` (period 1 s), fitted with
:func:`pijax.rhythmic.fit`. The movement starts from rest at ``y(0)`` and runs
for ``n_cycles`` periods. Costs (not from the thesis, chosen here; all are
config keys of ``configs/task/rhythmic_viapoint.yaml``):

* via-point: ``w_via |y(c T + t_via) - G|^2`` for every cycle ``c``, charged at
  the step whose control produces that state; ``G = (0, 0.8)`` at ``t_via =
  0.25 s`` (the circle passes ``(0, 0.5)`` then: it must stretch upwards);
* acceleration: ``q_t = 1/2 w_acc |ydd_t|^2`` per step;
* control cost ``1/2 R |theta_t,d|^2`` per DOF and step (Table 6.1), small.

The forcing amplitude ``r`` is ``alpha_z beta_z``, which puts the weights in
position units (as the ``ijspeert2013`` discrete form does), so PI2's default
exploration (0.1) has the scale of the movement.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from pijax import _validate, dmp, rhythmic
from pijax.task import RolloutResult, TaskSpec

MAX_STEPS = 10**6  # time steps of one roll-out (a longer one is a typo)


@dataclasses.dataclass(frozen=True)
class RhythmicTaskSettings:
    """Static settings of :func:`rhythmic_viapoint` (all config keys)."""

    period: float = 1.0
    n_cycles: int = 3
    dt: float = 0.01
    n_basis: int = 10
    alpha_z: float = 25.0
    beta_z: float = 6.25
    width: float = 2.5
    radius: float = 0.5
    via: tuple[float, float] = (0.0, 0.8)
    via_time: float = 0.25
    w_via: float = 1.0e4
    w_acc: float = 1.0e-3
    control_weight: float = 1.0e-2
    init_noise: float = 0.02

    def __post_init__(self):
        if self.n_cycles < 1:
            raise ValueError(f"n_cycles must be >= 1, got {self.n_cycles}")
        for key in ("period", "dt"):
            if not (math.isfinite(getattr(self, key)) and getattr(self, key) > 0):
                raise ValueError(
                    f"{key} must be finite and > 0, got {getattr(self, key)}"
                )
        steps = self.n_cycles * self.period / self.dt
        if not 1 <= steps <= MAX_STEPS:  # before the phase tables are allocated
            raise ValueError(
                f"n_cycles x period / dt = {steps:.3g} steps; must be in [1, "
                f"{MAX_STEPS:.0e}] (lower period or n_cycles, or raise dt)"
            )
        if not 0 <= self.via_time < self.period:
            raise ValueError(
                f"via_time must be in [0, period = {self.period}), got {self.via_time}"
            )
        if len(self.via) != 2:
            raise ValueError(f"via must be a 2-D point, got {self.via}")
        for key in ("w_via", "w_acc", "control_weight", "init_noise"):
            if getattr(self, key) < 0:
                raise ValueError(f"{key} must be >= 0, got {getattr(self, key)}")


class RhythmicTask:
    """An :class:`pijax.task.EpisodicTask` over a 2-DOF rhythmic DMP."""

    plot_kind = "planar_arm"  # the (y1, y2) path; strobes are radii from the anchor

    def __init__(self, settings: RhythmicTaskSettings, name: str = "rhythmic_viapoint"):
        s = settings
        self.name = name
        self.settings = s
        self.dmp = dmp.RhythmicDMPConfig(
            n_dof=2,
            n_basis=s.n_basis,
            period=s.period,
            duration=s.n_cycles * s.period,
            dt=s.dt,
            alpha_z=s.alpha_z,
            beta_z=s.beta_z,
            width=s.width,
        )
        P = rhythmic.steps_per_period(self.dmp)  # validates period / dt
        n = self.dmp.n_steps
        self.spec = TaskSpec(n, 2, s.n_basis, s.dt)
        self.amplitude = s.alpha_z * s.beta_z
        t = np.arange(P) * s.dt
        w = 2 * np.pi / s.period
        self.demo = s.radius * np.stack([np.cos(w * t), np.sin(w * t)], axis=1)
        theta, anchor = rhythmic.fit(self.dmp, self.demo, amplitude=self.amplitude)
        self.theta_demo, self.anchor = theta, anchor
        self.y0 = jnp.asarray(self.demo[0])
        self.control_weight = jnp.full((2,), float(s.control_weight))
        phi = jnp.arange(n) * s.dt / self.dmp.tau
        psi = rhythmic.kernel_basis(self.dmp, phi)  # [N, B], time-averaging weights
        self.activation = jnp.broadcast_to(psi[:, None, :], (n, 2, s.n_basis))
        via_idx = [
            int(round((c * s.period + s.via_time) / s.dt)) for c in range(s.n_cycles)
        ]
        # state y[i] is produced by the control of step i - 1 (y[0] by none)
        self.via_steps = np.array([max(i - 1, 0) for i in via_idx])
        self.via_states = np.array(via_idx)
        self.via = jnp.asarray(s.via, float)

    def initial_theta(self, key: jax.Array) -> jax.Array:
        noise = jax.random.normal(key, self.theta_demo.shape, self.theta_demo.dtype)
        return self.theta_demo + self.settings.init_noise * noise

    def trajectory(self, theta_t: jax.Array) -> dmp.RhythmicTrajectory:
        return dmp.rhythmic_rollout(
            self.dmp, self.y0, self.anchor, theta_t, amplitude=self.amplitude
        )

    def costs(self, traj: dmp.RhythmicTrajectory):
        """``(q [N], phi [])``: acceleration and via-point costs (module doc)."""
        s = self.settings
        q = 0.5 * s.w_acc * jnp.sum(traj.ydd[:-1] ** 2, axis=-1)
        miss = jnp.sum((traj.y[self.via_states] - self.via) ** 2, axis=-1)
        q = q.at[self.via_steps].add(s.w_via * miss)
        return q, jnp.zeros((), q.dtype)

    def rollout(self, theta_t: jax.Array) -> RolloutResult:
        traj = self.trajectory(theta_t)
        q, phi = self.costs(traj)
        return RolloutResult(q=q, phi=phi, basis=traj.basis)

    def metrics(self, theta: jax.Array) -> dict[str, Any]:
        """The task's own numbers of the noiseless motion of ``theta: [D, B]``.

        ``via_miss_m`` per cycle (distance from ``G`` at ``c T + t_via``), its
        worst value, and ``cycle_closure`` = ``|y(N) - y(N - P)|``: how far the
        last cycle is from closing on itself (0 on a limit cycle).
        """
        theta_t = jnp.broadcast_to(theta, (self.spec.n_steps,) + theta.shape)
        y = np.asarray(self.trajectory(theta_t).y)
        miss = np.linalg.norm(y[self.via_states] - np.asarray(self.via), axis=1)
        period_steps = rhythmic.steps_per_period(self.dmp)
        closure = float(np.linalg.norm(y[-1] - y[-1 - period_steps]))
        return {
            "via_miss_m": miss.tolist(),
            "via_miss_max_m": float(miss.max()),
            "cycle_closure": closure,
        }

    def describe(self, theta: jax.Array) -> dict[str, Any]:
        traj = self.trajectory(theta)
        y = np.asarray(traj.y)
        anchor = np.broadcast_to(np.asarray(self.anchor), y.shape)
        return {
            "t": np.arange(self.spec.n_steps + 1) * self.spec.dt,
            "y": y,
            "yd": np.asarray(traj.yd),
            "points": np.stack([anchor, y], axis=1),  # [T, 2, 2] for planar_arm
            "via": np.asarray(self.via),
            "via_states": self.via_states,
            "via_miss": np.linalg.norm(
                y[self.via_states] - np.asarray(self.via), axis=1
            ),
        }


def rhythmic_viapoint(**kw) -> RhythmicTask:
    """Build the task from config keys (see :class:`RhythmicTaskSettings`)."""
    kw = _validate.settings(RhythmicTaskSettings, kw, "rhythmic_viapoint")
    return RhythmicTask(RhythmicTaskSettings(**kw))
