"""A generic episodic task built from DMPs and a cost written in JAX.

``DMPTask(cfg, y0, goal, cost_fn, control_weight)`` turns ``D`` discrete DMPs
(one per DOF) and a cost ``cost_fn(traj: DMPTrajectory) -> (q [N], phi [])``
into an :class:`pijax.task.EpisodicTask`; the control cost
``1/2 R_d theta^T theta`` per step is declared by ``control_weight: [D]``.
Initial parameters are the minimum-jerk fit (plus ``init_noise`` per run).

The basis ``g_t`` of a DMP is a constant of the task (open-loop phase), so a
DMP task also offers the fast-path capability of :class:`pijax.task.ForcingTask`:
``constant_basis`` and ``rollout_forcing``.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from pijax import _validate, dmp
from pijax.task import RolloutResult, TaskSpec


class DMPTask:
    """An episodic task over ``D`` DMPs from ``y0`` to ``goal``.

    Args:
        cfg: static DMP settings (``cfg.n_dof`` must match ``y0``).
        y0, goal: ``[D]`` start and goal positions.
        cost_fn: ``traj -> (q [N], phi [])`` state and terminal costs, in JAX,
            of one noiseless :class:`pijax.dmp.DMPTrajectory` (``traj.y``:
            ``[N + 1, D]``; ``q[i]`` is the cost of step ``i``, at time ``i
            dt``, whose state is ``y[i]``: charge the end state ``y[N]`` in
            ``phi``). The running cost is summed as given (not times ``dt``).
        control_weight: ``R: [D]`` control-cost weights, one per DOF (a
            list; write ``[r] * D`` for one weight on every DOF).
        name: registry / report name.
        init_noise: std of the per-run perturbation of the min-jerk weights.
        info: extra entries for ``describe`` (e.g. via-points for plots).
        plot_kind: which trajectory plot the runner draws.
        describe_fn: ``traj -> dict`` of extra arrays for ``describe``.
        metrics_fn: ``traj -> dict`` of the task's numbers for ``metrics``.

    Raises:
        ValueError: in one line, before any compilation: ``y0``, ``goal`` or
            ``control_weight`` not ``[D]``, or ``cost_fn`` not returning
            ``(q [N], phi [])`` (checked with :func:`jax.eval_shape`).

    Example:
        >>> cfg = pijax.DMPConfig(n_dof=2, n_basis=10)
        >>> def cost(traj):  # via-point at step 30, small accelerations
        ...     q = 0.5 * jnp.sum(traj.ydd[1:] ** 2, axis=-1)
        ...     q = q.at[30].add(1e4 * jnp.sum((traj.y[30] - 0.5) ** 2))
        ...     return q, jnp.zeros(())
        >>> task = pijax.DMPTask(cfg, [0.0, 0.0], [1.0, 1.0], cost, [1e-4] * 2)
    """

    def __init__(
        self,
        cfg: dmp.DMPConfig,
        y0,
        goal,
        cost_fn,
        control_weight,
        *,
        name: str = "dmp_task",
        init_noise: float = 0.0,
        info: dict[str, Any] | None = None,
        plot_kind: str = "dmp",
        describe_fn=None,
        metrics_fn=None,
    ):
        self.name = name
        self.plot_kind = plot_kind
        self.dmp = cfg
        d = (cfg.n_dof,)
        for arg, value in (("y0", y0), ("goal", goal)):
            _validate.shape("DMPTask", arg, np.asarray(value), d, "one per DOF")
        _validate.shape(
            "DMPTask",
            "control_weight",
            np.asarray(control_weight),
            d,
            f"R_d, one per DOF; [r] * {cfg.n_dof} for the same on every DOF",
        )
        self.y0 = jnp.asarray(y0, float)
        self.goal = jnp.asarray(goal, float)
        self.spec = TaskSpec(cfg.n_steps, cfg.n_dof, cfg.n_basis, cfg.dt)
        self.control_weight = jnp.asarray(control_weight, float)
        self.activation = jnp.broadcast_to(
            dmp.activations(cfg)[:, None, :], (cfg.n_steps, cfg.n_dof, cfg.n_basis)
        )
        # g_t [N, D, B]; not offered by a subclass that changes ``rollout`` only
        overridden = type(self).rollout is not DMPTask.rollout
        same_forcing = type(self).rollout_forcing is DMPTask.rollout_forcing
        self.constant_basis = (
            None
            if overridden and same_forcing
            else dmp.basis_vectors(cfg, self.y0, self.goal)
        )
        self.cost_fn = cost_fn
        self._check_cost()
        # pijax.task.check_task need not trace the rollout again
        self.rollout_checked = type(self).rollout is DMPTask.rollout
        self.describe_fn = describe_fn
        self.metrics_fn = metrics_fn
        self._metrics = jax.jit(lambda th: metrics_fn(self.trajectory(th)))
        self.init_noise = float(init_noise)
        self.info = dict(info or {})
        demo = dmp.min_jerk(
            np.asarray(self.y0), np.asarray(self.goal), cfg.duration, cfg.dt
        )
        self.theta_min_jerk = dmp.fit(cfg, demo)

    def _check_cost(self) -> None:
        """Trace ``cost_fn`` once on an abstract trajectory (no compilation)."""
        n = self.spec.n_steps
        theta = jax.ShapeDtypeStruct((n,) + self.spec.theta_shape, self.y0.dtype)
        try:
            out = jax.eval_shape(lambda th: self.cost_fn(self.trajectory(th)), theta)
        except Exception as e:  # the user's cost: say which call and shapes
            first = (str(e).splitlines() or [""])[0]
            raise ValueError(
                f"DMPTask: cost_fn(traj) failed on a trajectory with y [{n + 1}, "
                f"{self.spec.n_dof}], f [{n}, {self.spec.n_dof}]: "
                f"{type(e).__name__}: {first}"
            ) from e
        if not (isinstance(out, tuple | list) and len(out) == 2):
            raise ValueError(
                "DMPTask: cost_fn(traj) must return a pair (q [N], phi []), got "
                f"{type(out).__name__}"
            )
        where = "DMPTask: cost_fn(traj)"
        _validate.shape(where, "q", out[0], (n,), "the state cost of each step")
        _validate.shape(where, "phi", out[1], (), "the terminal cost")

    def initial_theta(self, key: jax.Array) -> jax.Array:
        """Initial parameters ``[D, B]`` of one run: the minimum-jerk fit plus
        ``init_noise`` times a standard normal draw from ``key``."""
        noise = jax.random.normal(
            key, self.theta_min_jerk.shape, self.theta_min_jerk.dtype
        )
        return self.theta_min_jerk + self.init_noise * noise

    def trajectory(self, theta_t: jax.Array) -> dmp.DMPTrajectory:
        """The DMPs' motion for parameters ``theta: [D, B]`` or time-varying
        ``theta_t: [N, D, B]`` (positions ``y: [N + 1, D]``, velocities,
        accelerations, forcing ``f: [N, D]``, basis ``[N, D, B]``)."""
        return dmp.rollout(self.dmp, self.y0, self.goal, theta_t)

    def rollout(self, theta_t: jax.Array) -> RolloutResult:
        """One episode with parameters ``theta_t: [N, D, B]``: ``cost_fn``'s
        ``q: [N]`` and ``phi: []`` of :meth:`trajectory`, and the basis ``g_t:
        [N, D, B]`` (the control cost is the learner's, from
        ``control_weight``)."""
        traj = self.trajectory(theta_t)
        q, phi = self.cost_fn(traj)
        return RolloutResult(q=q, phi=phi, basis=traj.basis)

    def rollout_forcing(self, forcing: jax.Array) -> RolloutResult:
        """The rollout driven by ``forcing = g_t^T theta_t``, ``[N, D]``."""
        traj = dmp.rollout_forcing(self.dmp, self.y0, self.goal, forcing)
        q, phi = self.cost_fn(traj)
        return RolloutResult(q=q, phi=phi, basis=None)

    def describe(self, theta: jax.Array) -> dict[str, Any]:
        """NumPy arrays of the noiseless motion of ``theta: [D, B]`` for plots:
        ``t: [N + 1]``, ``y``, ``yd: [N + 1, D]``, ``info`` and ``describe_fn``'s."""
        traj = self.trajectory(theta)
        t = np.arange(self.spec.n_steps + 1) * self.spec.dt
        out = {"t": t, "y": np.asarray(traj.y), "yd": np.asarray(traj.yd)}
        out.update(self.info)
        if self.describe_fn is not None:
            out.update({k: np.asarray(v) for k, v in self.describe_fn(traj).items()})
        return out

    def metrics(self, theta: jax.Array) -> dict[str, Any]:
        """``metrics_fn`` of the noiseless rollout of ``theta`` (empty without one)."""
        if self.metrics_fn is None:
            return {}
        return {k: np.asarray(v).tolist() for k, v in self._metrics(theta).items()}
