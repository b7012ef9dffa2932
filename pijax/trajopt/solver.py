"""iLQR, iLQG, DDP and stochastic DDP as one jit-compiled solver (thesis Table 8.1).

    solver = make_solver(problem, SolverConfig(variant="ddp"))
    result = solver(x0, U0, params, solver_params())      # jitted
    batch = jax.vmap(solver, in_axes=(0, None, None, None))(X0, U0, params, sp)

One iteration: expand along ``(X, U)`` (:func:`linearize`), run the single
backward pass (:func:`backward_pass`, eq. 2.89 with the variant's terms), then
a forward pass that rolls out ``u = U + alpha k + K (x - X)`` for several step
sizes in parallel (``vmap``) and accepts the largest one whose actual /
expected reduction exceeds a threshold. A failed backward pass or line search
raises the regulariser ``mu`` (Tassa, Erez & Todorov 2012 schedule).

For noisy variants the objective is the expected cost of the local model,
``J + 1/2 sum_k sum_i c_i^T S_{k+1} c_i`` (the gamma term of eq. 2.59 / the last
line of eq. 8.7) with ``S`` from the latest backward pass, so that the line
search measures what the backward pass minimises; for additive noise this adds
a constant and the controls equal the deterministic ones.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp

from pijax.trajopt.backward import backward_pass
from pijax.trajopt.derivatives import (
    Expansion,
    Linearization,
    check_provider,
    linearize,
)
from pijax.trajopt.problem import (
    Problem,
    noise_columns,
    rollout,
    step,
    trajectory_cost,
)

VARIANTS: dict[str, Expansion] = {
    "ilqr": Expansion(dynamics_order=1, noise_order=0),
    "ilqg": Expansion(dynamics_order=1, noise_order=1),
    "ddp": Expansion(dynamics_order=2, noise_order=0),
    "sddp": Expansion(dynamics_order=2, noise_order=2),
}
BOX_MODES = ("none", "boxqp", "clamp_step")

CONVERGED, MAX_ITERATIONS, DIVERGED = 0, 1, 2
STATUS_NAMES = {
    CONVERGED: "converged",
    MAX_ITERATIONS: "max_iterations",
    DIVERGED: "diverged",
}


@dataclasses.dataclass(frozen=True)
class SolverConfig:
    """Static solver settings (hashable; changing one recompiles).

    Attributes:
        variant: ``"ilqr" | "ilqg" | "ddp" | "sddp"`` (thesis Table 2.1).
        derivatives: ``"autodiff" | "mjx_autodiff" | "native_fd"``.
        box: ``"none"``, ``"boxqp"`` (projected Newton in the backward pass) or
            ``"clamp_step"`` (thesis Table 8.1 step-size reduction).
        max_iterations: iteration cap (also the cost-history length).
        eig_fix: apply the thesis's eigenvalue fix of ``Q_uu`` (8.2).
        boxqp_iterations: fixed projected-Newton iterations.
        mjx_batch_size: ``lax.map`` batch for ``mjx_autodiff``.
    """

    variant: str = "ilqr"
    derivatives: str = "autodiff"
    box: str = "none"
    max_iterations: int = 100
    eig_fix: bool = False
    boxqp_iterations: int = 25
    mjx_batch_size: int = 50

    def __post_init__(self):
        if self.variant not in VARIANTS:
            raise ValueError(
                f"unknown variant {self.variant!r}; valid: {', '.join(VARIANTS)}"
            )
        if self.box not in BOX_MODES:
            raise ValueError(
                f"unknown box mode {self.box!r}; valid: {', '.join(BOX_MODES)}"
            )
        if self.max_iterations < 1:
            raise ValueError("max_iterations must be >= 1")

    @property
    def expansion(self) -> Expansion:
        return VARIANTS[self.variant]


class SolverParams(NamedTuple):
    """Numeric settings (arrays, so a sweep can ``vmap`` over them).

    Attributes:
        mu_init, mu_min, mu_max: regulariser start, floor and divergence cap.
        mu_factor: ``delta_0`` of the mu schedule (> 1).
        eig_lambda: shift added after the eigenvalue fix.
        alphas: line-search step sizes ``[A]``, largest first.
        accept_ratio: accept when actual / expected reduction exceeds this.
        tol_fun: converged when an accepted step reduces the cost by less than
            this fraction of it.
        tol_grad: converged when ``mean_k max_i |k_i| / (|u_i| + 1)`` is below.
    """

    mu_init: jax.Array
    mu_min: jax.Array
    mu_max: jax.Array
    mu_factor: jax.Array
    eig_lambda: jax.Array
    alphas: jax.Array
    accept_ratio: jax.Array
    tol_fun: jax.Array
    tol_grad: jax.Array


def solver_params(
    mu_init=0.0,
    mu_min=1e-6,
    mu_max=1e10,
    mu_factor=1.6,
    eig_lambda=1e-6,
    alphas=None,
    accept_ratio=0.1,
    tol_fun=1e-6,
    tol_grad=1e-5,
) -> SolverParams:
    """Build :class:`SolverParams`; ``alphas`` default ``10^linspace(0, -3, 11)``."""
    if alphas is None:
        alphas = 10.0 ** jnp.linspace(0.0, -3.0, 11)
    f = lambda v: jnp.asarray(v, dtype=jnp.result_type(float))
    return SolverParams(
        f(mu_init),
        f(mu_min),
        f(mu_max),
        f(mu_factor),
        f(eig_lambda),
        f(alphas),
        f(accept_ratio),
        f(tol_fun),
        f(tol_grad),
    )


class TrajOptResult(NamedTuple):
    """Solution; the local policy is ``u = U + k + K (x - X)``.

    Attributes:
        X: optimal states ``[T+1, n]``.
        U: optimal controls ``[T, m]``.
        k: feedforward at the solution ``[T, m]``.
        K: feedback gains ``[T, m, n]``.
        cost: final (expected) cost ``[]``.
        cost_history: cost after each iteration ``[max_iterations + 1]``
            (entry 0 is the initial cost; NaN after the last iteration).
        iterations: iterations run ``[]``.
        mu: final regulariser ``[]``.
        status: 0 converged, 1 max iterations, 2 diverged ``[]``.
        Vxx: value Hessians at the solution ``[T+1, n, n]``.
    """

    X: jax.Array
    U: jax.Array
    k: jax.Array
    K: jax.Array
    cost: jax.Array
    cost_history: jax.Array
    iterations: jax.Array
    mu: jax.Array
    status: jax.Array
    Vxx: jax.Array


class _State(NamedTuple):
    X: jax.Array
    U: jax.Array
    lin: Linearization
    k: jax.Array
    mu: jax.Array
    delta: jax.Array
    cost: jax.Array
    history: jax.Array
    it: jax.Array
    done: jax.Array
    status: jax.Array
    S: jax.Array  # value Hessians behind the noise term of ``cost``: [T+1, n, n]


def _noise_cost(problem: Problem, X, U, Vxx, params, expansion: Expansion):
    """Eq. 2.59 / 8.7: ``1/2 sum_k sum_i c_i^T S_{k+1} c_i`` (0 without noise)."""
    if expansion.noise_order == 0 or problem.noise is None:
        return jnp.zeros((), X.dtype)
    ts = jnp.arange(U.shape[0])
    c = jax.vmap(lambda x, u, t: noise_columns(problem, x, u, t, params))(X[:-1], U, ts)
    return 0.5 * jnp.einsum("tip,tij,tjp->", c, Vxx[1:], c)


def _forward(problem: Problem, X, U, k, K, alpha, params, lower, upper, clip: bool):
    """Closed-loop rollout ``u = U + alpha k + K (x - X)`` (thesis Table 8.1)."""

    def body(x, inp):
        t, xb, ub, kt, Kt = inp
        u = ub + alpha * kt + Kt @ (x - xb)
        if clip:
            u = jnp.clip(u, lower, upper)
        x_next = step(problem, x, u, t, params)
        return x_next, (x_next, u)

    ts = jnp.arange(U.shape[0])
    _, (Xn, Un) = jax.lax.scan(body, X[0], (ts, X[:-1], U, k, K))
    return jnp.concatenate([X[:1], Xn], axis=0), Un


def _max_feasible_step(U, k, lower, upper):
    """Largest ``gamma <= 1`` with ``U + gamma k`` inside the box (Table 8.1).

    Controls already on a bound with ``k`` pushing outwards are left out (the
    forward pass clips them), else one saturated control would freeze every
    other at ``gamma = 0``.
    """
    pos = (k > 0) & (U < upper)
    neg = (k < 0) & (U > lower)
    up = jnp.where(pos, (upper - U) / jnp.where(pos, k, 1.0), jnp.inf)
    lo = jnp.where(neg, (lower - U) / jnp.where(neg, k, 1.0), jnp.inf)
    return jnp.clip(jnp.min(jnp.minimum(up, lo)), 0.0, 1.0)


def _mu_up(mu, delta, sp: SolverParams):
    delta = jnp.maximum(sp.mu_factor, delta * sp.mu_factor)
    return jnp.maximum(sp.mu_min, mu * delta), delta


def _mu_down(mu, delta, sp: SolverParams):
    delta = jnp.minimum(1.0 / sp.mu_factor, delta / sp.mu_factor)
    mu = mu * delta
    return jnp.where(mu > sp.mu_min, mu, 0.0), delta


def solve(
    problem: Problem, config: SolverConfig, x0, U0, params, sp: SolverParams
) -> TrajOptResult:
    """Run the solver from ``x0: [n]`` and initial controls ``U0: [T, m]``.

    Never raises inside ``jit``: failures are reported in ``status``.
    """
    expansion = config.expansion
    dtype = x0.dtype
    lower, upper = problem.bounds(dtype)
    use_boxqp = config.box == "boxqp" and problem.bounded
    clamp_step = config.box == "clamp_step" and problem.bounded
    clip = problem.bounded and config.box != "none"

    def lin_of(X, U):
        return linearize(
            problem, X, U, params, expansion, config.derivatives, config.mjx_batch_size
        )

    def backward(lin, U, mu, k_warm):
        return backward_pass(
            lin,
            U,
            mu,
            sp.eig_lambda,
            lower,
            upper,
            k_warm,
            expansion,
            eig_fix=config.eig_fix,
            use_boxqp=use_boxqp,
            boxqp_iterations=config.boxqp_iterations,
        )

    U0 = jnp.clip(U0, lower, upper) if clip else U0
    X0 = rollout(problem, x0, U0, params)
    J0 = trajectory_cost(problem, X0, U0, params)
    lin0 = lin_of(X0, U0)
    history = jnp.full((config.max_iterations + 1,), jnp.nan, dtype).at[0].set(J0)
    bad0 = ~jnp.isfinite(J0)
    state = _State(
        X=X0,
        U=U0,
        lin=lin0,
        k=jnp.zeros_like(U0),
        mu=sp.mu_init,
        delta=jnp.ones((), dtype),
        cost=J0,
        history=history,
        it=jnp.zeros((), jnp.int32),
        done=bad0,
        status=jnp.where(bad0, DIVERGED, MAX_ITERATIONS).astype(jnp.int32),
        S=jnp.zeros((U0.shape[0] + 1,) + (x0.shape[0],) * 2, dtype),
    )

    def body(s: _State) -> _State:
        bwd = backward(s.lin, s.U, s.mu, s.k)
        # Small feedforward: converged before stepping (Tassa 2012 sec. IV).
        grad = jnp.mean(jnp.max(jnp.abs(bwd.k) / (jnp.abs(s.U) + 1.0), axis=1))
        small = bwd.ok & (grad < sp.tol_grad)

        # Re-base the current expected cost on the new S (eq. 8.7, last line).
        S = jnp.where(bwd.ok, bwd.Vxx, s.S)
        J_cur = s.cost - _noise_cost(problem, s.X, s.U, s.S, params, expansion)
        J_cur = J_cur + _noise_cost(problem, s.X, s.U, S, params, expansion)
        gamma = _max_feasible_step(s.U, bwd.k, lower, upper) if clamp_step else 1.0
        alphas = sp.alphas * gamma

        def trial(alpha):
            Xn, Un = _forward(
                problem, s.X, s.U, bwd.k, bwd.K, alpha, params, lower, upper, clip
            )
            J = trajectory_cost(problem, Xn, Un, params)
            return Xn, Un, J + _noise_cost(problem, Xn, Un, bwd.Vxx, params, expansion)

        Xs, Us, Js = jax.vmap(trial)(alphas)
        expected = -(alphas * bwd.dV[0] + alphas**2 * bwd.dV[1])
        actual = J_cur - Js
        ratio = jnp.where(expected > 0, actual / expected, jnp.sign(actual))
        good = bwd.ok & jnp.isfinite(Js) & (ratio > sp.accept_ratio) & ~small
        idx = jnp.argmax(good)
        accept = good[idx]

        X = jnp.where(accept, Xs[idx], s.X)
        U = jnp.where(accept, Us[idx], s.U)
        lin = jax.lax.cond(accept, lin_of, lambda X, U: s.lin, X, U)
        mu_d, delta_d = _mu_down(s.mu, s.delta, sp)
        mu_u, delta_u = _mu_up(s.mu, s.delta, sp)
        mu = jnp.where(accept, mu_d, jnp.where(small, s.mu, mu_u))
        delta = jnp.where(accept, delta_d, jnp.where(small, s.delta, delta_u))
        cost = jnp.where(accept, Js[idx], J_cur)
        it = s.it + jnp.where(small, 0, 1).astype(jnp.int32)

        converged = small | (accept & (actual[idx] < sp.tol_fun * jnp.abs(J_cur)))
        diverged = ~converged & (mu > sp.mu_max)
        status = jnp.where(
            converged, CONVERGED, jnp.where(diverged, DIVERGED, MAX_ITERATIONS)
        ).astype(jnp.int32)
        history = s.history.at[it].set(jnp.where(small, s.history[it], cost))
        done = converged | diverged | (it >= config.max_iterations)
        k_warm = jnp.where(bwd.ok, bwd.k, s.k)
        return _State(X, U, lin, k_warm, mu, delta, cost, history, it, done, status, S)

    state = jax.lax.while_loop(lambda s: ~s.done, body, state)

    final = backward(state.lin, state.U, state.mu, state.k)
    return TrajOptResult(
        X=state.X,
        U=state.U,
        k=final.k,
        K=final.K,
        cost=state.cost,
        cost_history=state.history,
        iterations=state.it,
        mu=state.mu,
        status=state.status,
        Vxx=final.Vxx,
    )


def make_solver(problem: Problem, config: SolverConfig) -> Callable:
    """Validate settings, then return ``jit(solve)`` as ``f(x0, U0, params, sp)``.

    Raises:
        ValueError: invalid provider / variant / box mode for this problem.
    """
    check_provider(problem, config.derivatives, config.expansion)
    if config.box != "none" and not problem.bounded:
        raise ValueError(f"box={config.box!r} needs a problem with control bounds")

    @jax.jit
    def run(x0, U0, params, sp):
        return solve(problem, config, x0, U0, params, sp)

    return run
