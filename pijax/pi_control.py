"""Path-integral stochastic optimal control for general systems (thesis chapter 4).

Systems (eq. 4.2) ``dx = (f(x) + G(x) u) dt + B(x) dw`` with cost (eq. 4.3)
``q(x) + 1/2 u^T R u`` and terminal cost ``phi``. The controller takes the same
:class:`pijax.trajopt.Problem` as the DDP family and reads ``f = dynamics(x,
0)``, ``G = d dynamics / du``, ``q = cost(x, 0)`` and ``R = d^2 cost / du^2``
from it; a problem that is not control-affine with quadratic control cost is
refused. The directly actuated rows of ``G`` are ``x^(c)`` (4.2).

Sampling (the path-integral condition ``lambda R^-1 = Sigma_eps``, 4.1): the
control-channel noise ``eps_t`` has covariance ``lambda Sigma_u / dt``
(``Sigma_u = R^-1``; risk sensitive: eq. 4.57) and the sampled path is
``x_{t+1} = step(x_t, v_t)`` with ``v_t = v_bar_t + eps_t`` around the sampling
nominal ``v_bar`` (zero: the passive dynamics of Table 4.1; the current
nominal: the iterative form 4.6, eqs 4.36-4.42).

**Weights of the plan.** Every sample starts at ``x_0``, so the state at
``t_i`` is itself random. The control of the plan at ``t_i`` is the mean
control of the optimal controlled process, ``E_P[u_L(t_i)]`` with ``P`` the
path density of eq. 4.27 over the *whole* path ``tau_0``. Weighting step
``t_i`` by the cost-to-go ``S(tau_i)`` alone (Table 4.1 read literally, which
derives 4.26 for paths that start at ``x_{t_i}``) drops the past part of the
path density: it averages ``u*(x_{t_i})`` over the *sampling* distribution of
``x_{t_i}`` tilted only by the desirability ``psi(x_{t_i})``. For LQ problems
that shrinks the plan by ``(I + Sigma_t P_t / lambda)^-1 Sigma_t^-1``-weighted
means (``Sigma_t``: covariance of ``x_{t_i}`` under sampling, ``P_t``: Riccati
matrix), a bias of 0 at ``t = 0`` growing along the horizon that no number of
samples or iterations removes. ``plan_weights="path"`` (the default) uses
``S(tau_0)`` for every step; ``"cost_to_go"`` keeps the literal form.

With importance sampling around ``v_bar`` the kinetic and log-determinant terms
of ``S~`` (eq. 4.25) cancel against the sampling density (Feynman-Kac, 4.39):

    S(tau_0) = phi + sum_t [q_t + v_bar_t^T A eps_t] dt,   A = G^T H_s^+ G
    P_k = exp(-S_k / lambda) / sum_j exp(-S_j / lambda)          (eq. 4.27)
    u_t = sum_k P_k u_L,k(t),  u_L = R^-1 A v                    (eqs 4.26, 4.28)

(``H_s = G Sigma_u G^T``; for ``G`` of full column rank ``A = Sigma_u^-1`` and,
risk neutral, ``u_L = v``, eq. 4.32). For any ``K`` this is an unbiased
(self-normalised) estimate of the optimal plan; for LQ problems it equals the
discrete Riccati plan as ``K`` grows, from any nominal, in one iteration.

**Temperature.** ``lambda`` above is both the temperature and the noise. When
the optimal controlled density is much narrower than ``lambda R^-1`` (a stiff
terminal cost: swing-ups) the weights collapse onto one sample for every
``lambda``. With ``ess > 0`` (or PI2's ``h > 0``, eq. 6.27) the temperature is
chosen per iteration instead - by bisection so that the effective sample size
``1 / sum P^2`` is ``ess * K`` (or from the cost range) - and the weights use
the full cost of the sampled controls, ``S = J(v)`` (Williams et al. 2017's
exploration variance ``nu -> inf``): ``lambda`` then only sets the noise. For
a quadratic ``J`` the fixed point of ``v_bar <- E_P[v]`` is still the exact
minimiser (a Gaussian tilted by ``exp(-J / T)`` keeps its mean at the minimiser
of ``J`` when ``v_bar`` is there), so LQ plans stay unbiased.

**Exploration covariance.** With an automatic temperature the noise
covariance is free (it only sets the sampling distribution), and on the
cart-pole swing-up the isotropic one crawls along a narrow valley of ``J``.
``covariance="adapted"`` samples the knots from ``N(0, C)`` and updates ``C``
from the weighted draws (:func:`adapt_covariance`: CMA-ES's rank-mu update,
with the path weights as recombination weights, as PI2-CMA), keeping its
trace so the scale is still the annealed ``lambda``'s; the fixed point of the
plan on quadratic ``J`` is unchanged.

Box-bounded controls (``problem.lower/upper``): the sampled control is clipped
before it is applied and the clipped deviation enters the weights; the plan is
clipped to the box exactly.

Risk sensitivity (4.7 with 2.4): with disturbance matrix ``C = G D`` and risk
parameter ``gamma`` the quadratic term of the HJB is ``M = G R^-1 G^T - C C^T /
gamma`` (eq. 2.118) and the path-integral form needs sampling covariance
``lambda M`` (eqs 4.56-4.59): ``Sigma_u = R^-1 - D D^T / gamma``. The optimal
controlled diffusion then has drift ``G Sigma_u G^T lambda grad log psi`` while
the optimal control is ``u* = lambda R^-1 G^T grad log psi = R^-1 A (drift)``:
the two differ by ``R^-1 A`` (``1 / M`` in 1-D). The iterative form therefore
samples around the drift ``v_bar`` and returns the controls ``u = R^-1 A
v_bar`` - sampling around the controls instead amplifies the plan by ``1 / M``
per iteration once the weights degenerate. A setting with ``lambda Sigma_u``
not positive definite is refused before any work (``gamma = inf``: risk
neutral); risk sensitivity needs the exact temperature (``h = ess = 0``).
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from pijax.task import cost_to_go
from pijax.weighting import effective_sample_size, exp_weights, range_weights

MODES = ("iterative", "passive")
PLAN_WEIGHTS = ("path", "cost_to_go")
COVARIANCES = ("fixed", "adapted")
# Largest condition number kept in an adapted covariance: float32's eigh
# resolves eigenvalues down to ~1e-7 of the largest, so smaller ones are noise
# (and a Cholesky of them fails).
MAX_CONDITION = 1e6


# Updates of ``solve`` unless told (each draws ``n_samples`` trajectories).
ITERATIONS: int = 100


@dataclasses.dataclass(frozen=True)
class PIControlConfig:
    """Static settings.

    Attributes:
        n_samples: ``K`` sampled trajectories per iteration (>= 2).
        mode: ``"iterative"`` (4.6) or ``"passive"`` (Table 4.1 from ``v_bar``
            = the initial controls, no re-sampling around updated controls:
            every iteration re-estimates from the same sampling distribution).
        state_dependent_G: ``G`` (and ``C``) depend on the state: recompute the
            projection along each path (only needed when ``G`` is rank
            deficient or risk sensitive).
        risk_sensitive: use the disturbance matrix and ``gamma`` (4.7).
        plan_weights: ``"path"`` (``S(tau_0)`` for every step, unbiased) or
            ``"cost_to_go"`` (``S(tau_i)`` at step ``i``, Table 4.1 literally;
            biased for ``i > 0``, kept to measure that bias).
        knot_spacing: 0: white noise per step (the path-integral condition);
            ``k > 1``: noise linearly interpolated between knots every ``k``
            steps (unit variance per step), smooth exploration for the
            automatic temperatures (``h`` or ``ess`` > 0), whose fixed point
            for quadratic costs does not depend on the noise covariance.
        covariance: ``"fixed"`` (the knots' draws are independent) or
            ``"adapted"``: their covariance follows the weighted samples
            (:func:`adapt_covariance`, CMA-ES's rank-mu update with the path
            weights as recombination weights, as PI2-CMA) with its trace kept,
            so that the scale is still ``lambda``'s annealing; needs an
            automatic temperature.
    """

    n_samples: int = 256
    mode: str = "iterative"
    state_dependent_G: bool = True
    risk_sensitive: bool = False
    plan_weights: str = "path"
    knot_spacing: int = 0
    covariance: str = "fixed"

    def __post_init__(self):
        if self.n_samples < 2:
            raise ValueError(f"n_samples must be >= 2, got {self.n_samples}")
        if self.mode not in MODES:
            raise ValueError(f"unknown mode {self.mode!r}; valid: {', '.join(MODES)}")
        if self.knot_spacing < 0 or self.knot_spacing == 1:
            raise ValueError(
                f"knot_spacing must be 0 (white) or >= 2, got {self.knot_spacing}"
            )
        if self.covariance not in COVARIANCES:
            raise ValueError(
                f"unknown covariance {self.covariance!r}; "
                f"valid: {', '.join(COVARIANCES)}"
            )
        if self.plan_weights not in PLAN_WEIGHTS:
            raise ValueError(
                f"unknown plan_weights {self.plan_weights!r}; "
                f"valid: {', '.join(PLAN_WEIGHTS)}"
            )


class PIControlParams(NamedTuple):
    """Sweepable numbers.

    Attributes:
        lam: ``lambda``: the noise ``lambda R^-1 / dt`` and, when ``h = ess =
            0``, the temperature of eq. 4.27.
        gamma: risk parameter (``inf``: risk neutral).
        h: if > 0, PI2's temperature ``(max S - min S) / h`` (eq. 6.27).
        ess: if > 0, the temperature that gives an effective sample size of
            ``ess * K`` (a fraction in (0, 1)); takes precedence over ``h``.
        decay: annealing, ``lambda_i = lambda decay^(2 i)`` at iteration ``i``
            (noise standard deviation times ``decay`` per iteration; 1: off).
            LQ plans do not depend on ``lambda``, so annealing keeps them exact.
        cov_rate: ``covariance="adapted"``: learning rate ``c_mu`` of the
            rank-mu update (CMA-ES eq. 47), in ``(0, 1)``.
    """

    lam: jax.Array
    gamma: jax.Array = jnp.asarray(jnp.inf)
    h: jax.Array = jnp.asarray(0.0)
    ess: jax.Array = jnp.asarray(0.0)
    decay: jax.Array = jnp.asarray(1.0)
    cov_rate: jax.Array = jnp.asarray(0.0)


def pi_control_params(
    lam: float,
    gamma: float = float("inf"),
    h: float = 0.0,
    ess: float = 0.0,
    decay: float = 1.0,
    cov_rate: float = 0.0,
) -> PIControlParams:
    """Validated :class:`PIControlParams` (NumPy checks: nothing is compiled)."""
    if not (np.isfinite(lam) and lam > 0):
        raise ValueError(f"lambda must be finite and > 0, got {lam}")
    if not gamma > 0:
        raise ValueError(f"gamma must be > 0 (inf for risk neutral), got {gamma}")
    if not (np.isfinite(h) and h >= 0):
        raise ValueError(f"h must be finite and >= 0, got {h}")
    if not (np.isfinite(ess) and 0 <= ess < 1):
        raise ValueError(f"ess must be in [0, 1) (0: off), got {ess}")
    if not (np.isfinite(decay) and 0 < decay <= 1):
        raise ValueError(f"decay must be in (0, 1], got {decay}")
    if not (np.isfinite(cov_rate) and 0 <= cov_rate < 1):
        raise ValueError(f"cov_rate must be in [0, 1) (0: off), got {cov_rate}")
    values = (lam, gamma, h, ess, decay, cov_rate)
    return PIControlParams(*(jnp.asarray(v, float) for v in values))


class PIControlState(NamedTuple):
    """``U: [T, m]`` plan (controls), ``V: [T, m]`` sampling nominal (the drift
    of the sampled diffusion; ``U = R^-1 A V``), ``key``, ``iteration``;
    ``C: [J m, J m]``: covariance of the knots' draws (``J`` knots;
    ``covariance="adapted"``, else ``[0, 0]``)."""

    U: jax.Array
    V: jax.Array
    key: jax.Array
    iteration: jax.Array
    C: jax.Array


class PIControlInfo(NamedTuple):
    """Per-iteration diagnostics.

    Attributes:
        cost: deterministic cost of the new plan from ``x0``.
        path_cost: mean path cost ``S(tau_0)`` of the valid samples.
        nan_samples: samples with non-finite cost (zero weight).
        ess: effective sample size ``1 / sum P^2`` (at ``t_0``).
        temperature: the temperature used (``lambda`` or the automatic one).
        risk_violations: steps where ``lambda H_s`` was not positive definite
            along a sampled path (state-dependent problems only).
    """

    cost: jax.Array
    path_cost: jax.Array
    nan_samples: jax.Array
    ess: jax.Array
    temperature: jax.Array
    risk_violations: jax.Array


def ess_temperature(S, target, valid=None, steps: int = 40):
    """Temperature ``T`` with ``ESS(exp(-S / T)) = target`` (bisection).

    ``ESS`` falls monotonically as ``T`` falls, from the number of valid
    samples (``T -> inf``) to the number of minimisers (``T -> 0``).

    Args:
        S: ``[K, ...]`` path costs.
        target: wanted effective sample size (samples, not a fraction).
        valid: ``[K]`` mask.

    Returns:
        ``T`` of the shape of ``S[0]`` (``inf`` where all costs are equal).
    """
    ok = jnp.isfinite(S) if valid is None else jnp.isfinite(S) & valid[..., None]
    big = jnp.finfo(S.dtype).max
    span = jnp.max(jnp.where(ok, S, -big), 0) - jnp.min(jnp.where(ok, S, big), 0)
    span = jnp.where(span > 0, span, 1.0)

    def ess_at(log_beta):  # beta: inverse temperature in units of the cost range
        return effective_sample_size(exp_weights(S, jnp.exp(log_beta) / span, ok))

    def body(_, lohi):
        lo, hi = lohi
        mid = 0.5 * (lo + hi)
        high = ess_at(mid) > target  # still above target: colder is allowed
        return jnp.where(high, mid, lo), jnp.where(high, hi, mid)

    lo = jnp.full(S.shape[1:], -8.0, S.dtype)
    hi = jnp.full(S.shape[1:], 16.0, S.dtype)
    lo, _ = jax.lax.fori_loop(0, steps, body, (lo, hi))
    return span / jnp.exp(lo)


def path_weights(S_exact, S_full, params, valid):
    """The weights ``P`` (eq. 4.27) and the temperature used.

    ``params.ess > 0``: :func:`ess_temperature` on the full cost ``S_full``;
    ``params.h > 0``: PI2's range temperature (eq. 6.27) on ``S_full``;
    otherwise ``exp(-S_exact / lambda)``. All through :mod:`pijax.weighting`.

    Args:
        S_exact, S_full: ``[K, ...]`` path costs.
        params: anything with ``lam``, ``h`` and ``ess`` fields.
        valid: ``[K]`` mask.
    """
    n_valid = jnp.sum(valid).astype(S_full.dtype)

    def by_ess(_):
        temp = ess_temperature(S_full, params.ess * n_valid, valid)
        return exp_weights(S_full, 1.0 / temp, valid), temp

    def by_range(_):
        P = range_weights(S_full, params.h, valid)
        ok = valid.reshape(valid.shape + (1,) * (S_full.ndim - 1))
        ok = ok & jnp.isfinite(S_full)
        big = jnp.finfo(S_full.dtype).max
        span = jnp.max(jnp.where(ok, S_full, -big), 0) - jnp.min(
            jnp.where(ok, S_full, big), 0
        )
        return P, span / params.h

    def fixed(_):
        temp = jnp.broadcast_to(params.lam, S_exact.shape[1:]).astype(S_exact.dtype)
        return exp_weights(S_exact, 1.0 / params.lam, valid), temp

    branch = jnp.where(params.ess > 0, 0, jnp.where(params.h > 0, 1, 2))
    return jax.lax.switch(branch, (by_ess, by_range, fixed), None)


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
    G0: jax.Array  # [n, m] G at x0
    C0: jax.Array | None  # [n, p] C at x0, or None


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

    ks = jax.random.split(key, 4)
    xs = jnp.stack(
        [x0 + 0.3 * jax.random.normal(ks[2 * i], x0.shape, x0.dtype) for i in range(2)]
    )
    us = jnp.stack([jax.random.normal(ks[2 * i + 1], (m,), x0.dtype) for i in range(2)])

    @jax.jit
    def probe(xs, us):
        """Everything the checks need in one compiled call, tracing the step
        twice (differentiating an MJX step op by op costs tens of seconds):
        ``R`` at ``x0`` and, at each point, ``G`` and the exact and the
        control-affine next state and the full and the split cost."""
        R = jax.hessian(lambda u: problem.cost(x0, u, 0, params))(zero)

        def at(x, u):
            def f(v):
                y = step(x, v, 0)
                return y, y

            Gdt, base = jax.jacfwd(f, has_aux=True)(zero)  # G dt and step(x, 0)
            split = q(x, 0) + 0.5 * u @ R @ u
            cost = problem.cost(x, u, 0, params)
            return Gdt / dt, step(x, u, 0), base + Gdt @ u, cost, split

        return R, jax.vmap(at)(xs, us)

    # x0 first (only its G is used), then the two test points
    R, (Gs, nxt, lin, c_full, c_split) = probe(
        jnp.concatenate([x0[None], xs]), jnp.concatenate([zero[None], us])
    )
    G0 = Gs[0]
    nxt, lin, c_full, c_split = jax.device_get((nxt, lin, c_full, c_split))
    for i in (1, 2):
        err = float(np.max(np.abs(nxt[i] - lin[i])))
        scale = 1.0 + float(np.max(np.abs(lin[i])))
        if not err <= 1e-5 * scale:
            raise ValueError(
                f"dynamics are not control-affine (error {err:.3g}); "
                "path-integral control needs dx = (f(x) + G(x) u) dt (eq. 4.2)"
            )
        c_err = float(np.abs(c_full[i] - c_split[i]))
        if not c_err <= 1e-6 * (1.0 + abs(float(c_full[i]))):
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
    C0 = None if C is None else jax.jit(lambda x: C(x, 0))(x0)
    return ControlAffine(step, G, q, R, C, G0, C0)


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
    G) or whose disturbance does not enter through the control channels.

    ``x0=None``: at the state the split was made at (``ca.G0``, ``ca.C0``, no
    new work); otherwise ``G`` and ``C`` are evaluated there in one compiled
    call."""
    if x0 is None:
        G, C = ca.G0, ca.C0
    else:
        G, C = jax.jit(lambda x: (ca.G(x, 0), ca.C(x, 0)))(jnp.asarray(x0, float))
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


