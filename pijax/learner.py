"""The optimizer interface shared by PI2 and the policy-gradient family.

Every learner is a :class:`Learner`: a record of pure functions over an
explicit state, built from static settings and a task::

    learner = make_pi2(PI2Config(n_rollouts=15), task)
    state = learner.init(key, theta0, params)
    state, info = update(learner, task, state, params)   # one update

``params`` is the learner's pytree of sweepable numbers (noise, h, decay,
learning rate); everything that fixes shapes lives in the static config.
An update is ``ask`` (sample the parameters of the rollouts), the batched
rollouts, then ``tell`` (compute the new parameters from the batch). Rollouts
whose cost is NaN or infinite (diverging physics) are flagged in
``Batch.valid``; every learner must give them zero weight, and the count is
reported in :class:`StepInfo`.

Costs measured outside JAX (on hardware, in another simulator) reach the
learners that need only each rollout's total through :func:`tell_costs`::

    state, samples = learner.ask(state, params)
    costs = my_robot(samples.parameters())     # [K], NumPy, anywhere
    state, extra = tell_costs(learner, state, samples, costs, params)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from pijax import _validate
from pijax.task import (
    EpisodicTask,
    RolloutResult,
    batch_rollouts,
    batch_rollouts_forcing,
    constant_basis,
    control_cost,
    held_control_cost,
    held_forcing,
    noiseless_cost,
)

# K, new roll-outs per update of every learner but PI2's lab schedule: the
# thesis's comparison (6.4.1: "15 trials to compute a parameter update", as the
# DMP had 10 basis functions and eNAC needs at least 11). The one statement.
THESIS_ROLLOUTS = 15


class HeldNoise(NamedTuple):
    """Exploration held per basis function (the fast path's representation).

    Rollout ``k`` runs ``theta_t = centre_k + z_k * pattern_t``, where the
    constant ``pattern: [N, D, B]`` comes from the sampler
    (:func:`pijax.exploration.noise_pattern`), so ``[K, N, D, B]`` is never
    formed.

    Attributes:
        centre: ``[K, D, B]`` parameters around which rollout ``k`` explores
            (the current ``theta``, or an older one for reused rollouts).
        z: ``[K, D, B]`` held draws.
    """

    centre: jax.Array
    z: jax.Array

    def expand(self, pattern: jax.Array) -> jax.Array:
        """``theta_t: [K, N, D, B]`` (the reference path's form)."""
        return self.centre[:, None] + self.z[:, None] * pattern[None]


class Samples(NamedTuple):
    """Parameters of one batch of rollouts.

    Either ``theta_t``/``eps`` are given (every learner), or they are
    ``None`` and ``held``/``pattern`` describe them (learners that opt into
    the structured-noise fast path, see :func:`make_batch`).

    Attributes:
        theta_t: ``[K, N, D, B]`` parameters each rollout runs with.
        eps: ``[K, N, D, B]`` exploration relative to the current ``theta``.
        held: :class:`HeldNoise` or ``None``.
        pattern: ``[N, D, B]`` noise pattern of ``held`` (or ``None``).
    """

    theta_t: jax.Array | None
    eps: jax.Array | None
    held: HeldNoise | None = None
    pattern: jax.Array | None = None

    @property
    def n_samples(self) -> int:
        """``K``, the number of rollouts these samples describe."""
        return (self.theta_t if self.held is None else self.held.z).shape[0]

    def parameters(self) -> jax.Array:
        """``theta_t: [K, N, D, B]``, the parameters each rollout runs with, on
        either path (the fast path's held draws expanded): what a rollout
        outside JAX (hardware) must execute."""
        if self.held is None:
            return self.theta_t
        return self.held.expand(self.pattern)


class Batch(NamedTuple):
    """Samples with their evaluated rollouts.

    Attributes:
        theta_t, eps: as in :class:`Samples` (``None`` on the fast path).
        q: ``[K, N]`` state costs; phi: ``[K]`` terminal costs.
        basis: ``[K, N, D, B]`` basis vectors ``g_t`` (``None`` on the fast
            path: the task's ``constant_basis`` then holds them).
        control: ``[K, N]`` control cost ``1/2 (theta+eps)^T R (theta+eps)``.
        cost: ``[K]`` total cost of each rollout (``+inf`` where not valid).
        valid: ``[K]`` bool, False for rollouts with NaN / inf costs.
        held: the samples' :class:`HeldNoise` (``None`` on the reference path).
        forcing: ``[K, N, D]`` forcing ``g_t^T theta_t`` of each rollout on the
            fast path (``None`` on the reference path); zero where not valid.
    """

    theta_t: jax.Array | None
    eps: jax.Array | None
    q: jax.Array
    phi: jax.Array
    basis: jax.Array | None
    control: jax.Array
    cost: jax.Array
    valid: jax.Array
    held: HeldNoise | None = None
    forcing: jax.Array | None = None


class StepInfo(NamedTuple):
    """What one update reports, for every learner.

    Attributes:
        eval_cost: cost of the noiseless rollout of the new ``theta``.
        mean_cost: mean cost of the valid rollouts of the batch.
        nan_rollouts: number of rollouts with non-finite cost.
        extra: the learner's own diagnostics (a NamedTuple).
    """

    eval_cost: jax.Array
    mean_cost: jax.Array
    nan_rollouts: jax.Array
    extra: Any


class Learner(NamedTuple):
    """A learner: static settings closed over, pure functions exposed.

    Attributes:
        name: registry name.
        n_new_rollouts: new rollouts drawn per update (the learning-curve axis).
        init: ``(key, theta0 [D, B], params) -> state``; ``state.theta`` holds
            the current parameters.
        ask: ``(state, params) -> (state, Samples)``.
        tell: ``(state, params, Batch) -> (state, extra_info)``.
        tell_costs: ``(state, params, Samples, costs [K]) -> (state,
            extra_info)``, the update from each rollout's measured cost
            (:func:`tell_costs`); ``None`` for a learner that needs per-step
            costs.
    """

    name: str
    n_new_rollouts: int
    init: Callable
    ask: Callable
    tell: Callable
    tell_costs: Callable | None = None


def build_learner(
    name: str,
    n_new_rollouts: int,
    task: EpisodicTask,
    init: Callable,
    ask: Callable,
    tell: Callable,
    from_totals: bool = True,
) -> Learner:
    """The :class:`Learner` record of a learner's pure functions.

    Its ``init`` refuses a ``theta0`` whose shape is not the task's ``[D,
    B]`` in one line; with ``from_totals`` its ``tell_costs`` runs ``tell`` on
    :func:`costs_batch` (the learner needs only each rollout's total cost).
    """
    theta_shape = task.spec.theta_shape

    def checked_init(key, theta0, params):
        _validate.shape(
            f"{name} init",
            "theta0",
            theta0,
            theta_shape,
            "the task's n_dof x n_basis",
        )
        return init(key, theta0, params)

    def tell_costs(state, params, samples: Samples, costs):
        return tell(state, params, costs_batch(task, samples, costs))

    return Learner(
        name=name,
        n_new_rollouts=n_new_rollouts,
        init=checked_init,
        ask=ask,
        tell=tell,
        tell_costs=tell_costs if from_totals else None,
    )


def make_batch(task: EpisodicTask, samples: Samples, rollout_sharding=None) -> Batch:
    """Run the batched rollouts of ``samples`` and sanitise their costs.

    Held samples (``samples.held``, only for a task with a constant basis,
    :func:`pijax.task.constant_basis`) take the fast path: rollouts driven by
    the forcing ``f_t = g_t^T theta_t`` and the control cost expanded per
    basis; the returned batch then has ``theta_t``, ``eps`` and ``basis`` set
    to ``None``.

    ``rollout_sharding`` (a :class:`jax.sharding.Sharding` of a leading
    roll-out axis, or ``None``) splits the roll-outs over devices: the
    engine's choice when the runs axis cannot be split (:mod:`pijax.engine`).
    """
    shard = (
        (lambda a: a)
        if rollout_sharding is None
        else (lambda a: jax.lax.with_sharding_constraint(a, rollout_sharding))
    )
    held, pattern = samples.held, samples.pattern
    if held is not None:
        if constant_basis(task) is None:
            raise ValueError(
                f"held samples need a task with a constant basis; {task.name!r} "
                "has none (give theta_t and eps instead)"
            )
        forcing = shard(held_forcing(task.constant_basis, held.centre, held.z, pattern))
        return _batch(task, samples, batch_rollouts_forcing(task, forcing), forcing)
    theta_t = shard(samples.theta_t)
    res = batch_rollouts(task, theta_t)
    return _batch(task, samples._replace(theta_t=theta_t), res)


def _batch(task: EpisodicTask, samples: Samples, res: RolloutResult, forcing=None):
    """The :class:`Batch` of ``samples`` with rollout results ``res``: the
    control cost added, non-finite rollouts flagged and zeroed. ``forcing``:
    the held samples' ``[K, N, D]`` forcing (computed when ``None``)."""
    held, pattern = samples.held, samples.pattern
    if held is not None:
        if forcing is None:
            forcing = held_forcing(task.constant_basis, held.centre, held.z, pattern)
        control = held_control_cost(held.centre, held.z, pattern, task.control_weight)
        theta_t = eps = None
    else:
        theta_t, eps, forcing = samples.theta_t, samples.eps, None
        control = jax.vmap(control_cost, in_axes=(0, None))(
            theta_t, task.control_weight
        )
    valid = jnp.isfinite(res.phi) & jnp.all(jnp.isfinite(res.q), axis=-1)
    valid = valid & jnp.all(jnp.isfinite(control), axis=-1)
    cost = res.phi + jnp.sum(res.q, axis=-1) + jnp.sum(control, axis=-1)
    valid = valid & jnp.isfinite(cost)
    # Invalid rollouts must not poison any reduction downstream: zero their
    # per-step terms and give them +inf total cost.
    clean = lambda a: (
        None
        if a is None
        else jnp.where(
            valid.reshape(valid.shape + (1,) * (a.ndim - 1)), a, jnp.zeros_like(a)
        )
    )
    return Batch(
        theta_t=theta_t,
        eps=eps,
        q=clean(res.q),
        phi=clean(res.phi),
        basis=clean(res.basis),
        control=clean(control),
        cost=jnp.where(valid, cost, jnp.inf),
        valid=valid,
        held=held,
        forcing=clean(forcing),
    )


def costs_batch(task: EpisodicTask, samples: Samples, costs) -> Batch:
    """The :class:`Batch` of ``samples`` whose rollouts were run elsewhere.

    ``costs: [K]`` is each rollout's state and terminal cost (``phi + sum_t
    q_t``, what is measured on the system), charged at the final step: the
    batch has ``q = 0`` and ``phi = costs``. The control cost ``1/2 sum_t
    theta_t^T R theta_t`` is added from the task's ``control_weight`` as in
    :func:`make_batch` (give the task ``control_weight`` zeros when ``costs``
    already holds it); the basis is the task's constant one (``None`` if it
    has none). A non-finite cost marks its rollout invalid.
    """
    k = samples.n_samples
    _validate.shape("tell_costs", "costs", costs, (k,), "one per rollout")
    costs = jnp.asarray(costs, jnp.asarray(task.activation).dtype)
    basis = constant_basis(task)
    if samples.held is not None:  # the fast path: no [K, N, D, B] tensors
        n, basis = samples.pattern.shape[0], None
    else:
        n = samples.theta_t.shape[1]
        if basis is not None:
            basis = jnp.broadcast_to(basis, samples.theta_t.shape)
    zeros = jnp.zeros((k, n), costs.dtype)
    return _batch(task, samples, RolloutResult(q=zeros, phi=costs, basis=basis))


def tell_costs(learner: Learner, state, samples: Samples, costs, params):
    """An episodic update from plain per-rollout costs measured outside JAX.

    For the learners that need only each rollout's total (PI^BB, CMA-ES,
    PoWER, FD, REINFORCE, eNAC; PI2 and PI2-CMA as "PI2 on total cost": every
    cost charged at the final step, on a task with a constant basis):
    ``costs: [K]`` is the state and terminal cost of each of ``samples``'
    rollouts (``phi + sum_t q_t``; NaN / inf marks a failed one); the learner
    adds the control cost from the task's ``control_weight``
    (:func:`costs_batch`). With the costs of the task's own rollouts this is
    exactly :func:`update`'s ``tell`` for the learners that use totals only.

    Args:
        learner: from :func:`pijax.make_learner`; state, params: as for ``tell``.
        samples: what ``learner.ask`` returned (``samples.parameters()``:
            ``[K, N, D, B]`` the parameters each rollout ran with).
        costs: ``[K]`` NumPy or JAX numbers.

    Returns:
        ``(state, extra_info)`` as ``learner.tell``.

    Raises:
        ValueError: the learner needs per-step costs (GPOMDP's costs-to-go) or
            the task's basis, or ``costs`` is not ``[K]``.
    """
    if learner.tell_costs is None:
        raise ValueError(
            f"tell_costs: learner {learner.name!r} needs per-step costs (or a task "
            "with a constant basis) and cannot learn from total costs; use "
            "update() with the task's rollouts, or a learner that can: pi2, "
            "pi2_literal, pi2_cma, pibb, cmaes, power, fd, reinforce, enac"
        )
    return learner.tell_costs(state, params, samples, costs)


def update(learner: Learner, task: EpisodicTask, state, params, rollout_sharding=None):
    """One learning update: ask, batched rollouts, tell, noiseless evaluation.

    ``rollout_sharding``: see :func:`make_batch`.

    Returns:
        ``(state, StepInfo)``.
    """
    state, samples = learner.ask(state, params)
    batch = make_batch(task, samples, rollout_sharding)
    state, extra = learner.tell(state, params, batch)
    n_valid = jnp.sum(batch.valid)
    mean_cost = jnp.sum(jnp.where(batch.valid, batch.cost, 0.0)) / jnp.maximum(
        n_valid, 1
    )
    info = StepInfo(
        eval_cost=noiseless_cost(task, state.theta),
        mean_cost=mean_cost,
        nan_rollouts=jnp.sum(~batch.valid).astype(jnp.int32),
        extra=extra,
    )
    return state, info


def make_run(
    learner: Learner, task: EpisodicTask, n_updates: int, rollout_sharding=None
):
    """``(state, params) -> (state, StepInfo stacked over n_updates)`` via ``lax.scan``.

    Jit and vmap the result at the caller's layer (the runner vmaps over runs).
    ``rollout_sharding``: see :func:`make_batch`.
    """

    def body(state, params):
        def step(s, _):
            return update(learner, task, s, params, rollout_sharding)

        return jax.lax.scan(step, state, None, length=n_updates)

    return body
