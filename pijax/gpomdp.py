"""GPOMDP / the policy-gradient theorem with a time-dependent baseline (thesis 5.3).

Noise introduced at step ``i`` cannot change costs before ``i``, so
``grad J = < sum_i psi_i (R_i - b_i) >`` (eqs 5.10-5.11) with the per-step
score ``psi_i`` (``PGConfig.score``), the cost-to-go ``R_i`` and the
per-parameter, per-step optimal baseline
``b_ki = < psi_ki^2 R_i > / < psi_ki^2 >`` (eq. 5.13).

``PGConfig.cost_to_go="average"`` (default) is eq. 5.10 as the thesis writes
it, ``R_i = 1/(N - i) sum_{j >= i} r_j``: each step's term is rescaled by the
number of steps left, so the estimate is a time-weighted gradient, not the
gradient of the expected cost; ``"sum"`` gives the plain cost-to-go of
Peters & Schaal (2008), an unbiased estimate.

Example:
    >>> learner = make_gpomdp(PGConfig(n_rollouts=15), task)
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from pijax.learner import Batch, Learner
from pijax.policy_gradient import (
    EstimatorContext,
    PGConfig,
    costs_to_go,
    make_gradient_learner,
    scores_times,
    valid_weights,
)
from pijax.task import EpisodicTask


def gpomdp_gradient(batch: Batch, ctx: EstimatorContext) -> jax.Array:
    """The GPOMDP estimate of ``grad_theta E[R]``, ``[D, B]`` (eqs 5.10-5.13)."""
    w, n = valid_weights(batch)
    S = costs_to_go(batch, ctx.cost_to_go == "average")  # [K, N], eq. 5.10
    terms = scores_times(batch, ctx, S, w)  # eqs 5.11, 5.13 baseline, [K, D, B]
    return jnp.sum(w[:, None, None] * terms, axis=0) / n


def make_gpomdp(config: PGConfig, task: EpisodicTask) -> Learner:
    """GPOMDP for ``task`` (gradient step through optax)."""
    # eq. 5.10's costs-to-go need the per-step costs: no tell_costs
    return make_gradient_learner(
        "gpomdp", gpomdp_gradient, config, task, totals="never"
    )
