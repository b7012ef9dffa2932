"""Episodic REINFORCE with the optimal per-parameter baseline (thesis 5.2).

``grad J = < (R(tau) - b) sum_i psi_i >`` (eqs 5.3, 5.5), with
``b_k = < (sum_i psi_ik)^2 R > / < (sum_i psi_ik)^2 >`` per parameter ``k``
(eq. 5.4, see :func:`pijax.policy_gradient.optimal_baseline`); ``psi_i`` is the
per-step score of :mod:`pijax.policy_gradient` (``PGConfig.score``; default
eq. 5.9's projected score).

Example:
    >>> learner = make_reinforce(PGConfig(n_rollouts=15), task)
    >>> params = pg_params(noise=0.1, lr=1e-7)
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from pijax.learner import Batch, Learner
from pijax.policy_gradient import (
    EstimatorContext,
    PGConfig,
    make_gradient_learner,
    optimal_baseline,
    returns,
    summed_scores,
    valid_weights,
)
from pijax.task import EpisodicTask


def reinforce_gradient(batch: Batch, ctx: EstimatorContext) -> jax.Array:
    """The REINFORCE estimate of ``grad_theta E[R]``, ``[D, B]`` (eqs 5.4-5.5)."""
    w, n = valid_weights(batch)
    score = summed_scores(batch, ctx)  # [K, D, B]
    R = returns(batch)
    b = optimal_baseline(score, R, w)  # eq. 5.4, [D, B]
    return jnp.sum(w[:, None, None] * (R[:, None, None] - b) * score, axis=0) / n


def make_reinforce(config: PGConfig, task: EpisodicTask) -> Learner:
    """Episodic REINFORCE for ``task`` (gradient step through optax)."""
    return make_gradient_learner("reinforce", reinforce_gradient, config, task)
