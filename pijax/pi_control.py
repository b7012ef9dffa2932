"""Path-integral stochastic optimal control for general systems (thesis chapter 4).

Systems (eq. 4.2) ``dx = (f(x) + G(x) u) dt + B(x) dw`` with cost (eq. 4.3)
``q(x) + 1/2 u^T R u`` and terminal cost ``phi``. The state is partitioned into
directly actuated rows ``x^(c)`` (where ``G`` has non-zero rows) and the rest
(4.2); ``G^(c)``, ``C^(c)`` are the actuated rows.

The controller takes the same :class:`pijax.trajopt.Problem` as the DDP family
(``dynamics(x, u, t, params)`` continuous drift, ``cost(x, u, t, params)``
rate, ``terminal_cost(x, params)``) and reads ``f = dynamics(x, 0)``,
``G = d dynamics / du``, ``q = cost(x, 0)`` and ``R = d^2 cost / du^2`` from it;
a problem that is not control-affine with quadratic control cost is refused.

Sampling (the path-integral condition ``lambda R^-1 = Sigma_eps``, 4.1): the
control-channel noise ``eps_t`` has covariance ``lambda R^-1 / dt`` in the
actuated directions (``G^(c) eps ~ N(0, lambda H / dt)``, ``H = G^(c) R^-1
G^(c)T``), Euler-Maruyama ``x_{t+1} = x_t + (f + G (u_bar_t + eps_t)) dt``.

Per time step ``i`` and sample ``k``, Table 4.1's generalised path cost is

    S~(tau_i) = phi + sum_{j>=i} q_j dt
                + 1/2 sum_{j>=i} |x^(c)_{j+1} - x^(c)_j)/dt - f^(c)_j|^2_{H_s^-1} dt
                + lambda/2 sum_{j>=i} log |lambda H_s(x_j)|          (eq. 4.25)

and ``P(tau_i) = exp(-S~/lambda) / integral`` (eq. 4.27) is a density over
paths. Evaluated by Monte Carlo with paths sampled from the diffusion driven by
the current controls ``u_bar + eps`` (``u_bar = 0``: the passive dynamics of
Table 4.1; ``u_bar`` = the current plan: the iterative form 4.6, eqs
4.36-4.42), the weights are ``exp(-S~/lambda)`` divided by the sampling
density. The kinetic and log-determinant terms of the noise cancel exactly
against that density (the Feynman-Kac form 4.39), leaving

    S_eff(tau_i) = phi + sum_{j>=i} [q_j + (G^(c) u_bar)^T H_s^-1 G^(c) eps_j] dt,
    P_k(tau_i) = exp(-S_eff / lambda) / sum_k,                       (eq. 4.27)
    u_L = R^-1 G^(c)T H_s^-1 G^(c) (u_bar + eps)                     (eq. 4.28)
    u_i <- sum_k P_k(tau_i) u_L,k                                    (eq. 4.26)

(``G (u_bar + eps) dt`` is the sampled ``G dw``: the deviation of the path
from the passive drift; for ``H_s = H`` and ``u_bar`` in the range of
``R^-1 G^T`` this is ``u_bar + sum_k P eps``).

(for ``u_bar = 0`` the weights are exactly Feynman-Kac's ``exp(-(phi + sum q
dt) / lambda)``). ``S~`` itself is reported in the info. Special cases (4.4): a
square invertible ``G^(c)`` gives ``u_L = u_bar + eps`` (eq. 4.32); a state-independent
``G`` (``state_dependent_G=False``) lets the projection be computed once.

Box-bounded controls (``problem.lower/upper``): the sampled control is clipped
before it is applied, and the clipped deviation is what enters the weights and
the local controls, so the new controls (a convex combination of applied ones
when ``u_L = u_bar + eps``) stay inside the box.

Risk sensitivity (4.7 with 2.4): with disturbance matrix ``C`` (``dx += sqrt(
eps/gamma) C L dw``, ``Sigma_d = L L^T``) and risk parameter ``gamma``, the
quadratic term of the HJB becomes ``M = G R^-1 G^T - C Sigma_d C^T / gamma``
(eq. 2.118), and the path-integral form holds iff the sampling covariance is
``lambda M`` with ``lambda M > 0`` (eqs 4.56-4.59). So ``H_s = H - C^(c)
Sigma_d C^(c)T / gamma`` replaces ``H`` above; a setting with ``H_s`` not
positive definite is refused before any work (``gamma = inf``: risk neutral).
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

MODES = ("iterative", "passive")


@dataclasses.dataclass(frozen=True)
class PIControlConfig:
    """Static settings.

    Attributes:
        n_samples: ``K`` sampled trajectories per iteration (>= 2).
        mode: ``"iterative"`` (4.6) or ``"passive"`` (Table 4.1 from ``u_bar``
            = the initial controls, no re-sampling around updated controls:
            every iteration re-estimates from the same sampling distribution).
        state_dependent_G: ``G`` (and ``C``) depend on the state: recompute the
            projection and the ``log |H|`` term along each path.
        risk_sensitive: use the disturbance matrix and ``gamma`` (4.7).
    """

    n_samples: int = 256
    mode: str = "iterative"
    state_dependent_G: bool = True
    risk_sensitive: bool = False

    def __post_init__(self):
        if self.n_samples < 2:
            raise ValueError(f"n_samples must be >= 2, got {self.n_samples}")
        if self.mode not in MODES:
            raise ValueError(f"unknown mode {self.mode!r}; valid: {', '.join(MODES)}")


class PIControlParams(NamedTuple):
    """Sweepable numbers.

    Attributes:
        lam: temperature ``lambda`` (``lambda R^-1 = Sigma_eps`` sets the noise).
        gamma: risk parameter (``inf``: risk neutral).
        h: if > 0, weight with ``exp(-h (S - min S) / (max S - min S))`` per
            time step instead of ``exp(-S / lambda)`` - the automatic choice
            of the temperature of eq. 6.27 (PI2), which keeps the weights from
            collapsing onto one sample when cost differences dwarf lambda;
            ``lambda`` then only sets the exploration noise. 0: exact 4.27.
    """

    lam: jax.Array
    gamma: jax.Array = jnp.asarray(jnp.inf)
    h: jax.Array = jnp.asarray(0.0)


def pi_control_params(lam, gamma=float("inf"), h=0.0) -> PIControlParams:
    """Validated :class:`PIControlParams` (NumPy checks: nothing is compiled)."""
    if not (np.isfinite(lam) and lam > 0):
        raise ValueError(f"lambda must be finite and > 0, got {lam}")
    if not gamma > 0:
        raise ValueError(f"gamma must be > 0 (inf for risk neutral), got {gamma}")
    if not (np.isfinite(h) and h >= 0):
        raise ValueError(f"h must be finite and >= 0, got {h}")
    return PIControlParams(
        jnp.asarray(lam, float), jnp.asarray(gamma, float), jnp.asarray(h, float)
    )


class PIControlState(NamedTuple):
    """``U: [T, m]`` current controls, ``key``, ``iteration``."""

    U: jax.Array
    key: jax.Array
    iteration: jax.Array


class PIControlInfo(NamedTuple):
    """Per-iteration diagnostics.

    Attributes:
        cost: deterministic cost of the new controls from ``x0``.
        path_cost: mean generalised path cost ``S~(tau_0)`` (Table 4.1) of the
            valid samples.
        nan_samples: samples with non-finite cost (zero weight).
        ess: effective sample size ``1 / sum P^2`` at ``t_0``.
        risk_violations: steps where ``lambda H_s`` was not positive definite
            along a sampled path (state-dependent problems only).
    """

    cost: jax.Array
    path_cost: jax.Array
    nan_samples: jax.Array
    ess: jax.Array
    risk_violations: jax.Array


class ControlAffine(NamedTuple):
    """The pieces of eqs 4.2-4.3 read from a Problem.

    ``step(x, u, t)`` is the discrete transition (Euler ``x + (f + G u) dt`` for
    continuous problems, the problem's own step, e.g. ``mjx.step``, when
    ``discrete``); ``G`` is the continuous-time control matrix
    (``d step / du / dt`` for discrete problems).
    """

    step: object  # (x, u, t) -> x_next
    G: object  # (x, t) -> [n, m]
    q: object  # (x, t) -> []
    R: jax.Array  # [m, m]
    C: object | None  # (x, t) -> [n, p] disturbance, or None


def control_affine(problem, params, x0, key, disturbance=None) -> ControlAffine:
    """Split ``problem`` into ``step, G, q, R`` and check that the split is exact.

    Raises:
        ValueError: if the dynamics are not affine in ``u`` or the cost is not
            ``q(x) + 1/2 u^T R u`` (checked at random points around ``x0``).
    """
    m, dt = problem.n_control, problem.dt
    zero = jnp.zeros(m, jnp.asarray(x0).dtype)

    if problem.discrete:

        def step(x, u, t):
            return problem.dynamics(x, u, t, params)

    else:

        def step(x, u, t):
            return x + dt * problem.dynamics(x, u, t, params)

    def G(x, t):
        return jax.jacfwd(lambda u: step(x, u, t))(zero) / dt

    def q(x, t):
        return problem.cost(x, zero, t, params)

    R = jax.hessian(lambda u: problem.cost(x0, u, 0, params))(zero)
    ks = jax.random.split(key, 4)
    for i in range(2):
        x = x0 + 0.3 * jax.random.normal(ks[2 * i], x0.shape, x0.dtype)
        u = jax.random.normal(ks[2 * i + 1], (m,), x0.dtype)
        lin = step(x, zero, 0) + dt * (G(x, 0) @ u)
        err = float(jnp.max(jnp.abs(step(x, u, 0) - lin)))
        scale = 1.0 + float(jnp.max(jnp.abs(lin)))
        if not err <= 1e-5 * scale:
            raise ValueError(
                f"dynamics are not control-affine (error {err:.3g}); "
                "path-integral control needs dx = (f(x) + G(x) u) dt (eq. 4.2)"
            )
        c_full = problem.cost(x, u, 0, params)
        c_err = float(jnp.abs(c_full - q(x, 0) - 0.5 * u @ R @ u))
        if not c_err <= 1e-6 * (1.0 + abs(float(c_full))):
            raise ValueError(
                f"cost is not q(x) + 1/2 u^T R u (error {c_err:.3g}); eq. 4.3 required"
            )
    if not bool(jnp.all(jnp.linalg.eigvalsh(R) > 0)):
        raise ValueError("control cost R must be positive definite")
    C = None
    if disturbance is not None:
        C = lambda x, t: disturbance(x, zero, t, params)  # noqa: E731
    elif problem.noise is not None:
        C = lambda x, t: problem.noise(x, zero, t, params)  # noqa: E731
    return ControlAffine(step, G, q, R, C)


def actuated_rows(G0, rtol: float = 1e-9) -> tuple[int, ...]:
    """Indices of the directly actuated states ``x^(c)`` (4.2): non-zero rows of G."""
    g = np.abs(np.asarray(G0)).max(axis=1)
    rows = tuple(int(i) for i in np.where(g > rtol * g.max())[0]) if g.max() > 0 else ()
    if not rows:
        raise ValueError("G is zero: nothing is actuated")
    return rows


def control_covariance(G, R_inv, C, gamma):
    """``Sigma_u`` with ``G Sigma_u G^T = H_s = G R^-1 G^T - C C^T / gamma``.

    The path-integral condition (4.56) puts the noise in the control channels,
    so the disturbance must lie in the range of ``G``: ``C = G D``, and
    ``Sigma_u = R^-1 - D D^T / gamma`` (eqs 2.118, 4.57).
    """
    if C is None:
        return R_inv
    D = jnp.linalg.pinv(G) @ C
    return R_inv - D @ D.T / gamma


def check_risk_condition(ca: ControlAffine, x0, params: PIControlParams):
    """Refuse settings that violate eq. 4.58 (``lambda H_s > 0`` on the range of
    G) or whose disturbance does not enter through the control channels."""
    G = ca.G(x0, 0)
    C = ca.C(x0, 0)
    resid = float(jnp.max(jnp.abs(G @ (jnp.linalg.pinv(G) @ C) - C)))
    if resid > 1e-8 * (1.0 + float(jnp.max(jnp.abs(C)))):
        raise ValueError(
            "the disturbance must enter through the control channels (C = G D) "
            "for the path-integral form to hold (thesis eq. 4.56)"
        )
    sig = control_covariance(G, jnp.linalg.inv(ca.R), C, params.gamma)
    ev = np.linalg.eigvalsh(np.asarray(params.lam * sig))
    if not np.all(ev > 0):
        raise ValueError(
            "risk-sensitive path-integral condition violated (thesis eq. 4.58): "
            "lambda (G R^-1 G^T - C C^T / gamma) must be positive definite, "
            f"eigenvalues in control space {np.round(ev, 6).tolist()}; increase "
            "gamma or the control authority"
        )


class PIController(NamedTuple):
    """The controller: ``init``, ``update`` (one iteration), ``solve``, ``mpc``,
    ``check`` (eq. 4.58 before any work) and the actuated ``rows``."""

    config: PIControlConfig
    init: object
    update: object
    solve: object
    mpc: object
    check: object
    rows: tuple


def make_pi_control(
    config: PIControlConfig, problem, params_problem, x0, disturbance=None
) -> PIController:
    """Build the controller for ``problem`` (shapes and the split are static).

    Args:
        config: static settings.
        problem: a :class:`pijax.trajopt.Problem` (continuous or discrete, e.g.
            one MJX step) that is control-affine with quadratic control cost.
        params_problem: the problem's own ``params`` pytree.
        x0: a representative start state (for the checks and the partition).
        disturbance: optional ``(x, u, t, params) -> [n, p]`` disturbance matrix
            ``C`` of risk sensitivity; defaults to ``problem.noise``.
    """
    x0 = jnp.asarray(x0, float)
    ca = control_affine(problem, params_problem, x0, jax.random.PRNGKey(0), disturbance)
    if config.risk_sensitive and ca.C is None:
        raise ValueError("risk_sensitive needs a disturbance matrix (problem.noise)")
    rows = actuated_rows(np.asarray(ca.G(x0, 0)))
    T, m, dt = problem.horizon, problem.n_control, problem.dt
    R_inv = jnp.linalg.inv(ca.R)
    lower, upper = problem.bounds(x0.dtype)
    risk = config.risk_sensitive
    # 4.4: a square invertible G^(c) with noise in the control channels gives
    # u_L = eps (eq. 4.32) - no projection to compute.
    square = len(rows) == m and not risk

    def pieces(x, t, gamma):
        """Sampling factor ``L``, weight matrix ``A = G^T H_s^+ G`` (control
        space), local-control map (eq. 4.28) and ``log |lambda Sigma_u|``."""
        G = ca.G(x, t)
        sig = control_covariance(G, R_inv, ca.C(x, t) if risk else None, gamma)
        L = jnp.linalg.cholesky(sig)
        if square:
            A = jnp.linalg.inv(sig)
            local = jnp.eye(m, dtype=x.dtype)  # eq. 4.32
        else:
            A = G.T @ jnp.linalg.pinv(G @ sig @ G.T) @ G
            local = R_inv @ A  # R^-1 G^T H_s^+ G, eq. 4.28
        sign, logdet = jnp.linalg.slogdet(sig)
        return L, A, local, logdet, sign

    def sample_path(x_init, U_bar, z, lam, gamma):
        """One sampled trajectory: per-step cost pieces and local controls."""
        const = None if config.state_dependent_G else pieces(x_init, 0, gamma)

        def step(x, inp):
            t, u_bar, z_t = inp
            L, A, local, logdet, sign = (
                const if const is not None else pieces(x, t, gamma)
            )
            eps = jnp.sqrt(lam / dt) * (L @ z_t)  # G eps ~ N(0, lambda H_s / dt)
            v = u_bar + eps
            if problem.bounded:  # box controls: the applied control is clipped
                v = jnp.clip(v, lower, upper)
                eps = v - u_bar
            q = ca.q(x, t)
            # Table 4.1 running terms of S~ for the path driven by u_bar + eps:
            # kinetic |x'^(c) - f^(c)|^2_{H_s^-1} = (u_bar + eps)^T A (u_bar + eps)
            tilde = (q + 0.5 * v @ A @ v) * dt + 0.5 * lam * (m * jnp.log(lam) + logdet)
            # minus lambda log(sampling density): the kinetic and log-det terms
            # of eps cancel, leaving q + u_bar^T A eps (+ a sample-independent
            # term, dropped). For u_bar = 0 this is Feynman-Kac (4.39).
            eff = (q + u_bar @ A @ eps) * dt
            bad = (sign <= 0).astype(jnp.int32)
            # eq. 4.28 with G dw = G (u_bar + eps) dt, the deviation from the
            # passive drift: u_L = R^-1 G^T H_s^+ G (u_bar + eps)
            return ca.step(x, v, t), (eff, tilde, local @ v, bad)

        ts = jnp.arange(T)
        xT, (eff, tilde, u_loc, bad) = jax.lax.scan(step, x_init, (ts, U_bar, z))
        phi = problem.terminal_cost(xT, params_problem)
        return eff, phi + jnp.sum(tilde), phi, u_loc, jnp.sum(bad)

    def deterministic_cost(x_init, U):
        from pijax.trajopt.problem import rollout, trajectory_cost

        X = rollout(problem, x_init, U, params_problem)
        return trajectory_cost(problem, X, U, params_problem)

    def init(key, U0) -> PIControlState:
        U0 = jnp.asarray(U0, float)
        if U0.shape != (T, m):
            raise ValueError(f"U0 must be [{T}, {m}], got {U0.shape}")
        return PIControlState(U0, key, jnp.zeros((), jnp.int32))

    def update(state: PIControlState, x_init, params: PIControlParams, U_sample=None):
        """One iteration; ``U_sample`` (passive mode) is the sampling nominal."""
        key, sub = jax.random.split(state.key)
        z = jax.random.normal(sub, (config.n_samples, T, m), x_init.dtype)
        nominal = state.U if U_sample is None else U_sample
        run, s_tilde, phi, u_loc, bad = jax.vmap(
            lambda zk: sample_path(x_init, nominal, zk, params.lam, params.gamma)
        )(z)
        to_go = jnp.flip(jnp.cumsum(jnp.flip(run, 1), 1), 1) + phi[:, None]  # [K, T]
        valid = jnp.all(jnp.isfinite(to_go), axis=1)
        valid = valid & jnp.all(jnp.isfinite(u_loc), axis=(1, 2))
        S = jnp.where(valid[:, None], to_go, jnp.inf)
        s_min = jnp.min(S, axis=0, keepdims=True)
        s_max = jnp.max(jnp.where(valid[:, None], S, -jnp.inf), axis=0, keepdims=True)
        span = jnp.where(s_max > s_min, s_max - s_min, 1.0)
        expo = jnp.where(
            params.h > 0, params.h * (S - s_min) / span, (S - s_min) / params.lam
        )
        w = jnp.where(valid[:, None], jnp.exp(-expo), 0.0)
        P = w / jnp.maximum(jnp.sum(w, axis=0, keepdims=True), 1e-300)  # eq. 4.27
        u_loc = jnp.where(valid[:, None, None], u_loc, 0.0)
        U_new = jnp.einsum("kt,ktm->tm", P, u_loc)  # eq. 4.26
        n_valid = jnp.maximum(valid.sum(), 1)
        info = PIControlInfo(
            cost=deterministic_cost(x_init, U_new),
            path_cost=jnp.sum(jnp.where(valid, s_tilde, 0.0)) / n_valid,
            nan_samples=jnp.sum(~valid).astype(jnp.int32),
            ess=1.0 / jnp.sum(P[:, 0] ** 2),
            risk_violations=jnp.sum(bad).astype(jnp.int32),
        )
        return PIControlState(U_new, key, state.iteration + 1), info

    def solve(key, x_init, U0, params: PIControlParams, iterations: int):
        """``iterations`` updates from ``U0`` via ``lax.scan``; returns
        ``(state, info stacked over iterations)``. In passive mode every
        iteration re-estimates from samples of the diffusion around ``U0``
        (Table 4.1), so iterations only add samples (the controls are the
        running average of the per-iteration estimates)."""
        state = init(key, U0)
        if config.mode == "iterative":
            return jax.lax.scan(
                lambda s, _: update(s, x_init, params), state, None, length=iterations
            )

        def body(carry, _):
            s, mean = carry
            s_new, info = update(s._replace(U=U0), x_init, params, U0)
            n = s_new.iteration.astype(mean.dtype)
            mean = mean + (s_new.U - mean) / n
            return (s_new._replace(U=mean), mean), info

        (s, _), info = jax.lax.scan(body, (state, state.U), None, length=iterations)
        return s, info

    def mpc(key, x_init, U0, params: PIControlParams, n_steps: int, iterations: int):
        """Receding horizon: re-plan ``iterations`` updates per step from the
        current state, apply the first control, shift the plan (warm start).

        Returns:
            ``X: [n_steps + 1, n]``, ``U: [n_steps, m]`` applied controls.
        """
        x_init = jnp.asarray(x_init, float)
        state = init(key, U0)

        def body(carry, t):
            s, x = carry
            s, _ = jax.lax.scan(
                lambda s_, __: update(s_, x, params), s, None, length=iterations
            )
            u = s.U[0]
            x_next = ca.step(x, u, t)
            shifted = jnp.concatenate([s.U[1:], s.U[-1:]], axis=0)
            return (s._replace(U=shifted), x_next), (x_next, u)

        _, (X, U) = jax.lax.scan(body, (state, x_init), jnp.arange(n_steps))
        return jnp.concatenate([x_init[None], X]), U

    def check(params: PIControlParams, x_init=x0):
        """Refuse, before any work, settings that violate eq. 4.58."""
        pi_control_params(float(params.lam), float(params.gamma), float(params.h))
        if risk:
            check_risk_condition(ca, jnp.asarray(x_init, float), params)

    return PIController(config, init, update, solve, mpc, check, rows)
