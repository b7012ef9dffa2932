"""The thesis's kinematic DMP tasks (section 6.4): reach, 1-DOF and N-DOF via-point.

The thesis leaves the time step, the DMP's time constants, its form and the
scale of ``theta`` unstated. Two named presets fix them (``task.preset``,
:data:`PRESETS`); any single constant can still be overridden by its key.

``lab2010`` (the default): the constants of the CLMC lab's code that the
thesis's experiments come from -- the PI2 Matlab tutorial
(``runPI2Learning.m``, ``viapoint.m``, Schaal 2010) and its DMP ``dcp.m``
(Schaal, Ijspeert, Hoffmann 2007):

* ``dt = 0.01`` s (``runPI2Learning.m``: "the integration time step is set
  fixed to 10 milli seconds"). The lab's ``dcp.m`` integrates with explicit
  Euler (position from the old velocity); pijax keeps its one DMP integrator,
  semi-implicit Euler (:mod:`pijax.dmp`: velocity first, then position), for
  every DMP task. Measured effect (exact optima of the noiseless costs, issue
  29, ``control_dt`` on): explicit Euler lowers the optima by 18 % on the
  reach (4439 against 5382), 12 % on the 1-DOF via-point (1.140e5 against
  1.297e5) and 6 % at 10 DOF (8493 against 9016), and moves neither the
  via-point passage (y(300 ms) 0.2529 against 0.2533) nor the reach's end
  point by more than 0.01 (0.920 against 0.910); the gaps to the thesis's
  numbers that remain (results/summary.md) are larger than this;
* ``alpha_z = 25``, ``beta_z = alpha_z / 4``, ``alpha_x = alpha_z / 3``
  (``dcp.m`` ``init``: "chosen for critical damping");
* time constant ``tau = 1`` s for the 0.5 s movement (``dcp.m`` ``run``:
  ``tau = 0.5 / duration`` multiplies the derivatives, "relative to 0.5 seconds
  nominal movement time"; in pijax's eq. 6.1 convention, ``tau z' = ...``, that
  is ``time_constant = duration / 0.5``). The phase ends at
  ``x(0.5 s) = exp(-25/6) = 0.016``;
* 10 kernels with centres ``c_i = exp(-alpha_x t_i)``, ``t_i`` equally spaced
  over the movement, widths ``h_i = 1 / (0.55 (c_{i+1} - c_i))^2`` (``dcp.m``
  ``init``); basis ``g_t = psi x / sum psi`` times the amplitude scale
  (``dcp.m`` ``run``, 4th output);
* costs summed over the time steps (``runPI2Learning.m``, ``viapoint.m``;
  thesis Table 6.1: "dt was absorbed as a constant multiplier in the cost
  terms"), the parameter cost ``theta^T R theta`` weighted by ``dt``
  (``control_dt``; ``R = 10000 dt = 100`` for eq. 6.28), the acceleration and
  point costs (via-point, ``phi``) not. The lab's ``viapoint.m`` and Table
  6.1 state no ``dt`` on the parameter cost (Table 6.1 says only that ``dt``
  "was absorbed as a constant multiplier in the cost terms"); pijax keeps it
  because of what it measures (exact optima of the noiseless costs): with
  ``control_dt`` the 1-DOF via-point optimum passes ``y(300 ms) = 0.253``
  (thesis 6.4.2: every algorithm passes through ``G = 0.25``; without it
  0.324, 30 % of the way from G to the initial motion, and the optimum is
  2.9e6 against 1.3e5), and the N-DOF optima are 9016 / 1634 at 10 / 50 DOF,
  the thesis's PI2 results 15700 / 2800 being 1.7x those (without it 9845 at
  10 DOF);
* the reach's end point: eq. 6.28 charges ``1e5 (g - y_N)^2`` against the
  acceleration and parameter costs, and under these constants its exact
  optimum stops at ``y_N = 0.910`` (0.903 without ``control_dt``), not at
  ``g = 1``: the learned reaches' 0.92 (results/fig6_1) is that optimum, not
  a failure to learn;
* DMP form ``ijspeert2013`` (see :mod:`pijax.dmp`), not ``dcp.m``'s own
  (``thesis``): measured with the lab's time constants, the ``thesis`` form's
  minimum-jerk weights are ~500, the ``5000 theta^T theta`` of eq. 6.28 makes
  the reach's initial cost 2e11 (Fig. 6.1c: ~3e6) and moves the via-point
  optimum to ``y(300 ms) = 0.89`` (the parameter cost dominates). With the
  modified form the weights are O(1) and both statements of the thesis hold;
* eq. 6.31 normalised by the DOF count ``d`` (``weight_norm="dof"``) rather
  than by ``sum_i (d + 1 - i)`` as printed: the thesis's PI2 costs fall as
  ``d^-1.1`` over 2/10/50 DOF, the exact optima of the printed normalisation as
  ``d^-2``.

The lab's code also integrates every roll-out for twice the duration (noise
only during the movement) and weights PI2's time averaging by ``N - i`` over
the movement and 1 after it; the thesis's costs (eqs 6.28-6.33) stop at
``t_N``, so pijax's roll-outs stop there, and PI2 weights by ``N - i``
(eq. 6.25) over the movement.

``pijax2026``: the earlier, well-conditioned scaling (``tau = duration``,
``alpha_x = 4``, parameter cost per step without ``dt``, eq. 6.31 normalised by
``sum_i (d + 1 - i)``): the reach cost is then almost ``5e5 |theta|^2``
(Hessian condition number 1.1).

Both: per-run perturbation of the minimum-jerk weights, std 0.1 (thesis
"N(0, 0.1)").

Costs (``theta`` per DOF; ``R`` is the control-cost weight of Table 6.1;
``s = dt`` with ``control_dt``, else 1):

* ``reach_1dof`` (eq. 6.28): ``q_t = 0.5 f_t^2``, ``R = 10000 s``
  (``5000 theta^T theta``), ``phi = 10000 (yd_N^2 + 10 (g - y_N)^2)``.
* ``viapoint_1dof`` (eq. 6.29): as reach but with ``phi = 0`` and
  ``1e8 (G - y_300ms)^2`` added at 300 ms, ``G = 0.25``.
* ``viapoint_ndof`` (eqs 6.30-6.33): weights ``w_i = d + 1 - i``, ``W = d``
  (``weight_norm="dof"``) or ``sum w``; ``q_t = sum_i w_i 0.1 f_i^2 / W +
  1e8 |(0.5, 0.5) - p_300ms|^2``, ``R_i = s w_i / W`` (``0.5 theta_i^T
  theta_i`` weighted), ``phi = 0``; links of length ``1/d``; goals: equal
  joint angles forming the arc whose end effector touches the y axis.

``f_t`` is the forcing term ``g_t^T theta_t`` of eq. 6.2 (the thesis's symbol).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from pijax import dmp, dmp_task

WEIGHT_NORMS = ("dof", "sum")


@dataclasses.dataclass(frozen=True)
class DMPTaskSettings:
    """Settings shared by the kinematic tasks (all static).

    Every field but ``preset`` defaults to ``None``: "the preset's value"
    (:data:`PRESETS`). ``time_constant`` ``None`` in a preset means
    ``duration`` (``pijax2026``); ``lab2010`` gives ``duration / 0.5``.

    Attributes:
        preset: ``"lab2010"`` or ``"pijax2026"`` (see module doc).
        duration, dt, n_basis, alpha_z, beta_z, alpha_x, time_constant,
            formulation: DMP constants (:class:`pijax.dmp.DMPConfig`).
        init_noise: std of the per-run perturbation of the min-jerk weights.
        control_dt: weight the parameter cost ``theta^T R theta`` by ``dt``.
        weight_norm: eq. 6.31's normaliser, ``"dof"`` or ``"sum"``.
    """

    preset: str = "lab2010"
    duration: float | None = None
    dt: float | None = None
    n_basis: int | None = None
    alpha_z: float | None = None
    beta_z: float | None = None
    alpha_x: float | None = None
    time_constant: float | None = None
    formulation: str | None = None
    init_noise: float | None = None
    control_dt: bool | None = None
    weight_norm: str | None = None

    def __post_init__(self):
        if self.preset not in PRESETS:
            raise ValueError(
                f"unknown task preset {self.preset!r}; valid: {', '.join(PRESETS)}"
            )
        base = PRESETS[self.preset]
        for k, v in base.items():
            if getattr(self, k) is None:
                object.__setattr__(self, k, v)
        for key in _POSITIVE:  # before any arithmetic on them
            v = getattr(self, key)
            if v is None and key == "time_constant":
                continue
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise ValueError(f"task.{key} must be a number > 0, got {v!r}")
            if not math.isfinite(v) or v <= 0:
                raise ValueError(f"task.{key} must be finite and > 0, got {v!r}")
            if key == "n_basis" and v != int(v):
                raise ValueError(f"task.n_basis must be an integer >= 1, got {v!r}")
            # numbers as Python floats (a big int would reach jit as int32)
            object.__setattr__(self, key, int(v) if key == "n_basis" else float(v))
        if not isinstance(self.init_noise, int | float) or not (
            math.isfinite(self.init_noise) and self.init_noise >= 0
        ):
            raise ValueError(f"task.init_noise must be >= 0, got {self.init_noise!r}")
        if not isinstance(self.control_dt, bool):
            raise ValueError(
                f"task.control_dt must be true or false, got {self.control_dt!r}"
            )
        if self.time_constant is None and self.preset == "lab2010":
            object.__setattr__(self, "time_constant", self.duration / 0.5)
        if self.weight_norm not in WEIGHT_NORMS:
            raise ValueError(
                f"weight_norm must be one of {', '.join(WEIGHT_NORMS)}, "
                f"got {self.weight_norm!r}"
            )

    @property
    def control_scale(self) -> float:
        """Multiplier of the parameter cost (``dt`` or 1)."""
        return float(self.dt) if self.control_dt else 1.0

    def dmp_config(self, n_dof: int) -> dmp.DMPConfig:
        return dmp.config_from(self, n_dof)


_COMMON = {
    "duration": 0.5,  # s, thesis 6.4.1
    "dt": 0.01,  # s, runPI2Learning.m
    "n_basis": 10,  # thesis 6.4.1
    "alpha_z": 25.0,  # dcp.m
    "beta_z": 6.25,  # dcp.m: alpha_z / 4
    "formulation": "ijspeert2013",
    "init_noise": 0.1,  # thesis 6.4.1, N(0, 0.1)
}
# Named presets (module doc): the constants each fixes.
PRESETS: dict[str, dict[str, Any]] = {
    "lab2010": {
        **_COMMON,
        "alpha_x": 25.0 / 3.0,  # dcp.m: alpha_z / 3
        "time_constant": None,  # duration / 0.5 (dcp.m: tau = 0.5 / duration)
        "control_dt": True,
        "weight_norm": "dof",
    },
    "pijax2026": {
        **_COMMON,
        "alpha_x": 4.0,
        "time_constant": None,  # = duration
        "control_dt": False,
        "weight_norm": "sum",
    },
}


# Numeric settings that must be finite and > 0 (validated before any arithmetic).
_POSITIVE = (
    "duration",
    "dt",
    "n_basis",
    "alpha_z",
    "beta_z",
    "alpha_x",
    "time_constant",
)

LAB2010 = DMPTaskSettings(preset="lab2010")
PIJAX2026 = DMPTaskSettings(preset="pijax2026")


class DMPTask(dmp_task.DMPTask):
    """A kinematic task built from :class:`DMPTaskSettings` (see
    :class:`pijax.dmp_task.DMPTask`); keeps the settings for reports."""

    def __init__(
        self,
        name: str,
        settings: DMPTaskSettings,
        y0,
        goal,
        control_weight,
        cost_fn,
        info: dict[str, Any] | None = None,
        plot_kind: str = "dmp",
        describe_fn=None,
        metrics_fn=None,
    ):
        self.settings = settings
        super().__init__(
            settings.dmp_config(len(np.atleast_1d(y0))),
            y0,
            goal,
            cost_fn,
            control_weight,
            name=name,
            init_noise=settings.init_noise,
            info=info,
            plot_kind=plot_kind,
            describe_fn=describe_fn,
            metrics_fn=metrics_fn,
        )


def _step_index(settings: DMPTaskSettings, time_s: float) -> int:
    idx = int(round(time_s / settings.dt))
    n = int(round(settings.duration / settings.dt))
    if not 0 <= idx <= n:
        raise ValueError(
            f"via-point time {time_s} s outside the movement [0, {settings.duration}]"
        )
    return idx


def reach_1dof(
    settings: DMPTaskSettings = DMPTaskSettings(), goal: float = 1.0
) -> DMPTask:
    """1-DOF reaching task, eq. 6.28 (y0 = 0, g = 1, 0.5 s, 10 basis functions)."""

    s = settings.control_scale

    def cost(traj):
        q = 0.5 * traj.f[:, 0] ** 2
        phi = 10000.0 * (traj.yd[-1, 0] ** 2 + 10.0 * (goal - traj.y[-1, 0]) ** 2)
        return q, phi

    return DMPTask(
        "reach_1dof",
        settings,
        [0.0],
        [goal],
        [10000.0 * s],
        cost,
        metrics_fn=reach_metrics(goal),
    )


def viapoint_1dof(
    settings: DMPTaskSettings = DMPTaskSettings(),
    via: float = 0.25,
    via_time: float = 0.3,
    goal: float = 1.0,
) -> DMPTask:
    """1-DOF via-point task, eq. 6.29 (G = 0.25 at 300 ms)."""
    idx = _step_index(settings, via_time)
    s = settings.control_scale

    def cost(traj):
        q = 0.5 * traj.f[:, 0] ** 2
        # the via-point term is charged at the step whose state is y(300 ms)
        q = q.at[min(idx, q.shape[0] - 1)].add(1e8 * (via - traj.y[idx, 0]) ** 2)
        return q, jnp.zeros((), q.dtype)

    info = {"via_time": via_time, "via": via}
    R = [10000.0 * s]
    return DMPTask(
        "viapoint_1dof",
        settings,
        [0.0],
        [goal],
        R,
        cost,
        info,
        metrics_fn=viapoint_1dof_metrics(settings, via, via_time, goal),
    )


def semicircle_angle(dof: int) -> float:
    """Equal joint angle ``a`` with ``sum_i cos(i a) = 0``, ``a in (0, 2 pi / dof)``.

    All joints at ``a`` bend the chain of ``dof`` links of length ``1/dof``
    into a circular arc whose end effector lies on the y axis (``a = pi/3`` for
    two links).
    """
    lo, hi = 1e-9, 2.0 * np.pi / (dof + 1)
    f = lambda a: np.sum(np.cos(np.arange(1, dof + 1) * a))
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def forward_kinematics(angles: jax.Array) -> jax.Array:
    """Joint positions ``[..., d + 1, 2]`` of a planar chain of ``d`` links of
    length ``1/d`` (eq. 6.30: the last row is the end effector)."""
    d = angles.shape[-1]
    absolute = jnp.cumsum(angles, axis=-1)
    steps = jnp.stack([jnp.cos(absolute), jnp.sin(absolute)], axis=-1) / d
    pts = jnp.cumsum(steps, axis=-2)
    zero = jnp.zeros(pts.shape[:-2] + (1, 2), pts.dtype)
    return jnp.concatenate([zero, pts], axis=-2)


def viapoint_ndof(
    settings: DMPTaskSettings = DMPTaskSettings(),
    dof: int = 10,
    via: tuple[float, float] = (0.5, 0.5),
    via_time: float = 0.3,
) -> DMPTask:
    """N-DOF planar via-point task, eqs 6.30-6.33."""
    if dof < 1:
        raise ValueError(f"dof must be >= 1, got {dof}")
    idx = _step_index(settings, via_time)
    w = jnp.arange(dof, 0, -1, dtype=float)  # d + 1 - i, i = 1..d
    norm = float(dof) if settings.weight_norm == "dof" else jnp.sum(w)
    w_norm = w / norm
    via_arr = jnp.asarray(via, float)

    def cost(traj):
        q = 0.1 * jnp.sum(w_norm * traj.f**2, axis=-1)  # eq. 6.31, acceleration part
        ee = forward_kinematics(traj.y[idx])[-1]  # eq. 6.30
        q = q.at[min(idx, q.shape[0] - 1)].add(
            1e8 * jnp.sum((via_arr - ee) ** 2)
        )  # 6.32
        return q, jnp.zeros((), q.dtype)  # eq. 6.33

    goal = np.full(dof, semicircle_angle(dof))
    info = {"via_time": via_time, "via": np.asarray(via)}
    return DMPTask(
        "viapoint_ndof",
        settings,
        np.zeros(dof),
        goal,
        w_norm * settings.control_scale,
        cost,
        info,
        plot_kind="planar_arm",
        describe_fn=lambda traj: {"points": forward_kinematics(traj.y)},
        metrics_fn=viapoint_ndof_metrics(settings, via, via_time),
    )


# ------------------------------------------------------- task metrics (metrics_fn)


def reach_metrics(goal: float):
    """``traj -> dict``: ``|g - y_N|`` and ``|yd_N|`` (eq. 6.28's terms)."""

    def metrics(traj):
        return {
            "final_position_error": jnp.abs(goal - traj.y[-1, 0]),
            "final_velocity": jnp.abs(traj.yd[-1, 0]),
        }

    return metrics


def viapoint_1dof_metrics(settings: DMPTaskSettings, via, via_time, goal):
    """``traj -> dict``: ``|y(via_time) - G|`` (eq. 6.29) and ``|g - y_N|``."""
    idx = _step_index(settings, via_time)

    def metrics(traj):
        return {
            "via_error": jnp.abs(traj.y[idx, 0] - via),
            "final_position_error": jnp.abs(goal - traj.y[-1, 0]),
        }

    return metrics


def viapoint_ndof_metrics(settings: DMPTaskSettings, via, via_time):
    """``traj -> dict``: how far the end effector passes from ``G`` (eq. 6.32).

    ``via_min_distance_m`` is the closest approach over the whole movement and
    ``via_closest_time_s`` when it happens; ``via_error_m`` the distance at
    ``via_time``, the instant eq. 6.32 charges.
    """
    idx = _step_index(settings, via_time)
    target = jnp.asarray(via, float)

    def metrics(traj):
        dist = jnp.linalg.norm(forward_kinematics(traj.y)[:, -1] - target, axis=-1)
        return {
            "via_error_m": dist[idx],
            "via_min_distance_m": jnp.min(dist),
            "via_closest_time_s": jnp.argmin(dist) * settings.dt,
        }

    return metrics
