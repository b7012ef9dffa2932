"""MPPI: model predictive path-integral control (Williams et al., 2017).

Information-theoretic MPC (Williams, Wagener, Goldfain, Drews, Rehg, Boots,
Theodorou, ICRA 2017, Alg. 2) on the same :class:`pijax.trajopt.Problem` as the
DDP family and :mod:`pijax.pi_control`, and in the same receding-horizon loop
(:func:`pijax.trajopt.mpc.closed_loop`). Per control step and iteration:

    eps_k ~ N(0, diag(noise^2)) per step (white, or interpolated between knots),
    v_k = clip(U + eps_k)                                      [K, T, m]
    S_k = J(v_k) = phi(x_T) + sum_t dt l(x_t, v_k,t)          (the Problem's cost)
    P = softmax(-S / lambda)                                  (pijax.weighting)
    U <- clip(U + smooth(sum_k P_k (v_k - U)))

then the first control is applied, the plan shifted (warm start). ``S`` is the
Problem's own cost of the sampled controls (its control cost included): the
exploration-variance ``nu -> inf`` form of Williams et al.'s ``S~``, the same
path cost as :mod:`pijax.pi_control` uses with an automatic temperature, so
MPPI needs neither control-affine dynamics nor a quadratic control cost. The
temperature is ``lambda`` or chosen per step for an effective sample size of
``ess * K`` (or PI2's ``h``): :func:`pijax.pi_control.path_weights`, the one
softmax-with-temperature of pijax. ``smoothing`` (an odd window >= 5) applies
a quadratic Savitzky-Golay filter along time to the update, as Williams et al.
do; 0 switches it off.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from pijax.pi_control import interpolation_matrix, path_weights
from pijax.trajopt.mpc import closed_loop, shift
from pijax.trajopt.problem import Problem, rollout, step, trajectory_cost
from pijax.weighting import effective_sample_size


@dataclasses.dataclass(frozen=True)
class MPPIConfig:
    """Static settings.

    Attributes:
        n_samples: ``K`` sampled control sequences per update (>= 2).
        iterations: updates per control step (1 in Williams et al.).
        smoothing: Savitzky-Golay window (odd, >= 5) for the update; 0: off.
        knot_spacing: 0: white noise per step (Williams et al.); ``k >= 2``:
            noise linearly interpolated between knots every ``k`` steps (same
            per-step standard deviation), smooth exploration.
    """

    n_samples: int = 256
    iterations: int = 1
    smoothing: int = 0
    knot_spacing: int = 0

    def __post_init__(self):
        if self.n_samples < 2:
            raise ValueError(f"n_samples must be >= 2, got {self.n_samples}")
        if self.iterations < 1:
            raise ValueError(f"iterations must be >= 1, got {self.iterations}")
        if self.knot_spacing < 0 or self.knot_spacing == 1:
            raise ValueError(
                f"knot_spacing must be 0 (white) or >= 2, got {self.knot_spacing}"
            )
        if self.smoothing and (self.smoothing < 5 or self.smoothing % 2 == 0):
            raise ValueError(
                f"smoothing must be 0 (off) or an odd window >= 5, got {self.smoothing}"
            )


class MPPIParams(NamedTuple):
    """Sweepable numbers.

    Attributes:
        noise: ``[m]`` exploration standard deviation per control.
        lam: temperature ``lambda`` (when ``ess = h = 0``).
        ess: if > 0, the temperature giving an effective sample size of
            ``ess * K`` (a fraction in (0, 1)).
        h: if > 0 (and ``ess = 0``), PI2's temperature ``(max S - min S) / h``.
    """

    noise: jax.Array
    lam: jax.Array
    ess: jax.Array = jnp.asarray(0.0)
    h: jax.Array = jnp.asarray(0.0)


def mppi_params(
    noise: float | Sequence[float], lam: float = 1.0, ess: float = 0.0, h: float = 0.0
) -> MPPIParams:
    """Validated :class:`MPPIParams` (NumPy checks: nothing is compiled)."""
    noise_np = np.atleast_1d(np.asarray(noise, float))
    if not np.all(np.isfinite(noise_np) & (noise_np > 0)):
        raise ValueError(f"noise must be finite and > 0, got {noise}")
    if not (np.isfinite(lam) and lam > 0):
        raise ValueError(f"lambda must be finite and > 0, got {lam}")
    if not (np.isfinite(ess) and 0 <= ess < 1):
        raise ValueError(f"ess must be in [0, 1) (0: off), got {ess}")
    if not (np.isfinite(h) and h >= 0):
        raise ValueError(f"h must be finite and >= 0, got {h}")
    return MPPIParams(
        jnp.asarray(noise_np, float), *(jnp.asarray(v, float) for v in (lam, ess, h))
    )


class MPPIState(NamedTuple):
    """``U: [T, m]`` nominal control sequence and the ``key``."""

    U: jax.Array
    key: jax.Array


class MPPIInfo(NamedTuple):
    """Per-update diagnostics: weighted mean path cost, ESS, temperature and
    samples with non-finite cost (zero weight)."""

    cost: jax.Array
    ess: jax.Array
    temperature: jax.Array
    nan_samples: jax.Array


class MPPIResult(NamedTuple):
    """Closed loop: ``X: [N+1, n]``, ``U: [N, m]`` applied controls, ``ess``
    and ``temperature`` ``[N]`` of the last update at each step."""

    X: jax.Array
    U: jax.Array
    ess: jax.Array
    temperature: jax.Array


class MPPI(NamedTuple):
    """``init(key, U0)``, ``update(state, x, params, problem_params)`` and
    ``mpc(key, x0, U0, params, problem_params, n_steps, plant=None)``."""

    config: MPPIConfig
    init: object
    update: object
    mpc: object


def savgol_matrix(T: int, window: int) -> np.ndarray:
    """``[T, T]`` quadratic Savitzky-Golay smoother (windows shifted inside
    ``[0, T)`` at the ends); the identity for ``window = 0``."""
    if window == 0 or T < window:
        return np.eye(T)
    Sm = np.zeros((T, T))
    half = window // 2
    for t in range(T):
        lo = min(max(t - half, 0), T - window)
        idx = np.arange(lo, lo + window)
        V = np.vander(idx - t, 3, increasing=True)  # [1, s, s^2] around t
        Sm[t, idx] = np.linalg.pinv(V)[0]  # value of the fit at s = 0
    return Sm


def make_mppi(config: MPPIConfig, problem: Problem) -> MPPI:
    """Build MPPI for ``problem`` (its ``horizon`` is the planning horizon)."""
    T, m = problem.horizon, problem.n_control
    smoother = savgol_matrix(T, config.smoothing)
    knots = interpolation_matrix(T, config.knot_spacing)

    def init(key, U0) -> MPPIState:
        U0 = jnp.asarray(U0, float)
        if U0.shape != (T, m):
            raise ValueError(f"U0 must be [{T}, {m}], got {U0.shape}")
        return MPPIState(U0, key)

    def path_cost(x, V, pp):
        return trajectory_cost(problem, rollout(problem, x, V, pp), V, pp)

    def update(state: MPPIState, x, params: MPPIParams, pp):
        lower, upper = problem.bounds(state.U.dtype)
        key, sub = jax.random.split(state.key)
        z = jax.random.normal(sub, (config.n_samples, knots.shape[1], m))
        z = jnp.einsum("tj,kjm->ktm", jnp.asarray(knots, z.dtype), z)
        eps = params.noise * z
        V = jnp.clip(state.U + eps.astype(state.U.dtype), lower, upper)
        S = jax.vmap(lambda v: path_cost(x, v, pp))(V)  # [K]
        valid = jnp.isfinite(S)
        P, temp = path_weights(S[:, None], S[:, None], params, valid)
        P = P[:, 0]
        dU = jnp.einsum("k,ktm->tm", P, jnp.where(valid[:, None, None], V - state.U, 0))
        if config.smoothing:
            dU = jnp.asarray(smoother, dU.dtype) @ dU
        U = jnp.clip(state.U + dU, lower, upper)
        info = MPPIInfo(
            cost=jnp.sum(P * jnp.where(valid, S, 0.0)),
            ess=effective_sample_size(P),
            temperature=temp[0],
            nan_samples=jnp.sum(~valid).astype(jnp.int32),
        )
        return MPPIState(U, key), info

    def mpc(key, x0, U0, params: MPPIParams, pp, n_steps: int, plant=None):
        """Receding horizon over ``n_steps`` (:func:`closed_loop`); ``plant(x, u,
        t) -> x_next`` defaults to the model's step. Returns :class:`MPPIResult`."""

        def replan(s, x, t):
            s, info = jax.lax.scan(
                lambda s_, _: update(s_, x, params, pp),
                s,
                None,
                length=config.iterations,
            )
            u = s.U[0]
            s = s._replace(U=shift(s.U))
            return s, u, (info.ess[-1], info.temperature[-1])

        def model(x, u, t):
            return step(problem, x, u, t, pp)

        X, U, (ess, temp) = closed_loop(
            replan, model if plant is None else plant, x0, init(key, U0), n_steps
        )
        return MPPIResult(X, U, ess, temp)

    return MPPI(config, init, update, mpc)
