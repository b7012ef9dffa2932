"""Exploration noise ``eps_t`` shared by PI2 and the policy-gradient learners.

Modes (static):

* ``"active_basis"`` (thesis 6.4): noise only on the most active basis function
  of each block, held constant for the whole time that basis function is the
  most active one. One draw per (rollout, block, basis function).
* ``"constant"``: one draw per (rollout, block, basis), applied at every step.
* ``"per_step"``: an independent draw at every step (eq. 6.11 read literally).

The first two modes *hold* the noise per basis function: ``eps_t = z *
pattern_t`` with one draw ``z: [K, D, B]`` per rollout and a constant
``pattern: [N, D, B]`` of the task (:func:`noise_pattern`).
:func:`make_held_sampler` draws ``z`` only, so a learner and a task that can
work with it never form the ``[K, N, D, B]`` tensor (PI2's fast path);
:func:`make_sampler` gives the same noise, expanded, for everyone else.

The geometric annealing ``sigma_n = sigma gamma^n`` shared by every learner
is :func:`annealed_sigma`; PI2's choice of schedules (the lab's linear one,
the geometric one, none) is :func:`anneal_factor`.
"""

from __future__ import annotations

from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np

# An exploration std as a setting: one number, one per DOF or block ``[D]``,
# or per block and basis function ``[D, B]``; the params builder checks the
# shape against the task (pijax._validate.per_block).
Noise = float | Sequence[float] | np.ndarray

NOISE_MODES = ("active_basis", "constant", "per_step")
HELD_MODES = ("active_basis", "constant")  # noise held per basis function
ANNEAL_SCHEDULES = ("linear", "geometric", "none")


def annealed_sigma(noise, decay, n_update, dtype=None) -> jax.Array:
    """Exploration std after ``n_update`` updates: ``sigma gamma^n`` (thesis 6.7.1).

    Args:
        noise: initial std ``sigma`` (scalar, ``[D]`` or ``[D, B]``).
        decay: annealing factor ``gamma`` in ``(0, 1]`` (1: no annealing).
        n_update: updates done so far (an integer array).
        dtype: float dtype of the exponent (default: that of ``decay``).

    Returns:
        ``sigma gamma^n``, shaped like ``noise``.
    """
    decay = jnp.asarray(decay)
    n = jnp.asarray(n_update).astype(decay.dtype if dtype is None else dtype)
    return noise * decay**n


def anneal_factor(schedule: str, n_update, updates, decay, floor) -> jax.Array:
    """Multiplier of the exploration std at update ``n`` (0-based), jit-friendly.

    * ``"linear"``: ``max(floor, (U - n - 1) / U)``, the CLMC lab's
      ``runPI2Learning.m`` (``noise_mult = max(0.1, (U - i) / U)`` at its
      1-based update ``i = n + 1``, on the std); ``U`` is the run length.
    * ``"geometric"``: ``gamma^n`` (thesis 6.7.1, ``gamma = decay``).
    * ``"none"``: 1 (eq. 6.11's constant noise, the thesis's literal PI2).

    Args:
        schedule: one of :data:`ANNEAL_SCHEDULES` (static).
        n_update: updates done so far (integer array, traced).
        updates: ``U``; decay: ``gamma``; floor: the linear schedule's lower
            bound (arrays: a sweep may ``vmap`` over them).

    Returns:
        A scalar of ``decay``'s dtype.
    """
    decay = jnp.asarray(decay)
    n = jnp.asarray(n_update).astype(decay.dtype)
    if schedule == "linear":
        u = jnp.asarray(updates, decay.dtype)
        return jnp.maximum(jnp.asarray(floor, decay.dtype), (u - n - 1.0) / u)
    if schedule == "geometric":
        return decay**n
    if schedule == "none":
        return jnp.ones((), decay.dtype)
    raise ValueError(
        f"unknown anneal schedule {schedule!r}; valid: {', '.join(ANNEAL_SCHEDULES)}"
    )


