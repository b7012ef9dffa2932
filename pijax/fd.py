"""Finite-difference gradient by regression on parameter perturbations (thesis 5.1).

``Delta J_i = J(theta + delta theta_i) - J(theta) ~ delta theta_i^T grad J``;
stacking ``M`` rollouts, ``grad J = (dTheta^T dTheta)^-1 dTheta^T dJ``. The
reference ``J(theta)`` is not an extra rollout: it is estimated jointly, as the
offset of the regression (equivalently, both sides are centred on their mean
over valid rollouts). The regression is solved per block (DOF) when
``PGConfig.per_block`` (the other blocks' perturbations act as zero-mean
noise), else over all ``D B`` parameters; with fewer rollouts than unknowns
the minimum-norm (pseudo-inverse) solution is used.

Example:
    >>> learner = make_fd(PGConfig(n_rollouts=15), task)
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from pijax.learner import Batch, Learner
from pijax.policy_gradient import (
    EstimatorContext,
    PGConfig,
    make_gradient_learner,
    perturbations,
    returns,
    valid_weights,
    weighted_lstsq,
)
from pijax.task import EpisodicTask


def fd_gradient(batch: Batch, ctx: EstimatorContext) -> jax.Array:
    """The FD regression estimate of ``grad_theta J``, ``[D, B]`` (section 5.1)."""
    w, n = valid_weights(batch)
    dtheta = perturbations(batch, ctx)  # [K, D, B]
    R = returns(batch)
    dJ = R - jnp.sum(w * R) / n  # centring == offset column
    dth = dtheta - jnp.sum(w[:, None, None] * dtheta, axis=0) / n
    K, D, B = dth.shape
    if ctx.per_block:
        solve = jax.vmap(weighted_lstsq, in_axes=(1, None, None))
        return solve(dth, dJ, w)
    return weighted_lstsq(dth.reshape(K, D * B), dJ, w).reshape(D, B)


def make_fd(config: PGConfig, task: EpisodicTask) -> Learner:
    """Finite-difference policy gradient for ``task`` (step through optax)."""
    return make_gradient_learner("fd", fd_gradient, config, task, totals="always")
