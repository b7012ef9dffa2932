"""PI2 with covariance matrix adaptation, PI2-CMA (Stulp & Sigaud, ICML 2012).

PI2 (thesis Table 6.1) explores with a fixed, hand-tuned noise. PI2-CMA keeps
PI2's mean update and also re-estimates the exploration covariance from the
same probability weights, one ``[B, B]`` covariance ``Sigma_d`` per DOF
(block) ``d``:

* exploration, constant over the roll-out: ``eps_k,d ~ N(0, Sigma_d)``;
* mean: PI2's update, eqs 6.22-6.26 (:func:`pijax.pi2.pi2_delta`);
* covariance from the per-time-step weights ``P_k,i,d`` (eq. 6.22), averaged
  over time with weights ``N - i`` as in Stulp & Sigaud 2012::

      Sigma_d^new = sum_i (N - i) sum_k P_k,i,d eps_k,d eps_k,d^T / sum_i (N - i)

  or (``covar_weights="total"``) from one weight per roll-out, computed from
  the total cost with the same eq. 6.27 temperature:
  ``Sigma_d^new = sum_k P_k eps_k,d eps_k,d^T``;
* low-pass filter ``Sigma <- (1 - lr) Sigma + lr Sigma^new`` and bounds on the
  eigenvalues ``lambda`` of each ``Sigma_d`` (the options of Stulp & Sigaud's
  dmpbbo): ``lambda >= lower_relative * lambda_max``, ``lambda >=
  lower_absolute``, ``lambda <= upper_absolute``.

``covar_update="diag"`` keeps only the diagonal of ``Sigma^new``; ``"none"``
keeps the initial covariance (PI2 with constant exploration). The covariance
helpers here are shared with PI^BB (:mod:`pijax.pibb`). A degenerate estimate
(no valid roll-out, all-zero exploration, or a covariance shrunk so far that
its Cholesky factor fails in the working precision) keeps the previous
covariance, so ``Sigma_d`` stays symmetric positive definite. The configs set
``lower_absolute = 1e-12`` (std 1e-6) so that converged float32 runs stop
shrinking before that.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from pijax import _validate
from pijax.exploration import Noise
from pijax.learner import THESIS_ROLLOUTS, Batch, Learner, Samples, build_learner
from pijax.pi2 import THESIS_H, path_costs, pi2_delta, pi2_weights
from pijax.task import EpisodicTask, constant_basis

COVAR_UPDATES = ("full", "diag", "none")
COVAR_WEIGHTS = ("per_step", "total")


@dataclasses.dataclass(frozen=True)
class PI2CMAConfig:
    """Static PI2-CMA settings.

    Attributes:
        n_rollouts: roll-outs ``K`` per update (>= 2).
        covar_update: ``"full"`` (per-DOF ``[B, B]``), ``"diag"`` or ``"none"``.
        covar_weights: ``"per_step"`` (time-averaged per-step weights, Stulp &
            Sigaud 2012) or ``"total"`` (one weight per roll-out).
    """

    n_rollouts: int = THESIS_ROLLOUTS
    covar_update: str = "full"
    covar_weights: str = "per_step"

    def __post_init__(self):
        if self.n_rollouts < 2:
            raise ValueError(
                f"PI2-CMA needs at least 2 rollouts per update, got {self.n_rollouts}"
            )
        check_choice("covar_update", self.covar_update, COVAR_UPDATES)
        check_choice("covar_weights", self.covar_weights, COVAR_WEIGHTS)


def check_choice(key: str, value: str, valid) -> None:
    """Refuse ``value`` for ``key`` unless it is one of ``valid``."""
    if value not in valid:
        raise ValueError(f"unknown {key} {value!r}; valid: {', '.join(valid)}")


class CovarParams(NamedTuple):
    """Sweepable covariance-adaptation numbers (PI2-CMA and PI^BB).

    Attributes:
        noise: initial exploration std: scalar, ``[D]`` or ``[D, B]``.
        h: sensitivity of eq. 6.27 (thesis: 10).
        lr: covariance learning rate (low-pass filter), in ``(0, 1]``
            (:func:`covar_params`'s ``covar_lr``).
        lower_relative: eigenvalues ``>= lower_relative * largest`` (dmpbbo: 0.01).
        lower_absolute: eigenvalues ``>= lower_absolute`` (variance units).
        upper_absolute: eigenvalues ``<= upper_absolute`` (``inf``: no bound).
    """

    noise: jax.Array
    h: jax.Array
    lr: jax.Array
    lower_relative: jax.Array
    lower_absolute: jax.Array
    upper_absolute: jax.Array


def covar_params(
    noise: Noise = 0.1,
    h: float = THESIS_H,
    covar_lr: float = 1.0,
    lower_relative: float = 0.01,
    lower_absolute: float = 1e-12,
    upper_absolute: float = float("inf"),
    task: EpisodicTask | None = None,
) -> CovarParams:
    """Build :class:`CovarParams`, refusing impossible values before any work
    (``noise``'s shape against ``task``'s DOF and basis when given).

    ``covar_lr`` is :attr:`CovarParams.lr`, the covariance learning rate
    (named so that it cannot be mistaken for a gradient learner's ``lr`` when
    learners are swapped by name). ``lower_absolute = 1e-12`` (std 1e-6)
    stops a converged float32 run's covariance from shrinking into the
    underflow range (module doc). Traced values (inside ``jit`` / ``vmap``)
    are not checked.
    """
    lr = covar_lr
    values = (noise, h, lr, lower_relative, lower_absolute, upper_absolute)
    if not _validate.concrete(*values):
        return CovarParams(*(jnp.asarray(v, float) for v in values))
    arr = _validate.noise(noise, task)
    for name, v in (("h", h), ("covar_lr", lr), ("lower_relative", lower_relative)):
        _validate.finite(name, v)
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"noise must be finite and > 0, got {noise}")
    if not (np.isfinite(h) and h >= 0):
        raise ValueError(f"h must be finite and >= 0, got {h}")
    if not 0 < float(lr) <= 1:
        raise ValueError(f"covar_lr must be in (0, 1], got {lr}")
    if not 0 <= float(lower_relative) < 1:
        raise ValueError(f"lower_relative must be in [0, 1), got {lower_relative}")
    if not 0 <= float(lower_absolute) < float(upper_absolute):
        raise ValueError(
            "need 0 <= lower_absolute < upper_absolute, got "
            f"{lower_absolute}, {upper_absolute}"
        )
    return CovarParams(*(jnp.asarray(v, float) for v in values))


def initial_covariance(noise: jax.Array, n_dof: int, n_basis: int, dtype):
    """``[D, B, B]`` diagonal covariances ``noise^2`` (noise: scalar/[D]/[D, B])."""
    sigma = jnp.asarray(noise, dtype)
    if sigma.ndim == 1:
        sigma = sigma[:, None]
    var = jnp.broadcast_to(sigma, (n_dof, n_basis)) ** 2
    return var[:, :, None] * jnp.eye(n_basis, dtype=dtype)


def sample_constant(key, covariance: jax.Array, n_rollouts: int, n_steps: int):
    """``eps: [K, N, D, B]``, one draw ``N(0, Sigma_d)`` per roll-out and DOF,
    held for all ``N`` steps."""
    d, b, _ = covariance.shape
    chol = jnp.linalg.cholesky(covariance)  # [D, B, B]
    z = jax.random.normal(key, (n_rollouts, d, b), covariance.dtype)
    eps = jnp.einsum("dij,kdj->kdi", chol, z)
    return jnp.broadcast_to(eps[:, None], (n_rollouts, n_steps, d, b))


def bound_covariance(C: jax.Array, params: CovarParams) -> jax.Array:
    """Symmetrise ``C: [..., B, B]`` and clip its eigenvalues to the bounds."""
    C = 0.5 * (C + jnp.swapaxes(C, -1, -2))
    lam, V = jnp.linalg.eigh(C)
    top = jnp.max(lam, axis=-1, keepdims=True)
    lam = jnp.maximum(lam, params.lower_relative * top)
    lam = jnp.clip(lam, params.lower_absolute, params.upper_absolute)
    C = jnp.einsum("...ij,...j,...kj->...ik", V, lam, V)
    return 0.5 * (C + jnp.swapaxes(C, -1, -2))


def adapt_covariance(
    old: jax.Array, estimate: jax.Array, params: CovarParams, mode: str
) -> jax.Array:
    """Low-pass filter and bound the per-DOF estimate ``[D, B, B]`` (see module doc).

    A DOF whose estimate is degenerate (not finite, or largest eigenvalue 0)
    keeps ``old``.
    """
    if mode == "none":
        return old
    mixed = (1.0 - params.lr) * old + params.lr * estimate
    if mode == "diag":
        mixed = mixed * jnp.eye(estimate.shape[-1], dtype=estimate.dtype)
    new = bound_covariance(mixed, params)
    diag = jnp.diagonal(estimate, axis1=-2, axis2=-1)
    ok = jnp.all(jnp.isfinite(new), axis=(-1, -2)) & (jnp.max(diag, axis=-1) > 0)
    # the sampler needs a Cholesky factor: a covariance that has shrunk to
    # the underflow range (float32, converged runs) fails it; keep the old one
    chol_ok = jnp.all(jnp.isfinite(jnp.linalg.cholesky(new)), axis=(-1, -2))
    return jnp.where((ok & chol_ok)[:, None, None], new, old)


def weighted_outer(P: jax.Array, eps: jax.Array) -> jax.Array:
    """``sum_k P_k,d eps_k,d eps_k,d^T``: P ``[K, D]`` or ``[K]``, eps ``[K, D, B]``."""
    if P.ndim == 1:
        P = jnp.broadcast_to(P[:, None], eps.shape[:2])
    return jnp.einsum("kd,kdi,kdj->dij", P, eps, eps)


class PI2CMAState(NamedTuple):
    """PI2-CMA state.

    Attributes:
        theta: ``[D, B]`` current parameters.
        covariance: ``[D, B, B]`` exploration covariance per DOF.
        key: PRNG key.
    """

    theta: jax.Array
    covariance: jax.Array
    key: jax.Array


class PI2CMAInfo(NamedTuple):
    """Diagnostics: ``dtheta: [D, B]``; ``sigma: []`` mean exploration std."""

    dtheta: jax.Array
    sigma: jax.Array


def mean_std(covariance: jax.Array) -> jax.Array:
    """Root of the mean variance of ``[D, B, B]`` covariances (a scalar)."""
    return jnp.sqrt(jnp.mean(jnp.diagonal(covariance, axis1=-2, axis2=-1)))


def make_pi2_cma(config: PI2CMAConfig, task: EpisodicTask) -> Learner:
    """Build PI2-CMA for ``task`` (shapes, R and activations are taken from it)."""
    spec = task.spec
    R = jnp.asarray(task.control_weight)
    activation = jnp.asarray(task.activation)
    n, d, b = spec.n_steps, spec.n_dof, spec.n_basis
    K = config.n_rollouts
    w_time = (n - jnp.arange(n, dtype=activation.dtype)).astype(activation.dtype)
    w_time = w_time / jnp.sum(w_time)  # Stulp & Sigaud 2012: weights N - i

    def init(key, theta0, params: CovarParams) -> PI2CMAState:
        theta0 = jnp.asarray(theta0, activation.dtype)
        cov = initial_covariance(params.noise, d, b, activation.dtype)
        return PI2CMAState(theta0, cov, key)

    def ask(state: PI2CMAState, params: CovarParams):
        key, sub = jax.random.split(state.key)
        eps = sample_constant(sub, state.covariance, K, n)
        return state._replace(key=key), Samples(state.theta + eps, eps)

    def tell(state: PI2CMAState, params: CovarParams, batch: Batch):
        dtheta = pi2_delta(batch, state.theta, R, activation, params.h)
        eps = batch.eps[:, 0]  # constant exploration, [K, D, B]
        if config.covar_weights == "per_step":
            S = path_costs(batch, state.theta, R)  # eq. 6.23, [K, N, D]
            P = pi2_weights(S, params.h, batch.valid)  # eq. 6.22, [K, N, D]
            P = jnp.einsum("knd,n->kd", P, w_time)  # time average
        else:
            P = pi2_weights(batch.cost, params.h, batch.valid)  # [K]
        estimate = weighted_outer(P, eps)
        cov = adapt_covariance(state.covariance, estimate, params, config.covar_update)
        new = PI2CMAState(state.theta + dtheta, cov, state.key)  # eq. 6.26
        return new, PI2CMAInfo(dtheta=dtheta, sigma=mean_std(cov))

    totals = constant_basis(task) is not None  # M_t needs the basis (PI2)
    return build_learner("pi2_cma", K, task, init, ask, tell, from_totals=totals)
