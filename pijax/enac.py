"""Episodic Natural Actor-Critic (thesis 5.4, Peters & Schaal 2008).

Regressing each rollout's total cost on its summed score and an offset,
``[sum_i psi_i^T, 1] [w; dV] = sum_i r_i`` (eq. 5.16,
``w = (X^T X)^-1 X^T Y``), gives the natural gradient ``w = F^-1 grad J``
(eqs 5.14-5.15); the step ``theta <- theta - lr w`` goes through optax.

The regression has ``P + 1`` unknowns (``P = B`` per block with
``PGConfig.per_block``, the block-diagonal Fisher matrix, else ``P = D B``),
so an update needs at least ``P + 1`` rollouts: :func:`make_enac` refuses
fewer before any work (the thesis's reason for 15 rollouts with 10 basis
functions, 6.4.1).

With eq. 5.9's projected per-step score (``PGConfig.score="projected"``, the
default) the summed score ``sum_i M_i eps_i / sigma^2`` weights each basis
function's draw by how long and how strongly it shapes the movement, so the
regression is a preconditioned (natural-gradient) estimate that differs from
FD's. With ``score="parameter"`` the summed score is linear in the
perturbation (``delta theta / sigma^2`` for held noise, ``N`` times that for
``per_step``), and the regression is exactly the finite-difference regression
of :mod:`pijax.fd` with rescaled columns, ``w = sigma^2 / n * grad_FD``.

Example:
    >>> learner = make_enac(PGConfig(n_rollouts=15), task)
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from pijax.learner import Batch, Learner
from pijax.policy_gradient import (
    EstimatorContext,
    PGConfig,
    make_gradient_learner,
    returns,
    summed_scores,
    valid_weights,
    weighted_lstsq,
)
from pijax.task import EpisodicTask


def enac_min_rollouts(config: PGConfig, task: EpisodicTask) -> int:
    """Fewest rollouts per update for which eq. 5.16 is well posed (``P + 1``)."""
    d, b = task.spec.theta_shape
    return (b if config.per_block else d * b) + 1


def _regress(score: jax.Array, R: jax.Array, w: jax.Array) -> jax.Array:
    X = jnp.concatenate([score, jnp.ones_like(score[:, :1])], axis=1)  # eq. 5.16 X
    return weighted_lstsq(X, R, w)[:-1]  # drop the offset dV


def enac_direction(batch: Batch, ctx: EstimatorContext) -> jax.Array:
    """The eNAC natural gradient ``w = F^-1 grad J``, ``[D, B]`` (eq. 5.16)."""
    w, _ = valid_weights(batch)
    score = summed_scores(batch, ctx)  # [K, D, B], eq. 5.9 summed
    R = returns(batch)
    K, D, B = score.shape
    if ctx.per_block:
        return jax.vmap(_regress, in_axes=(1, None, None))(score, R, w)
    return _regress(score.reshape(K, D * B), R, w).reshape(D, B)


def make_enac(config: PGConfig, task: EpisodicTask) -> Learner:
    """eNAC for ``task``; raises ``ValueError`` if ``K < P + 1``."""
    need = enac_min_rollouts(config, task)
    if config.n_rollouts < need:
        d, b = task.spec.theta_shape
        what = (
            f"{b} basis functions per block"
            if config.per_block
            else (f"{d * b} parameters")
        )
        raise ValueError(
            f"eNAC needs at least {need} rollouts per update ({what} + 1 offset "
            f"in the regression of eq. 5.16), got {config.n_rollouts}"
        )
    return make_gradient_learner("enac", enac_direction, config, task)
