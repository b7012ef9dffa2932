"""The episodic task interface shared by kinematic and physics (MJX / native) tasks.

A task exposes parameters ``theta: [D, B]`` (``D`` parameter blocks, e.g. one
DMP per DOF and, for gain-scheduling tasks, one gain schedule per joint;
``B`` basis functions each) and a **single-rollout** function

    rollout(theta_t: [N, D, B]) -> RolloutResult

that runs one episode with time-varying parameters ``theta + eps_t`` (thesis
Table 6.1). Learners never call it directly: :func:`batch_rollouts` is the one
named layer where rollouts are vmapped. A rollout may be pure JAX (kinematic,
MJX) or a ``jax.pure_callback`` into native MuJoCo; the learner cannot tell.

The immediate cost of Table 6.1 is ``r_t = q_t + 1/2 sum_d R_d |theta_t,d|^2``:
the task returns ``q`` (state cost, everything that depends on the rollout) and
the terminal cost ``phi``, and declares the control-cost weights ``R: [D]``
(isotropic per block, so ``M_t = g g^T / g^T g`` in eq. 6.23).

Optional capability (:class:`ForcingTask`): a task whose basis ``g_t`` does
not depend on the rollout (a DMP's open-loop phase) declares it as
``constant_basis: [N, D, B]`` and offers ``rollout_forcing(f: [N, D])``, the
same episode driven directly by the forcing ``f_t = g_t^T theta_t``. Learners
whose noise is held per basis (:class:`pijax.learner.HeldNoise`) then never
form ``[K, N, D, B]`` tensors (:func:`batch_rollouts_forcing`).
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple, Protocol, runtime_checkable

import jax
import jax.numpy as jnp


@dataclasses.dataclass(frozen=True)
class TaskSpec:
    """Static shapes of an episodic task: ``N`` steps, ``D`` blocks, ``B`` basis."""

    n_steps: int
    n_dof: int
    n_basis: int
    dt: float

    @property
    def theta_shape(self) -> tuple[int, int]:
        """``(D, B)``, the shape of ``theta``."""
        return (self.n_dof, self.n_basis)


class RolloutResult(NamedTuple):
    """What one rollout returns to a learner.

    Attributes:
        q: state cost per step ``[N]`` (``q_t`` of eq. 6.23, via-point terms
            included, control cost excluded).
        phi: terminal cost ``[]``.
        basis: basis vectors ``g_t`` ``[N, D, B]`` (eq. 6.11; the policy is
            ``a_t = g_t^T (theta + eps_t)``).
    """

    q: jax.Array
    phi: jax.Array
    basis: jax.Array


@runtime_checkable
class EpisodicTask(Protocol):
    """What every episodic task provides (kinematic or physics)."""

    name: str
    spec: TaskSpec
    control_weight: jax.Array  # R: [D]
    activation: jax.Array  # kernel activations used for time averaging: [N, D, B]
    plot_kind: str  # which plot the runner draws for ``describe``

    def initial_theta(self, key: jax.Array) -> jax.Array:
        """Initial parameters ``[D, B]`` of one run (with per-run noise)."""

    def rollout(self, theta_t: jax.Array) -> RolloutResult:
        """One episode with time-varying parameters ``[N, D, B]``."""

    def describe(self, theta: jax.Array) -> dict[str, Any]:
        """NumPy arrays for plots and reports of the noiseless motion of ``theta``."""

    def metrics(self, theta: jax.Array) -> dict[str, Any]:
        """The task's own numbers for the noiseless motion of ``theta: [D, B]``
        (way-point errors in the task's units, gain statistics, ...): floats,
        lists or dicts of them, written to ``metrics.json`` as ``task_metrics``."""


@runtime_checkable
class ForcingTask(Protocol):
    """The optional fast-path capability of an episodic task (module doc)."""

    constant_basis: jax.Array  # g_t: [N, D, B], the same for every rollout

    def rollout_forcing(self, forcing: jax.Array) -> RolloutResult:
        """``rollout(theta_t)`` for ``forcing = einsum("ndb,ndb->nd", g, theta_t)``.

        Returns the same ``q`` and ``phi``; ``basis`` may be ``None``.
        """


def check_task(task, where: str = "make_learner") -> None:
    """Refuse, in one line, a task whose arrays do not fit its ``spec``.

    Checks ``control_weight: [D]``, ``activation: [N, D, B]``,
    ``constant_basis: [N, D, B]`` (if any) and, by tracing ``rollout`` once
    with :func:`jax.eval_shape` (no compilation), that it returns ``q: [N]``,
    ``phi: []`` and ``basis: [N, D, B]``. A :class:`pijax.DMPTask` has checked
    its cost at construction; its rollout is not traced again.

    Raises:
        ValueError: "``where``: task.<name> must have shape [...], got ...".
    """
    from pijax import _validate

    spec = getattr(task, "spec", None)
    if not all(hasattr(spec, a) for a in ("n_steps", "n_dof", "n_basis")):
        raise ValueError(
            f"{where}: the task has no spec (a pijax.TaskSpec of n_steps, n_dof, "
            f"n_basis, dt); got {type(task).__name__}"
        )
    n, d, b = spec.n_steps, spec.n_dof, spec.n_basis
    what = "n_steps x n_dof x n_basis of task.spec"
    _validate.shape(where, "task.control_weight", task.control_weight, (d,), "R_d")
    _validate.shape(where, "task.activation", task.activation, (n, d, b), what)
    basis = constant_basis(task)
    if basis is not None:
        _validate.shape(where, "task.constant_basis", basis, (n, d, b), what)
    if getattr(task, "rollout_checked", False):
        return
    theta_t = jax.ShapeDtypeStruct((n, d, b), jnp.asarray(task.activation).dtype)
    res = jax.eval_shape(task.rollout, theta_t)
    _validate.shape(where, "task.rollout(theta_t).q", res.q, (n,), "one per step")
    _validate.shape(where, "task.rollout(theta_t).phi", res.phi, (), "terminal")
    if res.basis is not None:
        _validate.shape(where, "task.rollout(theta_t).basis", res.basis, (n, d, b))


def constant_basis(task) -> jax.Array | None:
    """The task's constant basis ``[N, D, B]``, or ``None`` if it has none."""
    g = getattr(task, "constant_basis", None)
    if g is None or not callable(getattr(task, "rollout_forcing", None)):
        return None
    return g


def control_cost(theta_t: jax.Array, R: jax.Array) -> jax.Array:
    """``1/2 sum_d R_d |theta_t,d|^2`` per step, ``[N]`` (Table 6.1, r_t)."""
    return 0.5 * jnp.einsum("d,ndb->n", R, theta_t**2)


def trajectory_cost(result: RolloutResult, theta_t: jax.Array, R: jax.Array):
    """Total cost ``phi + sum_t (q_t + 1/2 theta_t^T R theta_t)`` of one rollout."""
    return result.phi + jnp.sum(result.q) + jnp.sum(control_cost(theta_t, R))


# Above this many steps the cost-to-go is a cumulative sum; up to it, a product
# with the [N, N] upper-triangular ones (fewer passes on CPU: measured 0.19 ms
# against 0.31-0.39 ms for [10, 15, 50, 10], benchmarks/pi2_throughput.py).
_TRIANGULAR_MAX_STEPS = 256


def cost_to_go(x: jax.Array) -> jax.Array:
    """``sum_{j >= i} x[:, j]`` along axis 1 of ``x: [K, N, ...]``.

    The cost from step ``i`` on of every roll-out: PI2's eq. 6.23, GPOMDP's
    eq. 5.10, path-integral control's per-step weights (Table 4.1).
    """
    n = x.shape[1]
    if n > _TRIANGULAR_MAX_STEPS:
        return jax.lax.cumsum(x, axis=1, reverse=True)
    upper = jnp.triu(jnp.ones((n, n), x.dtype))  # upper[i, j] = 1 for j >= i
    return jnp.einsum("ij,kj...->ki...", upper, x)


def batch_rollouts(task: EpisodicTask, theta_t: jax.Array) -> RolloutResult:
    """The named batching layer: ``[K, N, D, B]`` parameters -> batched results."""
    return jax.vmap(task.rollout)(theta_t)


def held_forcing(
    basis: jax.Array, centre: jax.Array, z: jax.Array, pattern: jax.Array
) -> jax.Array:
    """Forcing ``f = g_t^T (centre + z pattern_t)`` of held samples, ``[K, N, D]``.

    Args:
        basis: ``[N, D, B]`` constant ``g_t``; centre, z: ``[K, D, B]``;
        pattern: ``[N, D, B]``.
    """
    return jnp.einsum("ndb,kdb->knd", basis, centre) + jnp.einsum(
        "ndb,kdb->knd", basis * pattern, z
    )


def forcing_coefficients(forcing: jax.Array, basis: jax.Array, theta: jax.Array):
    """``(c, g^T g, g^T theta)`` with ``M_t eps_t = g_t c_t``, from the forcing.

    A roll-out driven by ``f_t = g_t^T theta_t`` explores ``g_t^T eps_t = f_t -
    g_t^T theta``, so its projected noise (Table 6.1's ``M_t eps_t`` with
    isotropic ``R``) is ``g_t c_t``, ``c_t = (f_t - g_t^T theta) / g_t^T g_t``
    (0 where ``g_t = 0``): the fast path's per-step coefficient, ``[K, N, D]``.

    Args:
        forcing: ``[K, N, D]``; basis: the constant ``g_t: [N, D, B]``;
        theta: ``[D, B]``.
    """
    gg = jnp.sum(basis * basis, axis=-1)  # [N, D]
    g_theta = jnp.einsum("ndb,db->nd", basis, theta)
    c = jnp.where(gg > 0, (forcing - g_theta) / jnp.where(gg > 0, gg, 1.0), 0.0)
    return c, gg, g_theta


def batch_rollouts_forcing(task: ForcingTask, forcing: jax.Array) -> RolloutResult:
    """The fast path's batching layer: forcing ``[K, N, D]`` -> batched results.

    Rollout ``k`` runs ``task.rollout_forcing(forcing[k])``; the result's
    ``basis`` is ``None`` (:func:`held_forcing` makes the forcing of held
    samples).
    """
    res = jax.vmap(task.rollout_forcing)(forcing)
    return RolloutResult(q=res.q, phi=res.phi, basis=None)


def held_control_cost(
    centre: jax.Array, z: jax.Array, pattern: jax.Array, R: jax.Array
) -> jax.Array:
    """:func:`control_cost` of held samples, ``[K, N]``, without ``[K, N, D, B]``.

    ``sum_d R_d |c + z p_t|^2 = sum_d R_d (|c|^2 + 2 (c z)^T p_t + (z^2)^T p_t^2)``:
    two contractions over ``(D, B)`` at once.
    """
    Rc = R[:, None] * centre  # [K, D, B]
    const = jnp.sum(Rc * centre, axis=(-2, -1))  # [K]
    lin = jnp.einsum("kdb,ndb->kn", Rc * z, pattern)
    quad = jnp.einsum("kdb,ndb->kn", R[:, None] * z * z, pattern * pattern)
    return 0.5 * (const[:, None] + quad) + lin


def noiseless_cost(task: EpisodicTask, theta: jax.Array) -> jax.Array:
    """Cost ``R`` of the noiseless rollout of ``theta: [D, B]`` (Table 6.1, end).

    Driven by the forcing ``g_t^T theta`` where the task has a constant basis.
    """
    basis = constant_basis(task)
    if basis is not None:
        res = task.rollout_forcing(jnp.einsum("ndb,db->nd", basis, theta))
        per_step = 0.5 * jnp.sum(task.control_weight * jnp.sum(theta**2, axis=-1))
        return res.phi + jnp.sum(res.q) + task.spec.n_steps * per_step
    theta_t = jnp.broadcast_to(theta, (task.spec.n_steps,) + theta.shape)
    return trajectory_cost(task.rollout(theta_t), theta_t, task.control_weight)
