"""PI^BB, the black-box reduction of PI2 (Stulp & Sigaud 2012/2013).

Stulp & Sigaud ("Policy improvement methods: between black-box optimization
and episodic reinforcement learning") strip PI2 of everything that uses the
temporal structure of a roll-out:

* exploration constant over the roll-out, ``theta_k = theta + eps_k``,
  ``eps_k,d ~ N(0, Sigma_d)``;
* one weight per roll-out from its total cost ``J_k`` with PI2's temperature
  (eq. 6.27 applied at ``i = 0`` only):
  ``P_k = exp(-h (J_k - min J) / (max J - min J))``, normalised;
* reward-weighted averaging ``theta <- theta + sum_k P_k eps_k`` (no projection
  ``M_t``, no temporal averaging);
* covariance adaptation from the same weights,
  ``Sigma_d^new = sum_k P_k eps_k,d eps_k,d^T``, low-pass filtered and bounded
  as in :mod:`pijax.pi2_cma` (dmpbbo's PI^BB updater defaults to the diagonal,
  learning rate 1 and relative eigenvalue bound 0.01; ``covar_update="none"``
  gives PI^BB with fixed exploration).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from pijax.learner import THESIS_ROLLOUTS, Batch, Learner, Samples, build_learner
from pijax.pi2 import pi2_weights
from pijax.pi2_cma import (
    COVAR_UPDATES,
    CovarParams,
    PI2CMAInfo,
    PI2CMAState,
    adapt_covariance,
    check_choice,
    initial_covariance,
    mean_std,
    sample_constant,
    weighted_outer,
)
from pijax.task import EpisodicTask


@dataclasses.dataclass(frozen=True)
class PIBBConfig:
    """Static PI^BB settings.

    Attributes:
        n_rollouts: roll-outs ``K`` per update (>= 2).
        covar_update: ``"diag"`` (dmpbbo's default), ``"full"`` or ``"none"``.
    """

    n_rollouts: int = THESIS_ROLLOUTS
    covar_update: str = "diag"

    def __post_init__(self):
        if self.n_rollouts < 2:
            raise ValueError(
                f"PI^BB needs at least 2 rollouts per update, got {self.n_rollouts}"
            )
        check_choice("covar_update", self.covar_update, COVAR_UPDATES)


PIBBState = PI2CMAState  # theta [D, B], covariance [D, B, B], key
PIBBInfo = PI2CMAInfo


def pibb_delta(batch: Batch, h: jax.Array):
    """``(dtheta [D, B], P [K])``: reward-weighted average of the exploration."""
    P = pi2_weights(batch.cost, h, batch.valid)  # one weight per roll-out
    eps = batch.eps[:, 0]
    return jnp.einsum("k,kdb->db", P, eps), P


def make_pibb(config: PIBBConfig, task: EpisodicTask) -> Learner:
    """Build PI^BB for ``task``."""
    spec = task.spec
    dtype = jnp.asarray(task.activation).dtype
    n, d, b = spec.n_steps, spec.n_dof, spec.n_basis
    K = config.n_rollouts

    def init(key, theta0, params: CovarParams) -> PIBBState:
        theta0 = jnp.asarray(theta0, dtype)
        return PIBBState(theta0, initial_covariance(params.noise, d, b, dtype), key)

    def ask(state: PIBBState, params: CovarParams):
        key, sub = jax.random.split(state.key)
        eps = sample_constant(sub, state.covariance, K, n)
        return state._replace(key=key), Samples(state.theta + eps, eps)

    def tell(state: PIBBState, params: CovarParams, batch: Batch):
        dtheta, P = pibb_delta(batch, params.h)
        estimate = weighted_outer(P, batch.eps[:, 0])
        cov = adapt_covariance(state.covariance, estimate, params, config.covar_update)
        new = PIBBState(state.theta + dtheta, cov, state.key)
        return new, PIBBInfo(dtheta=dtheta, sigma=mean_std(cov))

    return build_learner("pibb", K, task, init, ask, tell)  # totals only
