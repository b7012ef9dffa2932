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
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from pijax.task import EpisodicTask, batch_rollouts, control_cost, noiseless_cost


class Samples(NamedTuple):
    """Parameters of one batch of rollouts.

    Attributes:
        theta_t: ``[K, N, D, B]`` parameters each rollout runs with.
        eps: ``[K, N, D, B]`` exploration relative to the current ``theta``.
    """

    theta_t: jax.Array
    eps: jax.Array


class Batch(NamedTuple):
    """Samples with their evaluated rollouts.

    Attributes:
        theta_t, eps: as in :class:`Samples`.
        q: ``[K, N]`` state costs; phi: ``[K]`` terminal costs.
        basis: ``[K, N, D, B]`` basis vectors ``g_t``.
        control: ``[K, N]`` control cost ``1/2 (theta+eps)^T R (theta+eps)``.
        cost: ``[K]`` total cost of each rollout (``+inf`` where not valid).
        valid: ``[K]`` bool, False for rollouts with NaN / inf costs.
    """

    theta_t: jax.Array
    eps: jax.Array
    q: jax.Array
    phi: jax.Array
    basis: jax.Array
    control: jax.Array
    cost: jax.Array
    valid: jax.Array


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
    """

    name: str
    n_new_rollouts: int
    init: Callable
    ask: Callable
    tell: Callable


def make_batch(task: EpisodicTask, samples: Samples) -> Batch:
    """Run the batched rollouts of ``samples`` and sanitise their costs."""
    res = batch_rollouts(task, samples.theta_t)
    control = jax.vmap(control_cost, in_axes=(0, None))(
        samples.theta_t, task.control_weight
    )
    valid = jnp.isfinite(res.phi) & jnp.all(jnp.isfinite(res.q), axis=-1)
    valid = valid & jnp.all(jnp.isfinite(control), axis=-1)
    cost = res.phi + jnp.sum(res.q, axis=-1) + jnp.sum(control, axis=-1)
    valid = valid & jnp.isfinite(cost)
    # Invalid rollouts must not poison any reduction downstream: zero their
    # per-step terms and give them +inf total cost.
    clean = lambda a: jnp.where(
        valid.reshape(valid.shape + (1,) * (a.ndim - 1)), a, jnp.zeros_like(a)
    )
    return Batch(
        theta_t=samples.theta_t,
        eps=samples.eps,
        q=clean(res.q),
        phi=clean(res.phi),
        basis=clean(res.basis),
        control=clean(control),
        cost=jnp.where(valid, cost, jnp.inf),
        valid=valid,
    )


def update(learner: Learner, task: EpisodicTask, state, params):
    """One learning update: ask, batched rollouts, tell, noiseless evaluation.

    Returns:
        ``(state, StepInfo)``.
    """
    state, samples = learner.ask(state, params)
    batch = make_batch(task, samples)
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


def make_run(learner: Learner, task: EpisodicTask, n_updates: int):
    """``(state, params) -> (state, StepInfo stacked over n_updates)`` via ``lax.scan``.

    Jit and vmap the result at the caller's layer (the runner vmaps over runs).
    """

    def body(state, params):
        def step(s, _):
            return update(learner, task, s, params)

        return jax.lax.scan(step, state, None, length=n_updates)

    return body
