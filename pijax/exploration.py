"""Exploration noise ``eps_t`` shared by PI2 and the policy-gradient learners.

Modes (static):

* ``"active_basis"`` (thesis 6.4): noise only on the most active basis function
  of each block, held constant for the whole time that basis function is the
  most active one. One draw per (rollout, block, basis function).
* ``"constant"``: one draw per (rollout, block, basis), applied at every step.
* ``"per_step"``: an independent draw at every step (eq. 6.11 read literally).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

NOISE_MODES = ("active_basis", "constant", "per_step")


def most_active_mask(activation) -> np.ndarray:
    """One-hot ``[N, D, B]`` mask of the most active basis function per step.

    Computed in NumPy: the activations are constants of a task, so the mask is
    built once, not inside every compiled update.
    """
    activation = np.asarray(activation)
    idx = np.argmax(activation, axis=-1)
    return (np.arange(activation.shape[-1]) == idx[..., None]).astype(activation.dtype)


def make_sampler(mode: str, activation):
    """A noise sampler ``(key, sigma, n_rollouts) -> eps [K, N, D, B]`` for one task.

    Args:
        mode: one of :data:`NOISE_MODES`.
        activation: the task's kernel activations ``[N, D, B]`` (constants).

    ``sigma`` is a standard deviation: a scalar, ``[D]`` (one per block) or
    ``[D, B]``.
    """
    if mode not in NOISE_MODES:
        raise ValueError(
            f"unknown noise mode {mode!r}; valid: {', '.join(NOISE_MODES)}"
        )
    n, d, b = np.shape(activation)
    dtype = jnp.asarray(activation).dtype
    mask = jnp.asarray(most_active_mask(activation)) if mode == "active_basis" else None

    def sample(key: jax.Array, sigma: jax.Array, n_rollouts: int) -> jax.Array:
        sigma = jnp.asarray(sigma, dtype)
        if sigma.ndim == 1:  # one std per block
            sigma = sigma[:, None]
        sigma = jnp.broadcast_to(sigma, (d, b))
        if mode == "per_step":
            return jax.random.normal(key, (n_rollouts, n, d, b), dtype) * sigma
        z = jax.random.normal(key, (n_rollouts, 1, d, b), dtype) * sigma
        if mode == "constant":
            return jnp.broadcast_to(z, (n_rollouts, n, d, b))
        return z * mask[None]

    return sample


def sample_eps(
    key: jax.Array,
    mode: str,
    sigma: jax.Array,
    activation: jax.Array,
    n_rollouts: int,
) -> jax.Array:
    """Draw exploration noise for ``n_rollouts`` rollouts (one-off convenience;
    learners build a sampler once with :func:`make_sampler`).

    Returns:
        ``eps: [K, N, D, B]``.
    """
    return make_sampler(mode, activation)(key, sigma, n_rollouts)
