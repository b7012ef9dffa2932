"""PoWER, Policy learning by Weighting Exploration with the Returns (Kober & Peters).

PoWER is an EM-style update that needs the return to behave like an improper
probability. For the thesis's via-point task (6.4.2) the cost is turned into
one with ``Q = exp(-R / lambda)``; we transform each rollout's total cost
``R(tau)`` the same way (any task can be run, the thesis only did 6.4.2). The
update averages the explored parameter vectors ``theta_k = theta + delta
theta_k`` of the best rollouts seen so far, weighted by ``Q``::

    theta <- theta + sum_k Q_k (theta_k - theta) / sum_k Q_k

over an importance-sampling pool: the ``n_best`` lowest-cost rollouts among
this batch and the previous pool (old rollouts keep their costs; the tasks are
deterministic given ``theta_t``). ``delta theta_k`` is the noise draw
(:func:`pijax.policy_gradient.perturbation`), applied the same way as for
PI2. Subtracting the pool's minimum cost before the exponential leaves the
update unchanged and avoids underflow. Invalid rollouts have infinite cost,
so they never enter the pool and have zero weight.

Example:
    >>> learner = make_power(PoWERConfig(n_rollouts=15, n_best=10), task)
    >>> params = power_params(noise=0.1, lam=1e5)
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from pijax import _validate
from pijax.exploration import NOISE_MODES, Noise, annealed_sigma, make_sampler
from pijax.learner import THESIS_ROLLOUTS, Batch, Learner, Samples, build_learner
from pijax.policy_gradient import noise_onset, perturbation
from pijax.task import EpisodicTask
from pijax.weighting import exp_weights


@dataclasses.dataclass(frozen=True)
class PoWERConfig:
    """Static PoWER settings.

    Attributes:
        n_rollouts: new rollouts ``K`` per update (>= 1).
        n_best: size of the importance-sampling pool (>= 1).
        noise_mode: see :mod:`pijax.exploration`.
    """

    n_rollouts: int = THESIS_ROLLOUTS
    n_best: int = 10
    noise_mode: str = "active_basis"

    def __post_init__(self):
        if self.n_rollouts < 1:
            raise ValueError(
                f"PoWER needs >= 1 rollout per update, got {self.n_rollouts}"
            )
        if self.n_best < 1:
            raise ValueError(f"PoWER n_best must be >= 1, got {self.n_best}")
        if self.noise_mode not in NOISE_MODES:
            raise ValueError(
                f"unknown noise_mode {self.noise_mode!r}; "
                f"valid: {', '.join(NOISE_MODES)}"
            )


class PoWERParams(NamedTuple):
    """Sweepable PoWER numbers.

    Attributes:
        noise: exploration std (scalar, ``[D]`` or ``[D, B]``).
        lam: temperature ``lambda`` of ``Q = exp(-R / lambda)`` (cost units).
        decay: noise annealing ``sigma decay^n``.
    """

    noise: jax.Array
    lam: jax.Array
    decay: jax.Array = jnp.asarray(1.0)


def power_params(
    noise: Noise = 0.1,
    lam: float = 1e4,
    decay: float = 1.0,
    task: EpisodicTask | None = None,
) -> PoWERParams:
    """Build :class:`PoWERParams`, refusing impossible values before any work
    (``noise``'s shape against ``task``'s DOF and basis when given).

    ``lam`` is in cost units: tune it with ``noise`` per task (the thesis
    did; ``configs/tuned/``). Traced values (inside ``jit`` / ``vmap``) are
    not checked.
    """
    if not _validate.concrete(noise, lam, decay):
        return PoWERParams(*(jnp.asarray(v, float) for v in (noise, lam, decay)))
    _validate.noise(noise, task, "PoWER noise")
    for name, v in (("lam", lam), ("decay", decay)):
        _validate.as_array(f"PoWER {name}", v)
    for name, v in (("noise", noise), ("lam", lam), ("decay", decay)):
        arr = np.asarray(v, float)  # NumPy: validation compiles nothing
        if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
            raise ValueError(f"PoWER {name} must be finite and > 0, got {v}")
    if float(decay) > 1:
        raise ValueError(f"PoWER decay must be in (0, 1], got {decay}")
    return PoWERParams(*(jnp.asarray(v, float) for v in (noise, lam, decay)))


class PoWERState(NamedTuple):
    """PoWER state.

    Attributes:
        theta: ``[D, B]`` current parameters.
        key: PRNG key.
        n_update: updates done.
        pool_theta: ``[E, D, B]`` explored parameter vectors of the pool.
        pool_cost: ``[E]`` their costs (``+inf`` for empty slots).
    """

    theta: jax.Array
    key: jax.Array
    n_update: jax.Array
    pool_theta: jax.Array
    pool_cost: jax.Array


class PoWERInfo(NamedTuple):
    """Diagnostics: ``dtheta: [D, B]``; ``best_cost: []`` best pool cost."""

    dtheta: jax.Array
    best_cost: jax.Array


def power_weights(cost: jax.Array, lam: jax.Array) -> jax.Array:
    """``Q = exp(-(R - min R) / lambda)`` normalised; 0 for non-finite costs."""
    return exp_weights(cost, 1.0 / lam)


def make_power(config: PoWERConfig, task: EpisodicTask) -> Learner:
    """Build PoWER for ``task``."""
    activation = jnp.asarray(task.activation)
    onset = noise_onset(config.noise_mode, activation)
    sample = make_sampler(config.noise_mode, activation)  # built once
    K, E = config.n_rollouts, config.n_best

    def sigma(state, params):
        return annealed_sigma(
            params.noise, params.decay, state.n_update, activation.dtype
        )

    def init(key, theta0, params: PoWERParams) -> PoWERState:
        theta0 = jnp.asarray(theta0, activation.dtype)
        pool = jnp.broadcast_to(theta0, (E,) + theta0.shape)
        inf = jnp.full((E,), jnp.inf, activation.dtype)
        return PoWERState(theta0, key, jnp.zeros((), jnp.int32), pool, inf)

    def ask(state: PoWERState, params: PoWERParams):
        key, sub = jax.random.split(state.key)
        eps = sample(sub, sigma(state, params), K)
        return state._replace(key=key), Samples(theta_t=state.theta + eps, eps=eps)

    def tell(state: PoWERState, params: PoWERParams, batch: Batch):
        explored = state.theta + perturbation(batch.eps, onset)  # [K, D, B]
        explored = jnp.where(batch.valid[:, None, None], explored, state.theta)
        all_theta = jnp.concatenate([explored, state.pool_theta], axis=0)
        all_cost = jnp.concatenate([batch.cost, state.pool_cost], axis=0)
        best = jnp.argsort(all_cost)[:E]  # importance sampling: the best E
        pool_theta, pool_cost = all_theta[best], all_cost[best]
        Q = power_weights(pool_cost, params.lam)
        dtheta = jnp.sum(Q[:, None, None] * (pool_theta - state.theta), axis=0)
        new = PoWERState(
            theta=state.theta + dtheta,
            key=state.key,
            n_update=state.n_update + 1,
            pool_theta=pool_theta,
            pool_cost=pool_cost,
        )
        return new, PoWERInfo(dtheta=dtheta, best_cost=pool_cost[0])

    return build_learner("power", K, task, init, ask, tell)  # totals only
