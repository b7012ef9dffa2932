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

NOISE_MODES = ("active_basis", "constant", "per_step")


def most_active_mask(activation: jax.Array) -> jax.Array:
    """One-hot ``[N, D, B]`` mask of the most active basis function per step."""
    idx = jnp.argmax(activation, axis=-1)
    return jax.nn.one_hot(idx, activation.shape[-1], dtype=activation.dtype)


def sample_eps(
    key: jax.Array,
    mode: str,
    sigma: jax.Array,
    activation: jax.Array,
    n_rollouts: int,
) -> jax.Array:
    """Draw exploration noise for ``n_rollouts`` rollouts.

    Args:
        key: PRNG key.
        mode: one of :data:`NOISE_MODES`.
        sigma: standard deviation: a scalar, ``[D]`` (one per block) or ``[D, B]``.
        activation: kernel activations ``[N, D, B]`` (for ``active_basis``).
        n_rollouts: ``K``.

    Returns:
        ``eps: [K, N, D, B]``.
    """
    n, d, b = activation.shape
    sigma = jnp.asarray(sigma, activation.dtype)
    if sigma.ndim == 1:  # one std per block
        sigma = sigma[:, None]
    sigma = jnp.broadcast_to(sigma, (d, b))
    if mode == "per_step":
        z = jax.random.normal(key, (n_rollouts, n, d, b), activation.dtype)
        return z * sigma
    z = jax.random.normal(key, (n_rollouts, 1, d, b), activation.dtype) * sigma
    if mode == "constant":
        return jnp.broadcast_to(z, (n_rollouts, n, d, b))
    if mode == "active_basis":
        return z * most_active_mask(activation)[None]
    raise ValueError(f"unknown noise mode {mode!r}; valid: {', '.join(NOISE_MODES)}")