def covariance_factor(C):
    """``B: [n, n]`` with ``B B^T = C`` (eigendecomposition, eigenvalues floored
    at ``max / MAX_CONDITION``, robust where a Cholesky fails in float32)."""
    e, Q = jnp.linalg.eigh(C)
    e = jnp.maximum(e, jnp.max(e) / MAX_CONDITION)
    return Q * jnp.sqrt(e)


def adapt_covariance(C, P, y, rate):
    """One update of the draws' covariance from the weighted samples.

    CMA-ES's rank-mu update (Hansen 2016, "The CMA Evolution Strategy: A
    Tutorial", eq. 47 with ``c_1 = 0``) with the path weights ``P`` as the
    recombination weights, as PI2-CMA does (Stulp & Sigaud 2012):

        C <- (1 - c_mu) C + c_mu sum_k P_k y_k y_k^T,   y_k ~ N(0, C)

    (``y_k`` the draw of sample ``k`` about the sampling nominal, in units of
    the current noise scale), then rescaled to trace ``n``: the shape follows
    the samples, the scale stays the annealing's. Samples across a narrow
    valley are weighted out, so the variance there falls, while along the
    valley it stays (or grows, where the samples ahead are favoured).

    Args:
        C: ``[n, n]``; P: ``[K]`` weights (sum 1); y: ``[K, n]`` draws (zero for
            invalid samples); rate: ``c_mu``.

    Returns:
        ``C: [n, n]``, trace ``n``, condition number at most ``MAX_CONDITION``.
    """
    n = C.shape[0]
    C = (1 - rate) * C + rate * jnp.einsum("k,ki,kj->ij", P, y, y)
    B = covariance_factor(0.5 * (C + C.T))
    C = B @ B.T
    return C * (n / jnp.trace(C))


