"""Pieces shared by the policy-gradient baselines (thesis chapter 5) and PoWER.

Exploration is the one PI2 uses (:mod:`pijax.exploration`): a rollout runs
``theta_t = theta + eps_t`` with ``eps: [K, N, D, B]``. The policy is read in
*parameter space*: the "action" of step ``t`` is ``theta_t`` (the forcing
term is ``f_t = g_t^T theta_t``, eq. 6.11, and the control cost of Table 6.1
is ``1/2 theta_t^T R theta_t``), a Gaussian with mean ``theta``. The noise a
step *introduces* is

* ``per_step``: ``eps_t`` at every step;
* ``constant``: the single draw, at step 0;
* ``active_basis``: the draw of basis ``b``, at the first step where ``b`` is
  the most active basis function (it is held, and so decided, from then on).

Two per-step scores (the log-likelihood gradient of step ``t``, eqs 5.3 and
5.8-5.9), selected by ``PGConfig.score``:

* ``"projected"`` (default, thesis eq. 5.9): the policy's action at step
  ``t`` is ``a_t = g_t^T (theta + eps_t)``, a Gaussian with mean
  ``g_t^T theta`` and variance ``sigma^2 g_t^T g_t``, so its score is
  ``psi_t = g_t g_t^T eps_t / (sigma^2 g_t^T g_t) = M_t eps_t / sigma^2``
  (eq. 5.9's ``B^T (B B^T)^-1 B eps``), at every step. Only the part of the
  exploration that changes the movement enters, and the score of a basis
  function is weighted by how active it is at each step; summed over time it
  is no longer proportional to the parameter perturbation, so eNAC's
  regression (eq. 5.16) is a preconditioned estimate, not FD's.
* ``"parameter"``: the score of the exploration distribution in parameter
  space, ``psi_t = onset_t * eps_t / sigma^2`` (:func:`step_scores`), each
  draw counted once at the step it is introduced:

  * ``per_step``: ``eps_t`` at every step;
  * ``constant``: the single draw, at step 0;
  * ``active_basis``: the draw of basis ``b``, at the first step where ``b``
    is the most active basis function (it is held, and so decided, from then
    on).

  For ``per_step`` and ``constant`` noise this is the exact score of the
  exploration distribution, so REINFORCE, GPOMDP and FD are unbiased
  estimates of ``grad_theta E[J(theta + eps)]`` (checked against the analytic
  gradient in ``tests/test_policy_gradient.py``), and the control cost
  ``1/2 theta_t^T R theta_t``, which depends on all of ``theta_t``, is seen.
  Its summed score is linear in the perturbation, which makes eNAC's
  regression FD's with rescaled columns.

For ``active_basis`` noise ``theta`` also enters the rollout where a basis is
*not* the most active one and that part of the gradient is not seen by any
likelihood-ratio estimator: the thesis's trick trades that (small, ``g`` is
small there) bias for much lower variance.

Gradient learners (``fd``, ``reinforce``, ``gpomdp``, ``enac``) share
:class:`PGConfig`, :class:`PGParams`, :class:`PGState` and
:func:`make_gradient_learner`: each supplies only its estimator
``(batch, ctx) -> gradient [D, B]`` of the expected cost, and the step
``theta <- theta + optax_update(gradient)`` goes through optax (plain SGD,
what the thesis used, is the default; the update descends the cost).

Invalid (NaN / inf) rollouts get zero weight in every estimator: sums run
over ``valid`` rollouts only and divide by their count.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from pijax import _validate
from pijax.exploration import (
    HELD_MODES,
    NOISE_MODES,
    Noise,
    annealed_sigma,
    make_held_sampler,
    make_sampler,
    most_active_mask,
    noise_pattern,
)
from pijax.learner import (
    THESIS_ROLLOUTS,
    Batch,
    HeldNoise,
    Learner,
    Samples,
    build_learner,
)
from pijax.task import (
    EpisodicTask,
    constant_basis,
    cost_to_go,
    forcing_coefficients,
)

SCORES = ("projected", "parameter")
COSTS_TO_GO = ("average", "sum")

# optax optimizers selectable by name: ``name -> (learning_rate -> transform)``.
OPTIMIZERS: dict[str, Callable[[jax.Array], optax.GradientTransformation]] = {
    "sgd": optax.sgd,
    "momentum": lambda lr: optax.sgd(lr, momentum=0.9),
    "adam": optax.adam,
    "rmsprop": optax.rmsprop,
}


@dataclasses.dataclass(frozen=True)
class PGConfig:
    """Static settings of a gradient learner.

    Attributes:
        n_rollouts: new rollouts ``K`` per update (>= 2).
        noise_mode: see :mod:`pijax.exploration`.
        optimizer: key of :data:`OPTIMIZERS` (thesis: plain SGD).
        per_block: ``fd`` and ``enac`` only: solve their regression per
            parameter block (DOF), i.e. a block-diagonal Fisher matrix for
            eNAC, so that ``K > B`` rollouts suffice instead of ``K > D B``.
            The other learners ignore it (their estimates are per parameter).
        score: ``"projected"`` (eq. 5.9) or ``"parameter"`` (module doc);
            ``fd`` ignores it (it regresses on the perturbation).
        cost_to_go: ``gpomdp`` only: ``"average"``, eq. 5.10's
            ``R_i = 1/(N - i) sum_{j >= i} r_j``, or ``"sum"``.
        structured: take the structured-noise fast path where it applies
            (held noise mode, a task with a constant basis), as PI2 does:
            the estimators then work on ``[K, N, D]`` coefficients and
            ``[K, D, B]`` draws, never on ``[K, N, D, B]`` tensors. ``False``
            forces the reference path; both give the same estimate.
    """

    n_rollouts: int = THESIS_ROLLOUTS
    noise_mode: str = "active_basis"
    optimizer: str = "sgd"
    per_block: bool = True
    score: str = "projected"
    cost_to_go: str = "average"
    structured: bool = True

    def __post_init__(self):
        if self.n_rollouts < 2:
            raise ValueError(
                f"a policy-gradient update needs at least 2 rollouts, "
                f"got {self.n_rollouts}"
            )
        if self.noise_mode not in NOISE_MODES:
            raise ValueError(
                f"unknown noise_mode {self.noise_mode!r}; "
                f"valid: {', '.join(NOISE_MODES)}"
            )
        if self.optimizer not in OPTIMIZERS:
            raise ValueError(
                f"unknown optimizer {self.optimizer!r}; "
                f"valid: {', '.join(sorted(OPTIMIZERS))}"
            )
        if self.score not in SCORES:
            raise ValueError(
                f"unknown score {self.score!r}; valid: {', '.join(SCORES)}"
            )
        if self.cost_to_go not in COSTS_TO_GO:
            raise ValueError(
                f"unknown cost_to_go {self.cost_to_go!r}; "
                f"valid: {', '.join(COSTS_TO_GO)}"
            )


class PGParams(NamedTuple):
    """Sweepable numbers of a gradient learner (arrays; ``vmap`` over them).

    Attributes:
        noise: exploration std ``sigma``: scalar, ``[D]`` or ``[D, B]``.
        lr: learning rate of the optax optimizer.
        decay: noise annealing ``sigma_n = sigma decay^n`` (1: none).
    """

    noise: jax.Array
    lr: jax.Array
    decay: jax.Array = jnp.asarray(1.0)


def _check_positive(algo: str, name: str, value, allow_zero: bool = False):
    arr = np.asarray(value, float)  # NumPy: validation compiles nothing
    bad = ~np.isfinite(arr) | ((arr < 0) if allow_zero else (arr <= 0))
    if np.any(bad):
        rel = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{algo} {name} must be finite and {rel}, got {value}")
    return jnp.asarray(value, float)


def pg_params(
    noise: Noise = 0.1,
    lr: float = 1e-7,
    decay: float = 1.0,
    algo: str = "policy gradient",
    task: EpisodicTask | None = None,
) -> PGParams:
    """Build :class:`PGParams`, refusing impossible values before any work
    (``noise``'s shape against ``task``'s DOF and basis when given).

    ``noise`` and ``lr`` (SGD on the cost: in ``theta`` units per cost unit)
    are to be tuned per task and learner, as the thesis did
    (``configs/tuned/``); the defaults are the CLI's. Traced values (inside
    ``jit`` / ``vmap``) are not checked.
    """
    if not _validate.concrete(noise, lr, decay):
        return PGParams(*(jnp.asarray(v, float) for v in (noise, lr, decay)))
    _validate.noise(noise, task, f"{algo} noise")
    for name, v in (("learning rate", lr), ("decay", decay)):
        _validate.as_array(f"{algo} {name}", v)
    noise = _check_positive(algo, "noise", noise)
    lr = _check_positive(algo, "learning rate", lr)
    decay = _check_positive(algo, "decay", decay)
    if float(decay) > 1:
        raise ValueError(f"{algo} decay must be in (0, 1], got {float(decay)}")
    return PGParams(noise, lr, decay)


class PGState(NamedTuple):
    """State of a gradient learner.

    Attributes:
        theta: ``[D, B]`` current parameters.
        key: PRNG key.
        n_update: updates done (noise annealing).
        opt_state: the optax optimizer state.
    """

    theta: jax.Array
    key: jax.Array
    n_update: jax.Array
    opt_state: optax.OptState


class PGInfo(NamedTuple):
    """Diagnostics: ``grad: [D, B]`` the estimate used, ``sigma: []`` noise."""

    grad: jax.Array
    sigma: jax.Array


class EstimatorContext(NamedTuple):
    """What an estimator may use besides the batch.

    Attributes:
        theta: ``[D, B]`` current parameters.
        sigma: ``[D, B]`` exploration std of this batch.
        onset: ``[N, D, B]`` static mask of the steps that introduce noise.
        per_block, score, cost_to_go: see :class:`PGConfig`.
        basis: the task's constant ``g_t: [N, D, B]`` on the fast path (the
            batch then holds ``held`` and ``forcing``), else ``None``.
    """

    theta: jax.Array
    sigma: jax.Array
    onset: jax.Array
    per_block: bool
    score: str = "projected"
    cost_to_go: str = "average"
    basis: jax.Array | None = None


# --------------------------------------------------------------------------
# exploration: where the noise enters, scores, perturbations
# --------------------------------------------------------------------------


def noise_onset(mode: str, activation: jax.Array) -> jax.Array:
    """``[N, D, B]`` mask of the steps at which each noise draw first acts.

    ``per_step``: every step; ``constant``: step 0; ``active_basis``: the first
    step where the basis function is the most active one (never, for a basis
    that is never the most active: its draw has no effect).
    """
    n = activation.shape[0]
    if mode == "per_step":
        return jnp.ones_like(activation)
    if mode == "constant":
        first = (jnp.arange(n) == 0).astype(activation.dtype)
        return jnp.broadcast_to(first[:, None, None], activation.shape)
    if mode == "active_basis":
        mask = most_active_mask(activation)
        return mask * (jnp.cumsum(mask, axis=0) == 1)
    raise ValueError(f"unknown noise mode {mode!r}; valid: {', '.join(NOISE_MODES)}")


def broadcast_sigma(sigma: jax.Array, shape: tuple[int, int]) -> jax.Array:
    """A scalar, ``[D]`` or ``[D, B]`` std as ``[D, B]`` (as :func:`sample_eps`)."""
    sigma = jnp.asarray(sigma)
    if sigma.ndim == 1:
        sigma = sigma[:, None]
    return jnp.broadcast_to(sigma, shape)


def step_scores(eps: jax.Array, onset: jax.Array, sigma: jax.Array) -> jax.Array:
    """Per-step score ``psi_t = d log p / d theta``, ``[K, N, D, B]`` (eqs 5.8-5.9).

    Args:
        eps: ``[K, N, D, B]`` exploration relative to ``theta``.
        onset: ``[N, D, B]`` from :func:`noise_onset`.
        sigma: ``[D, B]`` exploration std (> 0).
    """
    return onset * eps / sigma**2


def projected_scores(basis: jax.Array, eps: jax.Array, sigma: jax.Array):
    """Per-step score of the action ``a_t = g_t^T theta_t`` (eq. 5.9),
    ``psi_t = g_t g_t^T eps_t / (sigma^2 g_t^T g_t)``, ``[K, N, D, B]``.

    Args:
        basis: ``[K, N, D, B]`` basis vectors ``g_t``.
        eps: ``[K, N, D, B]`` exploration.
        sigma: ``[D, B]`` exploration std (> 0).

    Steps where ``g_t = 0`` have score 0.
    """
    gg = jnp.sum(basis * basis, axis=-1, keepdims=True)
    ge = jnp.sum(basis * eps, axis=-1, keepdims=True)
    coef = jnp.where(gg > 0, ge / jnp.where(gg > 0, gg, 1.0), 0.0)
    return basis * coef / sigma**2


def scores(batch: Batch, ctx: EstimatorContext) -> jax.Array:
    """Per-step scores ``[K, N, D, B]`` of ``ctx.score`` (module doc)."""
    if ctx.score == "projected":
        return projected_scores(batch.basis, batch.eps, ctx.sigma)
    return step_scores(batch.eps, ctx.onset, ctx.sigma)


def summed_scores(batch: Batch, ctx: EstimatorContext) -> jax.Array:
    """``sum_t psi_t`` of :func:`scores`, ``[K, D, B]`` (both paths).

    On the fast path the projected score sums as ``sum_t g_t c_t / sigma^2``
    and the parameter score as ``z [the draw acts] / sigma^2``: the onset of a
    held draw is one step, where its pattern is 1.
    """
    if ctx.basis is None:
        return jnp.sum(scores(batch, ctx), axis=1)
    if ctx.score == "projected":
        c = forcing_coefficients(batch.forcing, ctx.basis, ctx.theta)[0]
        return jnp.einsum("knd,ndb->kdb", c, ctx.basis) / ctx.sigma**2
    return perturbations(batch, ctx) / ctx.sigma**2


def scores_times(
    batch: Batch, ctx: EstimatorContext, value: jax.Array, w: jax.Array
) -> jax.Array:
    """GPOMDP's ``sum_t psi_t (value_t - b_t)`` per roll-out, ``[K, D, B]``.

    ``value: [K, N]`` (the costs-to-go of eq. 5.10), ``w: [K]`` valid weights;
    ``b_t`` is :func:`optimal_baseline` of each component's per-step score
    (eq. 5.13). The fast path keeps everything per ``[K, N, D]``: the projected
    score ``g_t c_t`` has the baseline ``<c^2 value> / <c^2>`` in every basis
    component; a held draw's parameter score acts at its onset step only.
    """
    if ctx.basis is None:
        psi = scores(batch, ctx)  # [K, N, D, B]
        b = optimal_baseline(psi, value, w)  # [N, D, B]
        return jnp.sum(psi * (value[:, :, None, None] - b), axis=1)
    if ctx.score == "projected":
        c = forcing_coefficients(batch.forcing, ctx.basis, ctx.theta)[0]
        b = optimal_baseline(c, value[:, :, None], w)  # [N, D]
        terms = c * (value[:, :, None] - b)
        return jnp.einsum("knd,ndb->kdb", terms, ctx.basis) / ctx.sigma**2
    z = perturbations(batch, ctx)  # [K, D, B]
    v_on = jnp.einsum("kn,ndb->kdb", value, ctx.onset)  # value at the onset step
    b = optimal_baseline(z, v_on, w)
    return z * (v_on - b) / ctx.sigma**2


def perturbations(batch: Batch, ctx: EstimatorContext) -> jax.Array:
    """:func:`perturbation` of the batch, ``[K, D, B]`` (both paths).

    On the fast path the held draw itself, where it acts at all.
    """
    if ctx.basis is None:
        return perturbation(batch.eps, ctx.onset)
    acts = jnp.sum(ctx.onset, axis=0) > 0
    return jnp.where(acts, batch.held.centre - ctx.theta + batch.held.z, 0.0)


def perturbation(eps: jax.Array, onset: jax.Array) -> jax.Array:
    """Parameter perturbation ``delta theta`` of each rollout, ``[K, D, B]``.

    The draw itself for held noise; the time mean of ``eps`` for ``per_step``.
    """
    count = jnp.sum(onset, axis=0)
    return jnp.sum(onset * eps, axis=1) / jnp.where(count > 0, count, 1.0)


def costs_to_go(batch: Batch, average: bool = False) -> jax.Array:
    """Cost-to-go ``[K, N]`` of eq. 5.10.

    ``S_t = phi + sum_{j >= t} (q_j + control_j)``; with ``average`` the
    thesis's ``R_t = S_t / (N - t)`` (the terminal cost counted as one more
    term of the sum).
    """
    r = batch.q + batch.control
    S = batch.phi[:, None] + cost_to_go(r)
    if average:
        n = r.shape[1]
        S = S / (n - jnp.arange(n, dtype=S.dtype))
    return S


def valid_weights(batch: Batch) -> tuple[jax.Array, jax.Array]:
    """``(w [K], n)``: 1 for valid rollouts, 0 otherwise, and ``max(#valid, 1)``."""
    w = batch.valid.astype(batch.q.dtype)
    return w, jnp.maximum(jnp.sum(w), 1.0)


def returns(batch: Batch) -> jax.Array:
    """Total costs ``R(tau)`` with invalid rollouts set to 0 (they have weight 0)."""
    return jnp.where(batch.valid, batch.cost, 0.0)


def _bcast(w: jax.Array, like: jax.Array) -> jax.Array:
    return w.reshape(w.shape + (1,) * (like.ndim - w.ndim))


def optimal_baseline(score: jax.Array, value: jax.Array, w: jax.Array) -> jax.Array:
    """Per-component variance-minimising baseline (eqs 5.4 and 5.13).

    ``b = <score^2 value> / <score^2>`` over rollouts (axis 0), with ``value``
    broadcast against ``score``. (The thesis typesets eq. 5.4 as
    ``<(R score)^2> / <score>`` and eq. 5.13 with ``<score>`` in the
    denominator; the derivation above them, and Peters & Schaal 2008, give
    ``<score^2>``.) Components with no score get baseline 0.
    """
    s2 = _bcast(w, score) * score**2
    num = jnp.sum(s2 * _bcast(value, score), axis=0)
    den = jnp.sum(s2, axis=0)
    return jnp.where(den > 0, num / jnp.where(den > 0, den, 1.0), 0.0)


def weighted_lstsq(X: jax.Array, y: jax.Array, w: jax.Array) -> jax.Array:
    """Minimum-norm solution of ``min_beta sum_k w_k (X_k beta - y_k)^2``.

    ``X: [K, P]``, ``y: [K]``, ``w: [K]`` (0 for rows to ignore); returns ``[P]``.
    Uses the pseudo-inverse of ``X^T W X`` so that rank deficiency (too few
    valid rows) gives a finite answer rather than NaN.
    """
    Xw = X * w[:, None]
    # normalise columns so the pseudo-inverse cut-off is scale free
    scale = jnp.sqrt(jnp.sum(Xw * X, axis=0))
    scale = jnp.where(scale > 0, scale, 1.0)
    Xs = X / scale
    A = (Xs * w[:, None]).T @ Xs
    beta = jnp.linalg.pinv(A, hermitian=True) @ ((Xs * w[:, None]).T @ y)
    return beta / scale


# --------------------------------------------------------------------------
# the learner
# --------------------------------------------------------------------------

Estimator = Callable[[Batch, EstimatorContext], jax.Array]


def make_gradient_learner(
    name: str,
    estimator: Estimator,
    config: PGConfig,
    task: EpisodicTask,
    totals: str = "score",
) -> Learner:
    """A :class:`Learner` that descends ``estimator``'s gradient through optax.

    Args:
        name: registry name.
        estimator: ``(batch, ctx) -> [D, B]`` estimate of the gradient of the
            expected cost (eNAC: the natural gradient).
        config: static settings.
        task: the task (shapes and activations are taken from it).
        totals: whether the estimator can run on total costs only
            (:func:`pijax.learner.tell_costs`): ``"always"`` (FD), ``"score"``
            (when the score can be formed: ``score="parameter"`` or a task
            with a constant basis) or ``"never"`` (per-step costs, GPOMDP).
    """
    activation = jnp.asarray(task.activation)
    shape = task.spec.theta_shape
    onset = noise_onset(config.noise_mode, activation)
    make_opt = OPTIMIZERS[config.optimizer]
    K = config.n_rollouts
    basis = constant_basis(task)
    fast = config.structured and config.noise_mode in HELD_MODES and basis is not None
    if fast:  # held draws [K, D, B] (module doc of pijax.pi2)
        held = make_held_sampler(config.noise_mode, activation)
        pattern = jnp.asarray(noise_pattern(config.noise_mode, activation))
        basis = jnp.asarray(basis, activation.dtype)
    else:
        basis = None
        sample_eps = make_sampler(config.noise_mode, activation)  # built once

    def sigma(state, params):
        return annealed_sigma(
            params.noise, params.decay, state.n_update, activation.dtype
        )

    def init(key, theta0, params: PGParams) -> PGState:
        theta0 = jnp.asarray(theta0, activation.dtype)
        opt_state = make_opt(params.lr).init(theta0)
        return PGState(theta0, key, jnp.zeros((), jnp.int32), opt_state)

    def ask(state: PGState, params: PGParams):
        key, sub = jax.random.split(state.key)
        if fast:
            z = held(sub, sigma(state, params), K)
            centre = jnp.broadcast_to(state.theta, z.shape)
            samples = Samples(None, None, HeldNoise(centre, z), pattern)
        else:
            eps = sample_eps(sub, sigma(state, params), K)
            samples = Samples(theta_t=state.theta + eps, eps=eps)
        return state._replace(key=key), samples

    def tell(state: PGState, params: PGParams, batch: Batch):
        sig = broadcast_sigma(sigma(state, params), shape).astype(activation.dtype)
        ctx = EstimatorContext(
            state.theta,
            sig,
            onset,
            config.per_block,
            config.score,
            config.cost_to_go,
            basis,
        )
        grad = estimator(batch, ctx)
        grad = jnp.where(jnp.isfinite(grad), grad, 0.0)
        updates, opt_state = make_opt(params.lr).update(
            grad, state.opt_state, state.theta
        )
        new = PGState(
            theta=optax.apply_updates(state.theta, updates),
            key=state.key,
            n_update=state.n_update + 1,
            opt_state=opt_state,
        )
        return new, PGInfo(grad=grad, sigma=jnp.mean(sig))

    from_totals = totals == "always" or (
        totals == "score"
        and (config.score == "parameter" or constant_basis(task) is not None)
    )
    return build_learner(name, K, task, init, ask, tell, from_totals)
