"""CMA-ES from evosax (Hansen's CMA-ES; not re-implemented here) as a pijax learner.

The whole parameter matrix ``theta: [D, B]`` is one search point of dimension
``D * B`` with one full covariance (unlike PI2-CMA's per-DOF blocks). Each
roll-out runs with constant parameters (black-box search); its fitness is the
total cost ``J_k`` of the roll-out (state, terminal and control cost). Invalid
roll-outs have ``J = +inf`` and are ranked last by evosax. ``theta`` is
evosax's distribution mean.

Random keys follow evosax's own loop: per update
``key, key_ask, key_tell = split(key, 3)``, then ``ask(key_ask, ...)`` and
``tell(key_tell, ...)``; so the same seed and settings give exactly evosax's
numbers (``tests/test_cma_family.py`` checks this on a sphere). evosax is
imported on the first build, not with :mod:`pijax`. A per-block
``noise`` (the arms' DMP and gain blocks differ by 10x) becomes a coordinate
scale: evosax searches ``x = theta / scale`` with one step size; a scalar
noise leaves the coordinates untouched.

Example:
    >>> learner = make_cmaes(CMAESConfig(n_rollouts=15), task)
    >>> params = cmaes_params(CMAESConfig(n_rollouts=15), task, noise=0.1)

evosax's weights depend on the population: params built for one
``n_rollouts`` are refused by a learner of another at ``init``.
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from pijax import _validate
from pijax.exploration import Noise
from pijax.learner import THESIS_ROLLOUTS, Batch, Learner, Samples, build_learner
from pijax.task import EpisodicTask


@dataclasses.dataclass(frozen=True)
class CMAESConfig:
    """Static CMA-ES settings.

    Attributes:
        n_rollouts: population size ``lambda`` (roll-outs per update, >= 2).
    """

    n_rollouts: int = THESIS_ROLLOUTS

    def __post_init__(self):
        if self.n_rollouts < 2:
            raise ValueError(
                f"CMA-ES needs a population of at least 2, got {self.n_rollouts}"
            )


class CMAESParams(NamedTuple):
    """Sweepable numbers.

    Attributes:
        es: evosax's CMA-ES ``Params`` (``std_init`` = the largest noise).
        scale: ``[D, B]`` coordinate scale, ``noise / max(noise)``: evosax
            searches ``x = theta / scale`` (all ones for a scalar noise).
    """

    es: Any
    scale: jax.Array


class CMAESState(NamedTuple):
    """CMA-ES state.

    Attributes:
        theta: ``[D, B]`` the distribution mean in parameter units.
        key: PRNG key; key_tell: the key of the pending ``tell``.
        population: ``[K, D * B]`` the last population in evosax's coordinates.
        es: evosax's state.
    """

    theta: jax.Array
    key: jax.Array
    key_tell: jax.Array
    population: jax.Array
    es: Any


class CMAESInfo(NamedTuple):
    """Diagnostics: ``sigma: []`` evosax's step size ``std``."""

    sigma: jax.Array


def _strategy(config: CMAESConfig, n_dof: int, n_basis: int, dtype):
    from evosax.algorithms import CMA_ES  # imported here: evosax loads slowly

    return CMA_ES(
        population_size=config.n_rollouts,
        solution=jnp.zeros(n_dof * n_basis, dtype),
    )


def check_noise(noise) -> np.ndarray:
    """``noise`` as an array, refused unless finite and > 0."""
    arr = _validate.as_array("CMA-ES noise", noise)
    if arr.ndim > 2 or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(
            f"CMA-ES noise must be finite and > 0 (scalar, [D] or [D, B]), got {noise}"
        )
    return arr


def cmaes_params(
    config: CMAESConfig,
    task: EpisodicTask,
    noise: Noise = 0.1,
    std_min: float = 1e-8,
) -> CMAESParams:
    """evosax's default CMA-ES params for ``task``'s dimension and
    ``config``'s population.

    ``noise`` (scalar, ``[D]`` or ``[D, B]``) sets the initial step size
    ``std_init = max(noise)`` and the coordinate scale ``noise / max(noise)``.
    ``std_min`` floors the step size: with evosax's default 0 a converged
    run's step size underflows to 0 in float32 and ``(x - mean) / std``
    becomes 0/0 (measured: NaN after 735-839 updates on ``reach_1dof``).
    Traced values (inside ``jit`` / ``vmap``) are not checked.
    """
    spec = task.spec
    dtype = jnp.asarray(task.activation).dtype
    if _validate.concrete(noise, std_min):
        if not (np.isfinite(std_min) and std_min >= 0):
            raise ValueError(f"CMA-ES std_min must be finite and >= 0, got {std_min}")
        _validate.noise(noise, task, "CMA-ES noise")
        check_noise(noise)
    arr = jnp.asarray(noise, dtype)
    if arr.ndim == 1:
        arr = arr[:, None]
    scale = jnp.broadcast_to(arr, (spec.n_dof, spec.n_basis)) / jnp.max(arr)
    es = _strategy(config, spec.n_dof, spec.n_basis, dtype).default_params
    es = es.replace(std_init=jnp.max(arr), std_min=jnp.asarray(std_min, dtype))
    return CMAESParams(es, scale.astype(dtype))


def make_cmaes(config: CMAESConfig, task: EpisodicTask) -> Learner:
    """Build the evosax CMA-ES learner for ``task``."""
    spec = task.spec
    dtype = jnp.asarray(task.activation).dtype
    n, d, b = spec.n_steps, spec.n_dof, spec.n_basis
    K = config.n_rollouts
    es = _strategy(config, d, b, dtype)

    def init(key, theta0, params: CMAESParams) -> CMAESState:
        _validate.shape(
            "cmaes init",
            "params.es.weights",
            params.es.weights,
            (K,),
            "evosax's weights for the learner's population n_rollouts: build "
            "the params with the same n_rollouts",
        )
        theta0 = jnp.asarray(theta0, dtype)
        key, key_init = jax.random.split(key)
        mean = (theta0 / params.scale).reshape(-1)
        state = es.init(key_init, mean, params.es)
        # evosax starts some leaves weakly typed (python scalars); ``tell``
        # returns them strongly typed. Fix the types here so that a scan or a
        # resumed chunk sees one state type (else XLA recompiles per chunk).
        state = jax.tree.map(lambda x: jnp.asarray(x, dtype=x.dtype), state)
        pop = jnp.zeros((K, d * b), dtype)
        return CMAESState(theta0, key, key_init, pop, state)

    def ask(state: CMAESState, params: CMAESParams):
        key, key_ask, key_tell = jax.random.split(state.key, 3)
        population, es_state = es.ask(key_ask, state.es, params.es)
        theta_k = population.reshape(K, d, b).astype(dtype) * params.scale
        theta_t = jnp.broadcast_to(theta_k[:, None], (K, n, d, b))
        samples = Samples(theta_t, theta_t - state.theta)
        new = state._replace(
            key=key, key_tell=key_tell, population=population, es=es_state
        )
        return new, samples

    def tell(state: CMAESState, params: CMAESParams, batch: Batch):
        fitness = jnp.where(batch.valid, batch.cost, jnp.inf)
        es_state, _ = es.tell(
            state.key_tell, state.population, fitness, state.es, params.es
        )
        theta = es_state.mean.reshape(d, b).astype(dtype) * params.scale
        new = state._replace(theta=theta, es=es_state)
        return new, CMAESInfo(sigma=jnp.asarray(es_state.std, dtype))

    return build_learner("cmaes", K, task, init, ask, tell)  # fitness: totals
