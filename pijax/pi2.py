"""Policy Improvement with Path Integrals, PI2 (thesis section 6.3, Table 6.1).

For each block ``d`` (DOF) with basis vectors ``g_t`` and control-cost weight
``R_d`` (isotropic), one update is:

* ``K`` rollouts with ``theta + eps_t``, ``eps_t ~ N(0, sigma^2)`` (plus ``E``
  reused elite rollouts, 6.4.4 / 6.7.1, whose exploration is re-expressed
  relative to the current ``theta`` and whose costs are re-evaluated);
* ``M_t = R^-1 g g^T / (g^T R^-1 g)`` (Table 6.1);
* ``S(tau_i) = phi + sum_{j>=i} q_j + 1/2 sum_{j>=i} (theta + M eps)^T R
  (theta + M eps)`` (eq. 6.23; Table 6.1 starts the control sum at ``i + 1``,
  which only shifts ``S`` per time step by a term that is almost the same for
  all rollouts; we follow the equation);
* ``P = exp(-h (S - min S) / (max S - min S))``, normalised over rollouts,
  per time step and per block (eqs 6.22, 6.27);
* ``dtheta_i = sum_k P M eps`` (eq. 6.24), time-averaged with weights
  ``(N - i) psi_j,i`` (eq. 6.25), ``theta <- theta + dtheta`` (eq. 6.26).

The defaults are PI2 as the CLMC lab runs it (``runPI2Learning.m``, the code
of the thesis's section 6.4 experiments), which the thesis names as the cure
for the fluctuation after convergence (6.4.1, after Fig. 6.1d: "annealing the
exploration noise, or just adding the optimal trajectory from the previous
parameter update as one of the roll-outs"): 15 roll-outs per update (6.4.1),
of which the 5 best of the previous update are reused (``n_reuse``, 6.4.4 /
6.7.1), and the exploration std annealed linearly, ``sigma max(0.1, (U - n -
1) / U)`` over the run's ``U`` updates (:func:`pijax.exploration.anneal_factor`).
The literal PI2 of Table 6.1 (constant noise, eq. 6.11, no reuse) is
``PI2Config(n_rollouts=15, n_reuse=0, anneal="none")``. Measured on the
10-DOF via-point (lab2010, 10 runs x 1000 updates, issue 29): the literal PI2's
mean cost falls to a minimum at update 30 and then rises 61 % (motion that
keeps passing G is unselected by eq. 6.27 and random-walks at a level set by
``sigma``); the lab's PI2 falls to the end.

Non-finite rollouts get zero probability and are counted; if every rollout of
a batch is invalid the update is zero.

Two paths compute the same update. The reference path works on the
``[K, N, D, B]`` tensors ``theta_t``, ``eps`` and ``g_t`` of every rollout
(:func:`pi2_delta`). The structured-noise fast path (``PI2Config.structured``,
used when the noise is held per basis and the task declares a constant basis,
:class:`pijax.task.ForcingTask`) keeps the held draws ``z: [K, D, B]``: with
``eps_t = (c - theta) + z pattern_t`` and a basis shared by all rollouts,
``M_t eps_t = g_t a`` with the per-step coefficient ``a = g^T eps_t / g^T g``,
so eqs 6.23-6.25 need only ``[K, N, D]`` coefficients and the ``[N, D, B]``
constants (:func:`pi2_delta_held`).
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from pijax import _validate
from pijax.exploration import (
    ANNEAL_SCHEDULES,
    HELD_MODES,
    NOISE_MODES,
    Noise,
    anneal_factor,
    make_held_sampler,
    make_sampler,
    noise_pattern,
)
from pijax.learner import Batch, HeldNoise, Learner, Samples, build_learner
from pijax.task import (
    EpisodicTask,
    constant_basis,
    cost_to_go,
    forcing_coefficients,
)
from pijax.weighting import range_weights


@dataclasses.dataclass(frozen=True)
class PI2Config:
    """Static PI2 settings.

    The defaults are the lab's PI2 (module doc): ``K + E = 10 + 5`` roll-outs
    per update and linear annealing.

    Attributes:
        n_rollouts: new rollouts ``K`` per update (>= 2).
        n_reuse: elite rollouts ``E`` of the previous update re-evaluated in
            this one (0 disables reuse).
        anneal: exploration-noise schedule, ``"linear"`` (the lab's),
            ``"geometric"`` (``sigma decay^n``, 6.7.1) or ``"none"`` (eq. 6.11);
            see :func:`pijax.exploration.anneal_factor`.
        noise_mode: see :mod:`pijax.exploration`.
        structured: take the structured-noise fast path where it applies
            (held noise mode and a task with a constant basis); ``False``
            forces the reference path. Both give the same update.
    """

    n_rollouts: int = 10
    n_reuse: int = 5
    anneal: str = "linear"
    noise_mode: str = "active_basis"
    structured: bool = True

    def __post_init__(self):
        if self.n_rollouts < 2:
            raise ValueError(
                f"PI2 needs at least 2 rollouts per update, got {self.n_rollouts}"
            )
        if self.n_reuse < 0:
            raise ValueError(f"n_reuse must be >= 0, got {self.n_reuse}")
        if self.anneal not in ANNEAL_SCHEDULES:
            raise ValueError(
                f"unknown anneal {self.anneal!r}; valid: {', '.join(ANNEAL_SCHEDULES)}"
            )
        if self.noise_mode not in NOISE_MODES:
            raise ValueError(
                f"unknown noise_mode {self.noise_mode!r}; "
                f"valid: {', '.join(NOISE_MODES)}"
            )


# h of eq. 6.27, the sensitivity of the exponentiated costs: "h = 10 in all
# our evaluations" (thesis 6.4); the default of PI2 and of the covariance
# learners (pijax.pi2_cma.covar_params)
THESIS_H = 10.0


class PI2Params(NamedTuple):
    """Sweepable PI2 numbers (arrays; ``vmap`` over them for sweeps).

    Built by :func:`pi2_params`, the one source of their defaults.

    Attributes:
        noise: exploration std ``sigma``: scalar, ``[D]`` (per block) or ``[D, B]``.
        h: sensitivity of eq. 6.27 (thesis: 10).
        decay: ``gamma`` of the geometric schedule, ``sigma_n = sigma gamma^n``.
        floor: lower bound of the linear schedule's multiplier (lab: 0.1).
        updates: ``U``, the run length the linear schedule anneals over (the
            runner passes its ``updates``; thesis 6.4: 1000).
    """

    noise: jax.Array
    h: jax.Array
    decay: jax.Array
    floor: jax.Array
    updates: jax.Array


def pi2_params(
    noise: Noise = 0.1,
    h: float = THESIS_H,
    decay: float = 1.0,
    floor: float = 0.1,
    updates: int = 1000,
    task: EpisodicTask | None = None,
) -> PI2Params:
    """Build :class:`PI2Params`, refusing impossible values before any work
    (``noise``'s shape against ``task``'s DOF and basis when given).

    ``noise`` (the exploration std, in the units of ``theta``) is the one
    setting to tune per task (the thesis did; ``configs/tuned/``). Values
    that are JAX tracers (``jax.vmap(lambda n: pi2_params(n))(noises)``)
    are not checked (:func:`pijax._validate.concrete`).
    """
    if not _validate.concrete(noise, h, decay, floor, updates):
        return PI2Params(
            *(jnp.asarray(v, float) for v in (noise, h, decay, floor, updates))
        )
    _validate.noise(noise, task)
    for name, v in (("noise", noise), ("h", h), ("decay", decay)):
        arr = np.asarray(v, dtype=float)  # NumPy: validation compiles nothing
        if not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise ValueError(f"PI2 {name} must be finite and >= 0, got {v}")
    if not 0 < float(decay) <= 1:
        raise ValueError(f"PI2 decay must be in (0, 1], got {decay}")
    if not 0 <= float(floor) <= 1:
        raise ValueError(f"PI2 floor must be in [0, 1], got {floor}")
    if isinstance(updates, bool) or not float(updates).is_integer() or updates < 1:
        raise ValueError(f"PI2 updates must be an integer >= 1, got {updates}")
    return PI2Params(
        *(jnp.asarray(v, float) for v in (noise, h, decay, floor, updates))
    )


class PI2State(NamedTuple):
    """PI2 state.

    Attributes:
        theta: ``[D, B]`` current parameters.
        key: PRNG key.
        n_update: number of updates done (for noise annealing).
        elite: the kept elite rollouts: their parameters ``[E, N, D, B]`` on
            the reference path, a :class:`pijax.learner.HeldNoise` of
            ``[E, D, B]`` arrays on the fast path.
    """

    theta: jax.Array
    key: jax.Array
    n_update: jax.Array
    elite: jax.Array | HeldNoise


class PI2Info(NamedTuple):
    """PI2's own diagnostics: ``dtheta: [D, B]``, ``sigma: []`` current noise."""

    dtheta: jax.Array
    sigma: jax.Array


def projected_noise(basis: jax.Array, eps: jax.Array) -> jax.Array:
    """``M_t eps_t`` with ``M_t = g g^T / (g^T g)`` (isotropic R), ``[..., B]``."""
    return basis * _coefficient(basis, eps)[0][..., None]


def _coefficient(basis: jax.Array, v: jax.Array):
    """``(g^T v / g^T g, g^T g)``, the first 0 where ``g = 0``: ``M v = g * c``."""
    gg = jnp.sum(basis * basis, axis=-1)
    gv = jnp.sum(basis * v, axis=-1)
    return jnp.where(gg > 0, gv / jnp.where(gg > 0, gg, 1.0), 0.0), gg


def path_costs(batch: Batch, theta: jax.Array, R: jax.Array) -> jax.Array:
    """Per-time-step cost-to-go ``S(tau_i)`` of eq. 6.23, ``[K, N, D]``."""
    return _path_costs(batch, theta, R, *_coefficient(batch.basis, batch.eps))


def _path_costs(batch: Batch, theta, R, coef, gg, g_theta=None) -> jax.Array:
    # |theta + M eps|^2 = |theta|^2 + 2 c g^T theta + c^2 g^T g, c = g^T eps / g^T g;
    # expanded so that no [K, N, D, B] array is formed. g_theta: [K, N, D] or,
    # for a constant basis, [N, D].
    if g_theta is None:
        g_theta = jnp.einsum("kndb,db->knd", batch.basis, theta)
    sq = jnp.sum(theta * theta, axis=-1) + 2.0 * coef * g_theta + coef**2 * gg
    ctrl = jnp.where(batch.valid[:, None, None], 0.5 * R * sq, 0.0)  # [K, N, D]
    state_part = batch.q[:, :, None] + ctrl
    return batch.phi[:, None, None] + cost_to_go(state_part)


def pi2_weights(
    S: jax.Array, h: jax.Array, valid: jax.Array | None = None
) -> jax.Array:
    """Probabilities ``P(tau_i)`` over rollouts (axis 0), eqs 6.22 and 6.27.

    Args:
        S: ``[K, ...]`` path costs.
        h: sensitivity.
        valid: ``[K]`` mask; invalid or non-finite entries get zero weight.

    Returns:
        ``P`` of the same shape, non-negative, summing to one over axis 0
        wherever at least one rollout is valid (all zeros otherwise). Equal
        costs give uniform weights. Invariant to ``S -> a S + b`` (``a > 0``).
    """
    return range_weights(S, h, valid)


def _time_weights(activation: jax.Array) -> jax.Array:
    # eq. 6.25's normalised weights (N - i) psi_j,i / sum_i (N - i) psi_j,i
    n = activation.shape[0]
    w = (n - jnp.arange(n, dtype=activation.dtype))[:, None, None] * activation
    denom = jnp.sum(w, axis=0)
    return w / jnp.where(denom > 0, denom, 1.0)


def time_average(dtheta_t: jax.Array, activation: jax.Array) -> jax.Array:
    """Eq. 6.25: ``[N, D, B]`` per-step updates -> ``[D, B]`` update."""
    return jnp.sum(_time_weights(activation) * dtheta_t, axis=0)


def pi2_delta(batch: Batch, theta, R, activation, h) -> jax.Array:
    """The PI2 parameter update ``dtheta: [D, B]`` (eqs 6.22-6.25)."""
    coef, gg = _coefficient(batch.basis, batch.eps)  # M eps = g * coef, [K, N, D]
    S = _path_costs(batch, theta, R, coef, gg)  # eq. 6.23, [K, N, D]
    P = pi2_weights(S, h, batch.valid)  # eqs 6.22, 6.27, [K, N, D]
    dtheta_t = jnp.einsum("knd,kndb->ndb", P * coef, batch.basis)  # eq. 6.24
    return time_average(dtheta_t, activation)


def pi2_delta_held(batch: Batch, theta, R, activation, h, basis) -> jax.Array:
    """:func:`pi2_delta` on the fast path (``batch.held`` set), ``[D, B]``.

    Args:
        batch: a fast-path batch (:func:`pijax.learner.make_batch` of held
            samples); theta: ``[D, B]``; R: ``[D]``; activation: ``[N, D, B]``;
        h: sensitivity; basis: the task's constant ``g_t: [N, D, B]``.
    """
    # M eps_t = g_t coef, from the roll-outs' own forcing, [K, N, D]
    coef, gg, g_theta = forcing_coefficients(batch.forcing, basis, theta)
    S = _path_costs(batch, theta, R, coef, gg, g_theta)  # eq. 6.23, [K, N, D]
    P = pi2_weights(S, h, batch.valid)  # eqs 6.22, 6.27, [K, N, D]
    # eqs 6.24-6.25 at once: sum_i w_i g_i sum_k P coef / sum_i w_i
    w = _time_weights(activation)
    return jnp.einsum("nd,ndb->db", jnp.sum(P * coef, axis=0), w * basis)


def make_pi2(config: PI2Config, task: EpisodicTask) -> Learner:
    """Build PI2 for ``task`` (shapes, R and activations are taken from it).

    The fast path is taken when ``config.structured``, the noise mode holds
    noise per basis and the task has a constant basis (module doc).
    """
    R = jnp.asarray(task.control_weight)
    activation = jnp.asarray(task.activation)
    K, E = config.n_rollouts, config.n_reuse
    basis = constant_basis(task)
    fast = config.structured and config.noise_mode in HELD_MODES and basis is not None

    def sigma(state, params):
        factor = anneal_factor(
            config.anneal,
            state.n_update,
            params.updates,
            params.decay.astype(activation.dtype),
            params.floor,
        )
        return params.noise * factor

    if fast:
        draw = make_held_sampler(config.noise_mode, activation)
        pattern = jnp.asarray(noise_pattern(config.noise_mode, activation))
        basis = jnp.asarray(basis, activation.dtype)

        def init_elite(key, theta0, params):
            z = draw(key, params.noise, E)
            return HeldNoise(jnp.broadcast_to(theta0, z.shape), z)

        def make_samples(theta, elite, z):
            centre = jnp.broadcast_to(theta, z.shape)
            if E:  # reused rollouts explore around the theta they were drawn at
                centre = jnp.concatenate([centre, elite.centre], axis=0)
                z = jnp.concatenate([z, elite.z], axis=0)
            return Samples(None, None, HeldNoise(centre, z), pattern)

        def delta(batch, theta, params):
            return pi2_delta_held(batch, theta, R, activation, params.h, basis)

        def keep(batch, best):
            return HeldNoise(batch.held.centre[best], batch.held.z[best])

    else:
        draw = make_sampler(config.noise_mode, activation)

        def init_elite(key, theta0, params):
            return theta0 + draw(key, params.noise, E)

        def make_samples(theta, elite, eps):
            if E:  # reused rollouts: their exploration relative to the current theta
                eps = jnp.concatenate([eps, elite - theta], axis=0)
            return Samples(theta_t=theta + eps, eps=eps)

        def delta(batch, theta, params):
            return pi2_delta(batch, theta, R, activation, params.h)

        def keep(batch, best):
            return batch.theta_t[best]

    def init(key, theta0, params: PI2Params) -> PI2State:
        theta0 = jnp.asarray(theta0, activation.dtype)
        key, sub = jax.random.split(key)
        # Before the first update there are no elites: seed the buffer with
        # extra noisy rollouts so that shapes never change.
        elite = init_elite(sub, theta0, params)
        return PI2State(theta0, key, jnp.zeros((), jnp.int32), elite)

    def ask(state: PI2State, params: PI2Params):
        key, sub = jax.random.split(state.key)
        noise = draw(sub, sigma(state, params), K)
        return state._replace(key=key), make_samples(state.theta, state.elite, noise)

    def tell(state: PI2State, params: PI2Params, batch: Batch):
        dtheta = delta(batch, state.theta, params)
        elite = state.elite
        if E:
            best = jnp.argsort(batch.cost)[:E]  # invalid rollouts have +inf cost
            elite = keep(batch, best)
        new = PI2State(
            theta=state.theta + dtheta,  # eq. 6.26
            key=state.key,
            n_update=state.n_update + 1,
            elite=elite,
        )
        return new, PI2Info(dtheta=dtheta, sigma=jnp.mean(sigma(state, params)))

    # from totals: every cost at the final step, M_t from the constant basis
    totals = constant_basis(task) is not None
    return build_learner("pi2", K, task, init, ask, tell, from_totals=totals)