def most_active_mask(activation) -> np.ndarray:
    """One-hot ``[N, D, B]`` mask of the most active basis function per step.

    Computed in NumPy: the activations are constants of a task, so the mask is
    built once, not inside every compiled update.
    """
    activation = np.asarray(activation)
    idx = np.argmax(activation, axis=-1)
    return (np.arange(activation.shape[-1]) == idx[..., None]).astype(activation.dtype)


def _check_mode(mode: str) -> None:
    if mode not in NOISE_MODES:
        raise ValueError(
            f"unknown noise mode {mode!r}; valid: {', '.join(NOISE_MODES)}"
        )


def noise_pattern(mode: str, activation) -> np.ndarray | None:
    """Constant ``pattern: [N, D, B]`` with ``eps_t = z * pattern_t`` for held modes.

    The most-active mask for ``"active_basis"``, ones for ``"constant"``;
    ``None`` for ``"per_step"`` (nothing is held).
    """
    _check_mode(mode)
    activation = np.asarray(activation)
    if mode == "active_basis":
        return most_active_mask(activation)
    if mode == "constant":
        return np.ones_like(activation)
    return None


def standard_normal(key: jax.Array, shape, dtype) -> jax.Array:
    """The exploration draws: standard normals of ``shape``, cast to ``dtype``.

    Drawn in float32 with JAX's classic (non-partitionable) threefry counter
    layout, whatever the working precision. On a CPU a float64 normal costs
    1.7x a float32 one (the inverse error function in double precision) and
    the partitionable layout another 1.3x; together they were 43 % of a
    10-DOF PI2 update (``benchmarks/pi2_throughput.py``). The draws stay
    deterministic per key; their 24-bit resolution is far below anything the
    learners can see. The runs axis is sharded by ``vmap`` over per-run keys,
    so the classic layout costs nothing there (``tests/test_engine.py``'s
    two-device test checks the results are identical).
    """
    with jax.threefry_partitionable(False):
        return jax.random.normal(key, shape, jnp.float32).astype(dtype)


def _sigma_db(sigma, shape, dtype) -> jax.Array:
    sigma = jnp.asarray(sigma, dtype)
    if sigma.ndim == 1:  # one std per block
        sigma = sigma[:, None]
    return jnp.broadcast_to(sigma, shape)


def make_held_sampler(mode: str, activation):
    """The held draws of a held mode: ``(key, sigma, n_rollouts) -> z [K, D, B]``.

    Expanded with :func:`noise_pattern` (``eps = z[:, None] * pattern``) the
    draws equal, bit for bit, those of :func:`make_sampler` for the same key.

    Raises:
        ValueError: for ``"per_step"`` (or an unknown mode).
    """
    _check_mode(mode)
    if mode not in HELD_MODES:
        raise ValueError(f"noise mode {mode!r} holds nothing; held: {HELD_MODES}")
    _, d, b = np.shape(activation)
    dtype = jnp.asarray(activation).dtype

    def sample(key: jax.Array, sigma: jax.Array, n_rollouts: int) -> jax.Array:
        z = standard_normal(key, (n_rollouts, d, b), dtype)
        return z * _sigma_db(sigma, (d, b), dtype)

    return sample


def make_sampler(mode: str, activation):
    """A noise sampler ``(key, sigma, n_rollouts) -> eps [K, N, D, B]`` for one task.

    Args:
        mode: one of :data:`NOISE_MODES`.
        activation: the task's kernel activations ``[N, D, B]`` (constants).

    ``sigma`` is a standard deviation: a scalar, ``[D]`` (one per block) or
    ``[D, B]``.
    """
    _check_mode(mode)
    n, d, b = np.shape(activation)
    dtype = jnp.asarray(activation).dtype
    if mode == "per_step":

        def sample(key: jax.Array, sigma: jax.Array, n_rollouts: int) -> jax.Array:
            z = standard_normal(key, (n_rollouts, n, d, b), dtype)
            return z * _sigma_db(sigma, (d, b), dtype)

        return sample

    held = make_held_sampler(mode, activation)
    pattern = noise_pattern(mode, activation)
    mask = None if mode == "constant" else jnp.asarray(pattern)

    def sample(key: jax.Array, sigma: jax.Array, n_rollouts: int) -> jax.Array:
        z = held(key, sigma, n_rollouts)[:, None]
        if mask is None:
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