def interpolation_matrix(T: int, spacing: int) -> np.ndarray:
    """``[T, J]`` linear interpolation between knots every ``spacing`` steps,
    rows scaled so that unit-variance knots give unit variance at every step."""
    if not spacing:
        return np.eye(T)
    grid = np.arange(0, T - 1 + spacing, spacing)
    Phi = np.stack(
        [np.interp(np.arange(T), grid, np.eye(len(grid))[j]) for j in range(len(grid))],
        1,
    )
    return Phi / np.linalg.norm(Phi, axis=1, keepdims=True)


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
    from pijax.trajopt.mpc import closed_loop, shift
    from pijax.trajopt.problem import rollout, trajectory_cost

    x0 = jnp.asarray(x0, float)
    ca = control_affine(problem, params_problem, x0, jax.random.PRNGKey(0), disturbance)
    if config.risk_sensitive and ca.C is None:
        raise ValueError("risk_sensitive needs a disturbance matrix (problem.noise)")
    G0 = np.asarray(ca.G0)
    rows = actuated_rows(G0)
    T, m, dt = problem.horizon, problem.n_control, problem.dt
    R_inv = jnp.linalg.inv(ca.R)
    lower, upper = problem.bounds(x0.dtype)
    risk = config.risk_sensitive
    # G of full column rank: A = G^T (G S G^T)^+ G = S^-1 and, risk neutral,
    # u_L = v (eq. 4.32): nothing to compute along the paths (path_free).
    full_rank = np.linalg.matrix_rank(G0, tol=1e-9 * np.abs(G0).max()) == m
    path_free = not config.state_dependent_G or (full_rank and not risk)

    def pieces(x, t, gamma):
        """Sampling factor ``L``, weight matrix ``A = G^T H_s^+ G``, local-control
        map ``R^-1 A`` (eq. 4.28), nominal projection ``Sigma_u A`` and
        whether ``Sigma_u`` is positive definite."""
        if risk:
            G = ca.G(x, t)
            sig = control_covariance(G, R_inv, ca.C(x, t), gamma)
        else:
            G, sig = None, R_inv
        L = jnp.linalg.cholesky(sig)
        if full_rank:
            A = jnp.linalg.inv(sig)
            proj = jnp.eye(m, dtype=x.dtype)
        else:
            G = ca.G(x, t) if G is None else G
            A = G.T @ jnp.linalg.pinv(G @ sig @ G.T) @ G
            proj = sig @ A
        local = R_inv @ A
        return L, A, local, proj, jnp.all(jnp.isfinite(L))

    def sample_path(x_init, V_bar, z, lam, gamma):
        """One sampled path: per-step exact and full cost terms, local controls
        and the projected sampled drift."""
        const = pieces(x_init, 0, gamma) if path_free else None

        def step(x, inp):
            t, v_bar, z_t = inp
            L, A, local, proj, ok = const if path_free else pieces(x, t, gamma)
            eps = jnp.sqrt(lam / dt) * (L @ z_t)  # G eps ~ N(0, lambda H_s / dt)
            v = v_bar + eps
            if problem.bounded:  # box controls: the applied control is clipped
                v = jnp.clip(v, lower, upper)
                eps = v - v_bar
            q = ca.q(x, t)
            # minus lambda log(sampling density) cancels the kinetic and
            # log-det terms of S~ (4.25), leaving q + v_bar^T A eps (4.39)
            exact = (q + v_bar @ A @ eps) * dt
            full = (q + 0.5 * v @ ca.R @ v) * dt  # the cost of the sampled controls
            bad = (~ok).astype(jnp.int32)
            return ca.step(x, v, t), (exact, full, local @ v, proj @ v, bad)

        ts = jnp.arange(T)
        xT, out = jax.lax.scan(step, x_init, (ts, V_bar, z))
        exact, full, u_loc, v_loc, bad = out
        phi = problem.terminal_cost(xT, params_problem)
        return exact, full, phi, u_loc, v_loc, jnp.sum(bad)

    knots = interpolation_matrix(T, config.knot_spacing)
    adapted = config.covariance == "adapted"

    def deterministic_cost(x_init, U):
        X = rollout(problem, x_init, U, params_problem)
        return trajectory_cost(problem, X, U, params_problem)

    def init(key, U0, params: PIControlParams | None = None) -> PIControlState:
        """Start from the plan ``U0``; risk sensitive, the sampling nominal is
        the drift ``V0 = Sigma_u R U0`` (so that ``R^-1 A V0 = U0``; 1-D:
        ``V0 = M U0``), which needs ``params.gamma``."""
        U0 = jnp.asarray(U0, float)
        if U0.shape != (T, m):
            raise ValueError(f"U0 must be [{T}, {m}], got {U0.shape}")
        V0 = U0
        if risk and params is not None:
            sig = control_covariance(ca.G0, R_inv, ca.C0, params.gamma)
            V0 = U0 @ (sig @ ca.R).T
        n = knots.shape[1] * m if adapted else 0
        C0 = jnp.eye(n, dtype=U0.dtype)
        return PIControlState(U0, V0, key, jnp.zeros((), jnp.int32), C0)

    def to_go(run, phi):
        """``[K, T]`` cost from each step on (``plan_weights="cost_to_go"``) or
        the whole-path cost broadcast to every step (``"path"``)."""
        if config.plan_weights == "path":
            return jnp.sum(run, 1, keepdims=True) + phi[:, None]
        return cost_to_go(run) + phi[:, None]

    def update(state: PIControlState, x_init, params: PIControlParams, V_sample=None):
        """One iteration; ``V_sample`` (passive mode) is the sampling nominal."""
        key, sub = jax.random.split(state.key)
        K, J = config.n_samples, knots.shape[1]
        if adapted:  # y_k ~ N(0, C) over the knots (J m), C = L_C L_C^T
            w = jax.random.normal(sub, (K, J * m), x_init.dtype)
            y = w @ covariance_factor(state.C).T
            z = y.reshape(K, J, m)
        elif config.knot_spacing:
            z = jax.random.normal(sub, (K, J, m))
        else:
            z = jax.random.normal(sub, (K, T, m), x_init.dtype)
        if config.knot_spacing:
            z = jnp.einsum("tj,kjm->ktm", jnp.asarray(knots, x_init.dtype), z)
        nominal = state.V if V_sample is None else V_sample
        lam = params.lam * params.decay ** (2 * state.iteration.astype(z.dtype))
        exact, full, phi, u_loc, v_loc, bad = jax.vmap(
            lambda zk: sample_path(x_init, nominal, zk, lam, params.gamma)
        )(z)
        S_exact, S_full = to_go(exact, phi), to_go(full, phi)  # [K, T or 1]
        valid = jnp.all(jnp.isfinite(S_exact) & jnp.isfinite(S_full), axis=1)
        valid = valid & jnp.all(jnp.isfinite(u_loc), axis=(1, 2))
        P, temp = path_weights(S_exact, S_full, params._replace(lam=lam), valid)
        P = jnp.broadcast_to(P, (config.n_samples, T))
        u_loc = jnp.where(valid[:, None, None], u_loc, 0.0)
        v_loc = jnp.where(valid[:, None, None], v_loc, 0.0)
        U_new = jnp.einsum("kt,ktm->tm", P, u_loc)  # eq. 4.26
        V_new = jnp.einsum("kt,ktm->tm", P, v_loc)
        U_new = jnp.clip(U_new, lower, upper)  # exactly inside the box
        if problem.bounded:
            V_new = jnp.clip(V_new, lower, upper)
        n_valid = jnp.maximum(valid.sum(), 1)
        C = state.C
        if adapted:
            y = jnp.where(valid[:, None], y, 0)
            C = adapt_covariance(C, P[:, 0], y, params.cov_rate)
        # no valid sample: nothing to learn from, keep the plan and covariance
        any_valid = jnp.any(valid)
        U_new, V_new, C = jax.tree.map(
            lambda new, old: jnp.where(any_valid, new, old),
            (U_new, V_new, C),
            (state.U, state.V, state.C),
        )
        info = PIControlInfo(
            cost=deterministic_cost(x_init, U_new),
            path_cost=jnp.sum(jnp.where(valid, S_exact[:, 0], 0.0)) / n_valid,
            nan_samples=jnp.sum(~valid).astype(jnp.int32),
            ess=effective_sample_size(P[:, 0]),
            temperature=temp[0],
            risk_violations=jnp.sum(bad).astype(jnp.int32),
        )
        new = PIControlState(U_new, V_new, key, state.iteration + 1, C)
        return new, info

    def solve(key, x_init, U0, params: PIControlParams, iterations: int = ITERATIONS):
        """``iterations`` updates from ``U0`` via ``lax.scan``; returns
        ``(state, info stacked over iterations)``. In passive mode every
        iteration re-estimates from samples of the diffusion around ``U0``
        (Table 4.1), so iterations only add samples (the plan is the running
        average of the per-iteration estimates)."""
        state = init(key, U0, params)
        if config.mode == "iterative":
            return jax.lax.scan(
                lambda s, _: update(s, x_init, params), state, None, length=iterations
            )
        V0 = state.V

        def body(carry, _):
            s, mean = carry
            s_new, info = update(s, x_init, params, V0)
            n = s_new.iteration.astype(mean.dtype)
            mean = mean + (s_new.U - mean) / n
            return (s_new._replace(U=mean, V=V0), mean), info

        (s, _), info = jax.lax.scan(body, (state, state.U), None, length=iterations)
        return s, info

    def mpc(key, x_init, U0, params: PIControlParams, n_steps: int, iterations: int):
        """Receding horizon (:func:`pijax.trajopt.mpc.closed_loop`): re-plan
        ``iterations`` updates per step from the current state, apply the first
        control, shift the plan and the nominal (warm start).

        Returns:
            ``X: [n_steps + 1, n]``, ``U: [n_steps, m]`` applied controls.
        """
        x_init = jnp.asarray(x_init, float)

        def replan(s, x, t):
            s, _ = jax.lax.scan(
                lambda s_, __: update(s_, x, params), s, None, length=iterations
            )
            return s._replace(U=shift(s.U), V=shift(s.V)), s.U[0], ()

        state = init(key, U0, params)
        X, U, _ = closed_loop(
            replan, lambda x, u, t: ca.step(x, u, t), x_init, state, n_steps
        )
        return X, U

    def check(params: PIControlParams, x_init=None):
        """Refuse, before any work, settings that violate eq. 4.58 (at
        ``x_init``; None: the ``x0`` the controller was built for)."""
        pi_control_params(*(float(v) for v in params))
        auto = float(params.h) > 0 or float(params.ess) > 0
        if config.knot_spacing and not auto:
            raise ValueError(
                "knot_spacing > 0 needs an automatic temperature (h or ess > 0): "
                "the path-integral weights (eq. 4.27) assume white noise"
            )
        if adapted and not auto:
            raise ValueError(
                f"covariance={config.covariance} needs an automatic temperature "
                "(h or ess > 0): the path-integral weights (eq. 4.27) tie the noise "
                "to lambda R^-1"
            )
        if adapted and not float(params.cov_rate) > 0:
            raise ValueError("covariance=adapted needs cov_rate > 0")
        if risk:
            if auto:
                raise ValueError(
                    "risk_sensitive needs the path-integral temperature (h = 0, "
                    "ess = 0): lambda M = Sigma (thesis eq. 4.58) ties it to the noise"
                )
            check_risk_condition(ca, x_init, params)

    return PIController(config, init, update, solve, mpc, check, rows)
