"""The one softmax-with-temperature of pijax: path-cost weights.

PI2 (thesis eqs 6.22, 6.27), path-integral control (eq. 4.27), MPPI and PoWER
all turn a batch of path costs ``S`` into probabilities over roll-outs
``P_k = exp(-(S_k - min S) / lambda) / sum_j exp(-(S_j - min S) / lambda)``.
They differ only in how the temperature ``lambda`` is chosen:

* a fixed temperature (PoWER's ``lambda``, path-integral control's
  ``lambda`` of eq. 4.18): :func:`exp_weights` with ``inv_temperature = 1 /
  lambda``;
* PI2's automatic choice (eq. 6.27): ``lambda = (max S - min S) / h``, which
  makes the weights invariant to ``S -> a S + b``: :func:`range_weights`.

Non-finite or invalid entries get zero weight; if no roll-out is valid the
weights are all zero (callers then make a zero update).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp


def _mask(S: jax.Array, valid: jax.Array | None) -> jax.Array:
    ok = jnp.isfinite(S)
    if valid is not None:
        ok = ok & valid.reshape(valid.shape + (1,) * (S.ndim - valid.ndim))
    return ok


def _normalise(w: jax.Array) -> jax.Array:
    total = jnp.sum(w, axis=0, keepdims=True)
    return jnp.where(total > 0, w / jnp.where(total > 0, total, 1.0), 0.0)


def _masked_min(S: jax.Array, ok: jax.Array) -> jax.Array:
    """``min`` over axis 0 of the entries where ``ok`` (the dtype's max if none)."""
    big = jnp.finfo(S.dtype).max
    return jnp.min(jnp.where(ok, S, big), axis=0, keepdims=True)


def _weights(S, inv_temperature, ok, s_min) -> jax.Array:
    # exp(-(S - min S) / lambda), normalised over axis 0; 0 where not ok
    expo = -inv_temperature * (jnp.where(ok, S, s_min) - s_min)
    return _normalise(jnp.where(ok, jnp.exp(expo), 0.0))


def exp_weights(
    S: jax.Array, inv_temperature: jax.Array, valid: jax.Array | None = None
) -> jax.Array:
    """``P ∝ exp(-inv_temperature (S - min S))`` over axis 0 (eq. 4.27 form).

    Args:
        S: ``[K, ...]`` path costs.
        inv_temperature: ``1 / lambda``, broadcastable against ``S[0]``.
        valid: ``[K]`` (or a prefix shape of ``S``) mask; invalid entries get 0.

    Returns:
        ``P`` of the shape of ``S``, non-negative, summing to one over axis 0
        wherever a roll-out is valid.
    """
    ok = _mask(S, valid)
    return _weights(S, inv_temperature, ok, _masked_min(S, ok))


def range_weights(
    S: jax.Array, h: jax.Array, valid: jax.Array | None = None
) -> jax.Array:
    """PI2's weights, eq. 6.27: temperature ``(max S - min S) / h`` per entry.

    Equal costs give uniform weights; invariant to ``S -> a S + b`` (``a > 0``).
    """
    ok = _mask(S, valid)
    s_min = _masked_min(S, ok)
    s_max = -_masked_min(-S, ok)
    span = s_max - s_min
    inv_t = jnp.where(span > 0, h / jnp.where(span > 0, span, 1.0), 0.0)
    return _weights(S, inv_t, ok, s_min)


def effective_sample_size(P: jax.Array) -> jax.Array:
    """Kish's ESS ``1 / sum_k P_k^2`` of normalised weights (axis 0); 0 if all 0."""
    s2 = jnp.sum(P * P, axis=0)
    return jnp.where(s2 > 0, 1.0 / jnp.where(s2 > 0, s2, 1.0), 0.0)
