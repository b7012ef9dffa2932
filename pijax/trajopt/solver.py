"""iLQR, iLQG, DDP and stochastic DDP as one jit-compiled solver (thesis Table 8.1),
and FDDP (``variant="fddp"``, multiple shooting from initial states
``solver(x0, U0, params, sp, X0)``: :mod:`pijax.trajopt.fddp`, whose loop
shares this solver's statuses, certificate and ``mu`` schedule:
:mod:`pijax.trajopt.loop`).

    solver = make_solver(problem, SolverConfig(variant="ddp"))
    result = solver(x0, U0, params, solver_params())      # jitted
    batch = jax.vmap(solver, in_axes=(0, None, None, None))(X0, U0, params, sp)

One iteration: run the single backward pass (:func:`backward_pass`, eq. 2.89
with the variant's terms) on the expansion of ``(X, U)``, raising the
regulariser ``mu`` (Tassa, Erez & Todorov 2012 schedule) and repeating it until
every ``Q_uu + mu I`` is positive definite (``ilqr`` / ``ilqg``: one attempt
per trip of the solver's loop, a failed one not counted as an iteration;
``ddp`` / ``sddp``: inside the iteration, the Gauss-Newton model tried at every
``mu``); check the stopping rule; then roll
out ``u = U + alpha k + K (x - X)`` for step sizes from the largest down
(one after the other, or all at once with ``line_search="parallel"``) and
accept the largest one that really decreases the cost by at least
``accept_ratio`` of the decrease the local model expects. A line search
that finds no such step raises ``mu``. Where the largest step size was
accepted and the cost fell by more than ``2/3`` of the first-order term
``-alpha dV_0`` (the quadratic fit along the step says twice the step is
lower still), the noise-free variants (not ``clamp_step``) then double the
step while that holds and the cost keeps falling, at most 9 times
(:func:`_extrapolate`): iLQR's Gauss-Newton steps are too short where its
model is more curved than the cost (the pendulum swing-up: 756 iterations
with steps capped at 1, 166 with the extrapolation, at a cost 1.1e-8
relative lower). (For pure-JAX dynamics the batch solver's sequential search
takes one trial per trip of its loop, the next step size at the next trip:
the same steps, :func:`make_batch_solver`.)

Stopping rule (the status says which rule ended the solve):

* ``converged``: at minimal regularisation (``mu <= mu_min``) the expected
  reduction of a full step is at most ``tol_fun |J|`` and the control
  gradient ``max_k |Q_u|`` (projected onto the box) is at most ``tol_grad``:
  a certificate of a local optimum, checked before a step, so the returned
  trajectory is the certified one.
* ``max_iterations``: the iteration cap, without the certificate.
* ``stalled``: no step decreases the cost any more although the certificate is
  not met (``mu`` beyond ``mu_max``, or an expected reduction below the
  precision of the cost, ``100 eps |J|``; at ``mu > mu_min`` the latter first
  resets ``mu`` to 0 once, so that the certificate is checked at minimal
  regularisation).
* ``diverged``: a non-finite cost, or no positive-definite ``Q_uu + mu I``
  below ``mu_max``.
* ``infeasible_box``: ``box="clamp_step"`` only: the thesis's step-size
  reduction (Table 8.1) leaves no feasible step before the certificate is met.

For noisy variants the objective is the expected cost of the local model,
``J + 1/2 sum_k sum_i c_i^T S_{k+1} c_i`` (the gamma term of eq. 2.59 / the last
line of eq. 8.7) with ``S`` from the latest backward pass, so that the line
search measures what the backward pass minimises; for additive noise this adds
a constant and the controls equal the deterministic ones.

With control- or state-dependent noise that objective is re-based every
iteration (``S`` depends on the trajectory), and the solve is a fixed point,
not a minimisation: the certificate's ``Q_u`` (eqs 8.6-8.7) is the gradient of
the objective with ``S`` held at the trajectory's own value Hessians, and the
objective with ``S`` recomputed wherever it is evaluated is not stationary
there (measured on ``task=pendulum algo=sddp``: its projected gradient is
2.4e-4 at the certified point, where ``max |Q_u|`` is 4e-7). So no scalar can
be both decreased monotonically and certified; the cost history of
``ilqg`` / ``sddp`` is each iteration's objective (not monotone across the
re-basing). A full step of the frozen-``S`` model can overshoot the fixed
point (the pendulum cycled: the noise term alternating 0.0112 / 0.0117 to the
iteration cap), so the noisy variants' line search also rejects a trial where
``Q_u`` of a backward pass at the trial, with its own ``S``, opposes the step
by more than 0.9 times the start's slope along it (the upper side of the
strong Wolfe curvature condition, applied to that fixed-point field) in
favour of a smaller decreasing step, and takes the largest decreasing step
where every one overshoots (as without the test); an expansion and a backward
pass per decreasing trial that ``ilqr`` / ``ddp`` do not run.

For code that drives the loop itself (benchmarks, tests of one trip):
:func:`solver_steps` gives the loop's pure pieces ``init`` / ``iterate`` /
``finish`` (:class:`SolverSteps`), and :func:`forward_pass` one closed-loop
roll-out. Inside, one iteration is the module-level stages
:func:`_backward_step` (regularised backward pass and certificate),
:func:`_line_search` (forward roll-outs) and :func:`_update` (the step, the
``mu`` schedule, the stopping rule), on the static :class:`_Plan` of a problem.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Sequence
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from pijax.trajopt import fddp
from pijax.trajopt.backward import (
    BackwardResult,
    backward_pass,
    psd_part,
    runs_batch_last,
)
from pijax.trajopt.derivatives import (
    Expansion,
    Linearization,
    Stepwise,
    check_provider,
    expand_steps,
    linearize,
    native_fd_supports,
    step_terms,
    stepwise,
)
from pijax.trajopt.linalg import batch_last, batch_rule, mv
from pijax.trajopt.loop import (
    CONVERGED,
    DIVERGED,
    INFEASIBLE_BOX,
    MAX_ITERATIONS,
    STALLED,
    TrajOptResult,
    kept,
    mu_down,
    mu_up,
    projected_gradient,
    result_of,
    stop_rule,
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
    # feasibility-driven DDP (multiple shooting, pijax.trajopt.fddp): iLQR's
    # Gauss-Newton model, as crocoddyl's SolverFDDP
    "fddp": Expansion(dynamics_order=1, noise_order=0),
}
# Variants that take an initial state trajectory (multiple shooting).
SHOOTING_VARIANTS = ("fddp",)
# Overshoot test of the noisy variants' line search (:func:`_overshoots`): the
# c_2 of a strong Wolfe curvature condition (0.9, the usual one for Newton-type
# steps).
_CURVATURE = 0.9
# Extrapolation of an accepted largest step (:func:`_extrapolate`): at most
# this many doublings, the backtracking grid's ten sizes 2^0 .. 2^-9 mirrored
# (steps up to 2^9 times the largest).
_DOUBLINGS = 9
BOX_MODES = ("none", "boxqp", "clamp_step")
AUTO = "auto"  # derivatives / box chosen for the problem (SolverConfig.for_problem)
LINE_SEARCHES = ("sequential", "parallel")


def _check_int(name: str, value, low: int, optional: bool = False) -> None:
    if optional and value is None:
        return
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        either = "null or " if optional else ""
        raise ValueError(f"{name} must be {either}an integer >= {low} (got {value!r})")


@dataclasses.dataclass(frozen=True)
class SolverConfig:
    """Static solver settings (hashable; changing one recompiles).

    Attributes:
        variant: ``"ilqr" | "ilqg" | "ddp" | "sddp"`` (thesis Table 2.1), or
            ``"fddp"``: feasibility-driven DDP (multiple shooting from an
            initial state trajectory, :mod:`pijax.trajopt.fddp`; with
            ``box="boxqp"`` crocoddyl's Box-FDDP).
        derivatives: ``"autodiff" | "mjx_autodiff" | "native_fd" | "native_fd2"``,
            or ``"auto"`` (the default): follow the problem
            (:meth:`for_problem`): ``"autodiff"`` for pure-JAX dynamics; for a
            problem with a native MuJoCo model (an MJX step) on a CPU backend,
            MuJoCo's finite differences, ``"native_fd"`` (``mjd_transitionFD``)
            for the first-order variants and ``"native_fd2"`` for DDP / SDDP
            (second-order dynamics terms; compile and one solve of a swing-up
            take 0.6-0.7x ``"mjx_autodiff"``'s time at the same optimum, whose
            compilation is dear and whose solves are faster afterwards: pick it
            for many solves of one problem), and on an
            accelerator or for a model whose integrator MuJoCo's finite
            differences refuse (RK4) ``"mjx_autodiff"``.
        box: ``"none"``, ``"boxqp"`` (projected Newton in the backward pass) or
            ``"clamp_step"`` (thesis Table 8.1 step-size reduction), or
            ``"auto"`` (the default): ``"boxqp"`` for a problem with control
            bounds, ``"none"`` without.
        max_iterations: iteration cap (also the cost-history length). 1000 by
            default: Gauss-Newton (iLQR, iLQG) converges linearly and the
            swing-ups need a few hundred iterations (pendulum iLQR 166,
            cart-pole iLQR 716 with steps capped at 1).
        eig_fix: apply the thesis's eigenvalue fix of ``Q_uu`` (8.2).
        boxqp_iterations: fixed projected-Newton iterations.
        mjx_batch_size: ``lax.map`` batch for ``mjx_autodiff``.
        unroll: time steps per trip of the backward and forward scans over
            time (fewer loop trips; worth it on CPU for small state
            dimensions, at the price of compile time); None: iLQR's and DDP's
            backward pass 4 for one problem and 1 batched, every other scan 1
            (``backward.UNROLL_ONE``, measured there).
        line_search: ``"sequential"`` (step sizes largest first, stopping at
            the first accepted: usually one rollout) or ``"parallel"`` (all
            rollouts at once with ``vmap``; the same step is chosen).

    Raises:
        ValueError: one line naming the bad key and its valid values.
    """

    variant: str = "ilqr"
    derivatives: str = AUTO
    box: str = AUTO
    max_iterations: int = 1000
    eig_fix: bool = False
    boxqp_iterations: int = 25
    mjx_batch_size: int = 50
    unroll: int | None = None
    line_search: str = "sequential"

    def __post_init__(self):
        from pijax.trajopt.derivatives import PROVIDERS

        for key, valid in (
            ("variant", VARIANTS),
            ("derivatives", PROVIDERS),
            ("box", BOX_MODES),
            ("line_search", LINE_SEARCHES),
        ):
            value = getattr(self, key)
            if key in ("derivatives", "box") and value == AUTO:
                continue  # resolved per problem (for_problem)
            if not isinstance(value, str) or value not in valid:
                if key in ("derivatives", "box"):
                    valid = (AUTO, *valid)
                raise ValueError(f"unknown {key} {value!r}; valid: {', '.join(valid)}")
        _check_int("max_iterations", self.max_iterations, 1)
        _check_int("boxqp_iterations", self.boxqp_iterations, 1)
        _check_int("mjx_batch_size", self.mjx_batch_size, 1)
        _check_int("unroll", self.unroll, 1, optional=True)
        if not isinstance(self.eig_fix, bool):
            raise ValueError(f"eig_fix must be true or false (got {self.eig_fix!r})")
        if self.variant in SHOOTING_VARIANTS and self.box == "clamp_step":
            raise ValueError(
                f"box='clamp_step' is not a mode of variant={self.variant!r}; "
                "valid: auto, none, boxqp"
            )
        if self.derivatives == "native_fd" and self.expansion.dynamics_order > 1:
            raise ValueError(
                f"derivatives='native_fd' gives first-order dynamics only; "
                f"{self.variant} needs derivatives='autodiff', 'mjx_autodiff' "
                "or 'native_fd2'"
            )

    @property
    def expansion(self) -> Expansion:
        """The variant's :class:`Expansion`: which derivative orders of the
        dynamics and of the noise its backward pass uses (``VARIANTS``)."""
        return VARIANTS[self.variant]

    def for_problem(self, problem: Problem) -> SolverConfig:
        """This config with ``derivatives`` / ``box`` left ``"auto"`` resolved
        for ``problem`` (see the attributes); explicit values are kept."""
        derivatives, box = self.derivatives, self.box
        if derivatives == AUTO:
            second = self.expansion.dynamics_order > 1
            if problem.native is None:
                derivatives = "autodiff"
            elif jax.default_backend() == "cpu" and native_fd_supports(problem):
                derivatives = "native_fd2" if second else "native_fd"  # on the host
            else:  # an accelerator: differentiate the MJX step where it runs
                derivatives = "mjx_autodiff"
        if box == AUTO:
            box = "boxqp" if problem.bounded else "none"
        return dataclasses.replace(self, derivatives=derivatives, box=box)


class SolverParams(NamedTuple):
    """Numeric settings (arrays, so a sweep can ``vmap`` over them).

    Attributes:
        mu_init, mu_min, mu_max: regulariser start, floor and cap.
        mu_factor: ``delta_0`` of the mu schedule (> 1).
        eig_lambda: shift added after the eigenvalue fix.
        alphas: line-search step sizes ``[A]``, largest first.
        accept_ratio: accept a step when its actual reduction is positive and
            at least this fraction of the expected one.
        tol_fun: certificate: expected reduction of a full step at most
            ``tol_fun |J|``.
        tol_grad: certificate: ``max_k |Q_u|`` (projected onto the box) at most.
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


# Defaults per precision. float32 resolves a relative decrease of ~1e-7 at best,
# and its |Q_u| floors at ~1e-6 on the pendulum swing-up (measured), hence 1e-5.
# In float64, max |Q_u| <= 1e-5 is stricter than where crocoddyl's default stop
# (expected reduction < 1e-9) ends its unicycle (max |Q_u| = 1.7e-5) and puts
# all 100 unicycle starts of benchmarks/trajopt_crocoddyl.py within 4e-11
# (relative) of their tightly converged cost (1e-6 did within 3e-13, with 15 %
# more iterations); the pendulum and cart-pole certificates bind on tol_fun.
DEFAULT_TOLERANCES = {"float64": (1e-9, 1e-5), "float32": (1e-7, 1e-5)}


def _number(name, value, low, high, low_open, high_open, text):
    """Check a setting that must lie in a range; tracers pass unchecked."""
    if isinstance(value, jax.core.Tracer):
        return value
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {text} (got {value!r})") from None
    ok = arr.size > 0 and np.all(np.isfinite(arr))
    if ok:
        ok = np.all(arr > low) if low_open else np.all(arr >= low)
        ok = ok and (np.all(arr < high) if high_open else np.all(arr <= high))
    if not ok:
        raise ValueError(f"{name} must be {text} (got {value!r})")
    return value


def solver_params(
    mu_init: float = 0.0,
    mu_min: float = 1e-6,
    mu_max: float = 1e10,
    mu_factor: float = 1.6,
    eig_lambda: float = 1e-6,
    alphas: Sequence[float] | None = None,
    accept_ratio: float = 0.1,
    tol_fun: float | None = None,
    tol_grad: float | None = None,
) -> SolverParams:
    """Validate and build :class:`SolverParams`.

    ``alphas`` defaults to ``2^-k, k = 0..9`` (crocoddyl's), ``tol_fun`` and
    ``tol_grad`` to :data:`DEFAULT_TOLERANCES` of the default float precision.

    Raises:
        ValueError: one line naming the bad key and its valid range.
    """
    inf = np.inf
    dtype = jnp.result_type(float)
    dflt_fun, dflt_grad = DEFAULT_TOLERANCES[jnp.dtype(dtype).name]
    tol_fun = dflt_fun if tol_fun is None else tol_fun
    tol_grad = dflt_grad if tol_grad is None else tol_grad
    if alphas is None:
        alphas = 0.5 ** np.arange(10.0)
    _number("mu_init", mu_init, 0, inf, False, True, "a finite number >= 0")
    _number("mu_min", mu_min, 0, inf, True, True, "a finite number > 0")
    _number("mu_max", mu_max, 0, inf, True, True, "a finite number > mu_min")
    _number("mu_factor", mu_factor, 1, inf, True, True, "a finite number > 1")
    _number("eig_lambda", eig_lambda, 0, inf, False, True, "a finite number >= 0")
    _number("alphas", alphas, 0, 1, True, False, "a non-empty list in (0, 1]")
    _number("accept_ratio", accept_ratio, 0, 1, True, True, "a number in (0, 1)")
    _number("tol_fun", tol_fun, 0, 1, False, True, "a number in [0, 1)")
    _number("tol_grad", tol_grad, 0, inf, False, True, "a finite number >= 0")
    concrete = not any(isinstance(v, jax.core.Tracer) for v in (mu_min, mu_max))
    if concrete and np.any(np.asarray(mu_max, float) <= np.asarray(mu_min, float)):
        raise ValueError(f"mu_max must be a finite number > mu_min (got {mu_max!r})")
    if not isinstance(alphas, jax.core.Tracer):
        alphas = np.sort(np.ravel(np.asarray(alphas, float)))[::-1].copy()
        if alphas.size == 0:
            raise ValueError("alphas must be a non-empty list in (0, 1] (got [])")
    f = lambda v: jnp.asarray(v, dtype=dtype)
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


class _State(NamedTuple):
    """The loop state. ``lin``, ``k``, ``K`` and ``S`` are ``None`` where the
    iteration does not need them (:class:`_Plan`'s ``lean``, ``carry_*``)."""

    X: jax.Array
    U: jax.Array
    lin: Linearization | None
    k: jax.Array | None
    K: jax.Array | None
    mu: jax.Array
    delta: jax.Array
    cost: jax.Array
    history: jax.Array
    it: jax.Array
    done: jax.Array
    status: jax.Array
    S: jax.Array  # value Hessians behind the noise term of ``cost``: [T+1, n, n]
    noise: jax.Array  # that noise term, part of ``cost`` (0 without noise)
    expected: jax.Array
    grad: jax.Array
    # mu was reset to 0 after a search that found no measurable decrease at a
    # larger mu (cleared by an accepted step): the certificate's recheck
    rechecked: jax.Array
    # The batch solver's line search, one trial per trip (:class:`_Plan`'s
    # ``staged``; None elsewhere): the index of the next step size to try
    # (0: a new iteration) and whether a trial of this search was finite.
    trial: jax.Array | None
    finite: jax.Array | None


def _noise_psd(problem: Problem, Vxx, expansion: Expansion):
    """The positive semi-definite parts ``[T, n, n]`` of ``V_xx`` at steps
    ``1 .. T``, which the noise term weights (``None`` without noise).

    One batched eigendecomposition per new ``V_xx``, shared by every cost that
    uses it: two or more of these at once (each waits on XLA:CPU's thread
    pool for its batch) deadlocked the pool on the finger.
    """
    if expansion.noise_order == 0 or problem.noise is None:
        return None
    return jax.vmap(psd_part)(Vxx[1:])


def _noise_term(problem: Problem, X, U, P, params):
    """Eq. 2.59 / 8.7: ``1/2 sum_k sum_i c_i^T S_{k+1} c_i`` with ``S = P``
    from :func:`_noise_psd` (0 without noise), so never negative."""
    if P is None:
        return jnp.zeros((), X.dtype)
    ts = jnp.arange(U.shape[0])
    c = jax.vmap(lambda x, u, t: noise_columns(problem, x, u, t, params))(X[:-1], U, ts)
    return 0.5 * jnp.einsum("tip,tij,tjp->", c, P, c)


def forward_pass(
    problem: Problem, X, U, k, K, alpha, params, lower, upper, clip, unroll=None,
    lanes=False,
):  # fmt: skip
    """The forward pass: the closed-loop roll-out ``u_t = U_t + alpha k_t +
    K_t (x_t - X_t)`` from ``X_0`` (thesis Table 8.1), one line-search trial's
    trajectory ``(X_new: [T+1, n], U_new: [T, m])``.

    Args:
        X, U: nominal ``[T+1, n]``, ``[T, m]``; k, K: gains ``[T, m]``,
            ``[T, m, n]``; alpha: step size; lower, upper: bounds ``[m]``;
            clip: clip each ``u_t`` to them; unroll: time steps per scan trip.
        lanes: every array carries a trailing batch axis (``X: [T+1, n, B]``,
            ``params`` leaves ``[..., B]``) and the step runs vmapped over it.
    """

    def stepper(x, u, t):
        if not lanes:
            return step(problem, x, u, t, params)
        f = jax.vmap(lambda x, u, p: step(problem, x, u, t, p), in_axes=-1, out_axes=-1)
        return f(x, u, params)

    def body(x, inp):
        t, xb, ub, kt, Kt = inp
        u = ub + alpha * kt + mv(Kt, x - xb)
        if clip:
            u = jnp.clip(u, lower, upper)
        x_next = stepper(x, u, t)
        return x_next, (x_next, u)

    ts = jnp.arange(U.shape[0])
    unroll = 1 if unroll is None else unroll  # (compile time: backward.UNROLL_ONE)
    _, (Xn, Un) = jax.lax.scan(body, X[0], (ts, X[:-1], U, k, K), unroll=unroll)
    return jnp.concatenate([X[:1], Xn], axis=0), Un


def _trial(
    problem: Problem, X, U, k, K, alpha, params, lower, upper, clip, unroll=None
):
    """One line-search trial: :func:`forward_pass` and the deterministic cost of
    its trajectory, ``(X, U, J)``. Under ``vmap`` it runs once with the batch
    axis last (:func:`~pijax.trajopt.linalg.batch_last`; measured on the
    batched unicycle: 0.40 against 0.69 ms a trial for 100 problems).
    """

    def cost(X, U, p):
        return trajectory_cost(problem, X, U, p)

    def run(lanes):
        def trial(X, U, k, K, alpha, params, lower, upper):
            Xn, Un = forward_pass(
                problem, X, U, k, K, alpha, params, lower, upper, clip, unroll, lanes
            )
            J = jax.vmap(cost, in_axes=-1) if lanes else cost
            return Xn, Un, J(Xn, Un, params)

        return trial

    return batch_last(run(False), run(True))(X, U, k, K, alpha, params, lower, upper)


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


# ----------------------------------------------------------------------------
# The solver's stages: module-level and pure. A solve of one problem fixes its
# Python-level choices once (:func:`_plan`), then runs
#
#     state = _init_state(plan, x0, U0, params, sp)
#     while not state.done:  state = _iterate(plan, state, params, sp)
#     result = _finish(plan, state, params, sp)
#
# where one iteration is :func:`_backward_step` (the regularised backward pass
# and the certificate), :func:`_line_search` (the forward roll-outs) and
# :func:`_update` (accept or reject, the mu schedule, the status). The public
# seam for code that drives the loop itself (benchmarks, tests) is
# :func:`solver_steps`.


@dataclasses.dataclass(frozen=True, eq=False)
class _Plan:
    """What a solve of one problem fixes before its loop is traced (Python
    values and constants, no tracer): the resolved config and what the
    iteration carries and computes.

    The loop carries only what the next iteration reads. With ``autodiff``
    derivatives the expansion is recomputed from ``(X, U)`` at the start of
    each iteration rather than carried (``lean``: a rejected step repeats a
    cheap linearisation; for pure-JAX dynamics the batched backward pass
    computes it step by step, ``in_pass``,
    :class:`~pijax.trajopt.derivatives.Stepwise`), except by the noisy
    variants, whose line search expands the accepted trial anyway. With
    ``lean_gains`` (the batch solver) the gains and value Hessians of the
    result also come from one backward pass at the final trajectory in
    :func:`_finish` (for a certified solution the numbers the last iteration
    computed: the same inputs) instead of being carried (``carry_K``); the
    box-QP's warm start ``k`` (``carry_k``) and the noise term's ``S``
    (``carry_S``) are carried only where they are used. Under ``vmap`` every
    carried array is copied and selected per iteration (measured on the
    batched unicycle: 20 % of the solve for the expansion, 15 % for ``k``,
    ``K`` and ``S``); for one problem carrying them costs less than the extra
    backward pass.
    """

    problem: Problem
    config: SolverConfig  # resolved for the problem (SolverConfig.for_problem)
    expansion: Expansion  # the variant's
    # Safeguard of the second-order variants: where the full expansion has no
    # positive-definite H at this mu (far from the optimum the dynamics'
    # curvature times a large V_x makes the local model unbounded below), the
    # iteration takes the Gauss-Newton model (the second-order terms dropped:
    # iLQR's, or iLQG's for sddp) before mu is raised.
    gauss_newton: Expansion
    second_order: bool
    eps: jax.Array  # machine epsilon of the solve's precision
    lower: jax.Array  # control bounds [m] (infinite without)
    upper: jax.Array
    use_boxqp: bool
    clamp_step: bool
    clip: bool  # the roll-out clips the controls to the box
    noisy: bool  # the objective has the noise term (ilqg / sddp with noise)
    lean: bool  # the expansion recomputed, not carried
    in_pass: bool  # ... and left to the backward pass (Stepwise)
    carry_K: bool
    carry_k: bool
    carry_S: bool
    # The batch solver's sequential line search takes one trial per trip of
    # the solver's loop (:func:`_line_search`), where the expansion is in the
    # pass: a rejected trial then costs a backward pass more (on the batched
    # unicycle about 2.5 trials' time, for 2 % of the iterations); through an
    # MJX step the expansion it repeats is dearer, and that case is not
    # measured.
    staged: bool
    # the line search extrapolates an accepted largest step (_extrapolate):
    # the noise-free variants without clamp_step's step-size reduction
    extrapolate: bool
    terms: dict  # step_terms of the full (False) and Gauss-Newton (True) model


def _plan(problem: Problem, config: SolverConfig, dtype, lean_gains=False) -> _Plan:
    """The :class:`_Plan` of a single-shooting variant for ``problem``."""
    config = config.for_problem(problem)
    expansion = config.expansion
    lower, upper = problem.bounds(dtype)
    cheap = config.derivatives == "autodiff"  # host / MJX expansions are dear
    noisy = expansion.noise_order > 0 and problem.noise is not None
    # The noisy variants carry the expansion anyway: their line search expands
    # the accepted trial (overshoot test), and that expansion is the next
    # iteration's.
    lean = cheap and not noisy
    carry_K = not (cheap and lean_gains)  # else recomputed in _finish
    use_boxqp = config.box == "boxqp" and problem.bounded
    gauss_newton = Expansion(1, min(expansion.noise_order, 1))
    # The lean expansion of pure-JAX dynamics is left to the backward pass
    # (derivatives.Stepwise), whose batched pass computes each step's terms
    # where it reaches them (backward_pass's step_terms). Not through an MJX
    # step (a problem with a native model): inside the loop its Jacobians
    # compile and run far slower (measured for one pendulum solve with the
    # expansion inside the loop: DDP first call 13.9 -> 102 s, iLQR 0.17 ->
    # 0.55 s a solve; a batch through MJX that way is not measured).
    in_pass = lean and problem.native is None
    return _Plan(
        problem=problem,
        config=config,
        expansion=expansion,
        gauss_newton=gauss_newton,
        second_order=expansion.dynamics_order > 1 or expansion.noise_order > 1,
        eps=jnp.finfo(dtype).eps,
        lower=lower,
        upper=upper,
        use_boxqp=use_boxqp,
        clamp_step=config.box == "clamp_step" and problem.bounded,
        clip=problem.bounded and config.box != "none",
        noisy=noisy,
        lean=lean,
        in_pass=in_pass,
        carry_K=carry_K,
        carry_k=use_boxqp or carry_K,  # the box-QP's warm start
        carry_S=noisy or carry_K,  # the noise term's value Hessians
        staged=in_pass and lean_gains and config.line_search == "sequential",
        extrapolate=not noisy and config.box != "clamp_step",
        terms={
            gn: step_terms(problem, gauss_newton if gn else expansion)
            for gn in (False, True)
        },  # fmt: skip
    )


def _linearize(plan: _Plan, X, U, params) -> Linearization:
    """The variant's expansion at ``(X, U)`` by the config's provider."""
    config = plan.config
    return linearize(
        plan.problem, X, U, params, plan.expansion, config.derivatives,
        config.mjx_batch_size,
    )  # fmt: skip


def _backward(plan: _Plan, lin, U, mu, k_warm, q: SolverParams, gn=False, lanes=False):
    """One backward pass (eq. 2.89) at regulariser ``mu``, of the full model or
    (``gn``) the Gauss-Newton one."""
    config = plan.config
    return backward_pass(
        lin,
        U,
        mu,
        q.eig_lambda,
        plan.lower,
        plan.upper,
        k_warm,
        plan.gauss_newton if gn else plan.expansion,
        eig_fix=config.eig_fix,
        use_boxqp=plan.use_boxqp,
        boxqp_iterations=config.boxqp_iterations,
        unroll=config.unroll,
        lanes=lanes,
        step_terms=plan.terms[gn] if isinstance(lin, Stepwise) else None,
    )


def _retries(
    plan: _Plan, full, gn, mu, delta, q: SolverParams, batched=False, lanes=False
):
    """Backward passes ``full(mu)`` (then ``gn(mu)``, the Gauss-Newton model,
    for second-order variants), raising ``mu`` until every ``Q_uu + mu I`` is
    PD: for one problem (``mu: []``) or a batch (``mu: [B]``, passes of the
    whole batch). The sequence of attempts is the same for every problem (full
    at mu, Gauss-Newton at mu, full at the raised mu, ...), so all problems
    still searching are at the same attempt: ``phase`` is one number, and each
    attempt is one pass of one model (the Gauss-Newton one without the
    second-order terms). With ``lanes`` the batch's passes take and give
    arrays with the batch axis last (``backward_pass(..., lanes=True)``).
    Returns ``(mu, delta, BackwardResult)``."""
    second_order = plan.second_order

    def todo(mu, phase, bwd):  # the Gauss-Newton model is tried at every mu
        gn_left = (phase == 0) if second_order else jnp.zeros((), bool)
        return ~bwd.ok & ((mu <= q.mu_max) | gn_left)

    def again(c):
        return jnp.any(todo(c[0], c[2], c[3]))

    def retry(c):
        mu, delta, phase, bwd = c
        redo = todo(mu, phase, bwd)
        to_gn = (phase == 0) if second_order else jnp.zeros((), bool)
        mu_u, delta_u = mu_up(mu, delta, q)
        up = redo & ~to_gn
        mu = jnp.where(up, mu_u, mu)
        delta = jnp.where(up, delta_u, delta)
        new = jax.lax.cond(to_gn, gn, full, mu) if second_order else full(mu)

        def keep(a, b):  # (lanes: the batch axis last, as redo's)
            if lanes:
                return jnp.where(redo, a, b)
            return jnp.where(
                redo.reshape(redo.shape + (1,) * (a.ndim - redo.ndim)), a, b
            )

        bwd = jax.tree.map(keep, new, bwd) if batched else new
        return mu, delta, (1 - phase) if second_order else phase, bwd

    c0 = (mu, delta, jnp.zeros((), jnp.int32), full(mu))
    mu, delta, _, bwd = jax.lax.while_loop(again, retry, c0)
    return mu, delta, bwd


def _regularised_one(plan: _Plan, lin, U, mu, delta, k_warm, q):
    """:func:`_retries` for one problem."""
    if isinstance(lin, Stepwise):  # expanded once for all attempts
        lin = expand_steps(lin, U, plan.terms[False])

    def model(gn):
        return lambda mu: _backward(plan, lin, U, mu, k_warm, q, gn)

    return _retries(plan, model(False), model(True), mu, delta, q)


def _regularised_batch(plan: _Plan, lin, U, mu, delta, k_warm, q):
    """:func:`_retries` for a batch (a leading batch axis, ``q`` too)."""
    m = U.shape[-1]
    config = plan.config
    if runs_batch_last(lin, plan.expansion, m, config.eig_fix, plan.use_boxqp):
        # Every attempt runs on the expansion moved batch-last once, not per
        # attempt by the pass's own batch rule inside this loop and its
        # conditional. Measured on 100 unicycle problems, one thread: a DDP
        # pass 0.84 ms on batch-last arrays against 1.63 ms with the layout
        # copies of its second-order terms (fxx, fxu, fuu), and the batched
        # ddp solve 128 -> 91 ms (same iterates, bitwise).
        last = jax.tree.map(lambda a: jnp.moveaxis(a, 0, -1), (lin, U, k_warm))

        def lanes(gn):
            return lambda mu: _backward(plan, *last[:2], mu, last[2], q, gn, lanes=True)

        mu, delta, bwd = _retries(
            plan, lanes(False), lanes(True), mu, delta, q, batched=True, lanes=True
        )
        return mu, delta, jax.tree.map(lambda a: jnp.moveaxis(a, -1, 0), bwd)

    def model(gn):
        per = jax.vmap(lambda *a: _backward(plan, *a, gn))
        return lambda mu: per(lin, U, mu, k_warm, q)

    return _retries(plan, model(False), model(True), mu, delta, q, batched=True)


def _regularised(plan: _Plan):
    """``(lin, U, mu, delta, k_warm, q) -> (mu, delta, BackwardResult)``:
    the regularised backward pass. Under vmap the loop of the second-order
    variants runs once for the batch (batch_rule), not per problem with both
    models' selects. (A custom_vmap function closes over no tracer: the
    solver's numbers are an argument.) The first-order variants use it only
    in :func:`_finish`: their iterations take one attempt per trip."""
    one = functools.partial(_regularised_one, plan)
    if not plan.second_order:
        return one
    return batch_rule(one, functools.partial(_regularised_batch, plan))


def _expansion_at(plan: _Plan, s: _State, params):
    """The expansion at ``(s.X, s.U)``: recomputed (lean) or carried."""
    if plan.in_pass:
        return stepwise(plan.problem, s.X, params)
    return _linearize(plan, s.X, s.U, params) if plan.lean else s.lin


def _warm(plan: _Plan, s: _State):
    """The box-QP's warm start (unused without the box-QP)."""
    return s.k if plan.carry_k else jnp.zeros_like(s.U)


def _regularised_pass(plan: _Plan, s: _State, params, sp: SolverParams):
    """The regularised backward pass at ``(s.X, s.U)``: ``(mu, delta,
    BackwardResult)``."""
    lin = _expansion_at(plan, s, params)
    return _regularised(plan)(lin, s.U, s.mu, s.delta, _warm(plan, s), sp)


def _init_state(plan: _Plan, x0, U0, params, sp: SolverParams, X0=None) -> _State:
    """The loop's first state: the roll-out of ``U0`` (clipped to the box
    where the roll-out clips) from ``x0``."""
    del X0  # single shooting (checked by _check_states)
    problem, dtype = plan.problem, x0.dtype
    U0 = jnp.clip(U0, plan.lower, plan.upper) if plan.clip else U0
    X0 = rollout(problem, x0, U0, params)
    J0 = trajectory_cost(problem, X0, U0, params)
    T, n, m = U0.shape[0], x0.shape[0], U0.shape[1]
    history = jnp.full((plan.config.max_iterations + 1,), jnp.nan, dtype)
    bad0 = ~jnp.isfinite(J0)
    return _State(
        X=X0,
        U=U0,
        lin=None if plan.lean else _linearize(plan, X0, U0, params),
        k=jnp.zeros_like(U0) if plan.carry_k else None,
        K=jnp.zeros((T, m, n), dtype) if plan.carry_K else None,
        mu=sp.mu_init,
        delta=jnp.ones((), dtype),
        cost=J0,
        history=history.at[0].set(J0),
        it=jnp.zeros((), jnp.int32),
        done=bad0,
        status=jnp.where(bad0, DIVERGED, MAX_ITERATIONS).astype(jnp.int32),
        S=jnp.zeros((T + 1, n, n), dtype) if plan.carry_S else None,
        noise=jnp.zeros((), dtype),  # the noise term of ``cost`` (S = 0)
        expected=jnp.full((), jnp.inf, dtype),
        grad=jnp.full((), jnp.inf, dtype),
        rechecked=jnp.zeros((), bool),
        trial=jnp.zeros((), jnp.int32) if plan.staged else None,
        finite=jnp.zeros((), bool) if plan.staged else None,
    )


class _Pass(NamedTuple):
    """One iteration's regularised backward pass and its certificate
    (:func:`_backward_step`)."""

    bwd: BackwardResult
    mu: jax.Array  # the regulariser the pass succeeded at
    delta: jax.Array
    retry: jax.Array  # first-order variants: the pass failed, raise mu next trip
    new: jax.Array  # the pass's outputs replace the carried ones
    S: jax.Array | None  # value Hessians of the noise term (None without)
    P: jax.Array | None  # their PSD parts (_noise_psd)
    J_cur: jax.Array  # the current objective, re-based on S
    Qu: jax.Array  # [T, m], projected onto the box where the roll-out clips
    grad: jax.Array  # max |Qu|
    gamma: jax.Array  # clamp_step's largest feasible step (1 otherwise)
    expected: jax.Array  # the model's reduction of a full step
    certified: jax.Array


def _backward_step(plan: _Plan, s: _State, params, sp: SolverParams) -> _Pass:
    """The backward pass of one iteration (module docstring) and the
    certificate, checked before any step."""
    problem = plan.problem
    live = ~s.done
    if plan.second_order:
        mu, delta, bwd = _regularised_pass(plan, s, params, sp)
        retry = jnp.zeros((), bool)
    else:
        # One attempt per trip of the solver's loop: a failed pass raises mu
        # for the next trip (same X, U; not an iteration). The same sequence
        # of passes as a loop inside the iteration, but no loop or conditional
        # that copies the pass's outputs in the common case (measured: 15-20 %
        # of a batched unicycle solve).
        lin = _expansion_at(plan, s, params)
        bwd = _backward(plan, lin, s.U, s.mu, _warm(plan, s), sp)
        mu, delta = s.mu, s.delta
        retry = live & ~bwd.ok & (s.mu <= sp.mu_max)
    new = live & bwd.ok
    if plan.carry_S:
        # Re-base the current expected cost on the new S (eq. 8.7, last line).
        S = jnp.where(new, bwd.Vxx, s.S)
        P = _noise_psd(problem, S, plan.expansion)
        J_cur = s.cost - s.noise + _noise_term(problem, s.X, s.U, P, params)
    else:
        S, P, J_cur = None, None, s.cost

    lower, upper = plan.lower, plan.upper
    Qu = projected_gradient(bwd.Qu, s.U, lower, upper) if plan.clip else bwd.Qu
    grad = jnp.max(jnp.abs(Qu))
    gamma = _max_feasible_step(s.U, bwd.k, lower, upper) if plan.clamp_step else 1.0
    expected = -(gamma * bwd.dV[0] + gamma**2 * bwd.dV[1])
    certified = (
        bwd.ok
        & (mu <= sp.mu_min)
        & (expected <= sp.tol_fun * jnp.abs(J_cur))
        & (grad <= sp.tol_grad)
    )
    return _Pass(bwd, mu, delta, retry, new, S, P, J_cur, Qu, grad, gamma,
                 expected, certified)  # fmt: skip


def _select(ok, new, old):
    """Pytrees: ``new`` where ``ok``, else ``old``."""
    return jax.tree.map(lambda a, b: jnp.where(ok, a, b), new, old)


def _trial_at(plan: _Plan, s: _State, ps: _Pass, alpha, params):
    """A line-search trial at step ``alpha``: ``(X, U, J)`` with the noise
    term of ``ps.P`` in ``J``."""
    problem, bwd = plan.problem, ps.bwd
    Xn, Un, J = _trial(problem, s.X, s.U, bwd.k, bwd.K, alpha, params, plan.lower,
                       plan.upper, plan.clip, plan.config.unroll)  # fmt: skip
    return Xn, Un, J + _noise_term(problem, Xn, Un, ps.P, params)


def _decreases(ps: _Pass, alpha, J, sp: SolverParams):
    """A real decrease, a fair share of the model's at step ``alpha``."""
    expected = -(alpha * ps.bwd.dV[0] + alpha**2 * ps.bwd.dV[1])
    actual = ps.J_cur - J
    ok = actual >= sp.accept_ratio * expected
    return jnp.isfinite(J) & (actual > 0) & ok


def _promising(ps: _Pass, alpha, J):
    """Doubling the step ``alpha`` is expected to lower the objective ``J``
    there further: the quadratic through the objective at 0, its slope
    ``dV_0`` (the model's first-order term, eq. 2.89) and ``J`` at ``alpha``
    has ``q(2 alpha) < q(alpha)``, i.e. its minimum beyond ``1.5 alpha``,
    i.e. the measured reduction exceeds ``2/3`` of the first-order one
    (an exact Newton step on a quadratic reduces by ``1/2`` of it: never)."""
    slope = ps.bwd.dV[0]
    return (slope < 0) & jnp.isfinite(J) & (ps.J_cur - J > (2.0 / 3.0) * alpha * -slope)


def _extrapolate(plan: _Plan, s: _State, ps: _Pass, go, alpha, X, U, J, params):
    """The step past an accepted largest step size ``alpha`` (``go``): while
    doubling is :func:`_promising`, roll out twice the step and keep it
    where it lowers the objective further (at most ``_DOUBLINGS`` times;
    the extrapolation of line searches for Newton-type steps, Nocedal &
    Wright 2006, section 3.5). Where the Gauss-Newton model's curvature
    exceeds the objective's along the step (iLQR away from small residuals:
    the dropped ``V_x f_xx`` terms), its full steps are too short, each
    iteration reducing the cost by about twice what the model expects, and
    the solve converges slowly; measured on the pendulum swing-up (T = 200,
    float64): 756 iterations without, at mu = 0 and a full step every
    iteration from the 12th. ``(X, U, J)`` of the step taken."""

    def more(c):
        return c[0] & (c[1] < _DOUBLINGS)

    def double(c):
        _, i, a, X_, U_, J_ = c
        Xn, Un, Jn = _trial_at(plan, s, ps, 2.0 * a, params)
        better = jnp.isfinite(Jn) & (Jn < J_)
        a, X_, U_, J_ = _select(better, (2.0 * a, Xn, Un, Jn), (a, X_, U_, J_))
        return better & _promising(ps, a, J_), i + 1, a, X_, U_, J_

    c0 = (go & _promising(ps, alpha, J), 0, alpha, X, U, J)
    _, _, _, X, U, J = jax.lax.while_loop(more, double, c0)
    return X, U, J


def _overshoots(plan: _Plan, s: _State, ps: _Pass, Xn, Un, params, sp: SolverParams):
    """The noisy variants' overshoot test of a trial (module docstring):
    ``(overshoots, expansion at the trial)``.

    The field ``Q_u(U; S(U))`` at the trial, from a backward pass there (its
    own S, eqs 8.6-8.7), opposes the step by more than _CURVATURE times the
    start's slope along it (the upper side of the strong Wolfe curvature
    condition). Waived where the pass at the trial fails or the step is
    truncated by the box (clamp_step, gamma < 1). The trial's expansion comes
    back too: if the trial is accepted it is the next iteration's (carried).
    """
    lin_n = _linearize(plan, Xn, Un, params)
    at = _backward(plan, lin_n, Un, ps.mu, _warm(plan, s), sp)
    Q_at = at.Qu
    if plan.clip:
        Q_at = projected_gradient(at.Qu, Un, plan.lower, plan.upper)
    dU = Un - s.U
    back = jnp.sum(Q_at * dU) > _CURVATURE * jnp.abs(jnp.sum(ps.Qu * dU))
    return at.ok & back & (ps.gamma >= 1.0), lin_n


def _parallel_search(plan: _Plan, s: _State, ps: _Pass, alphas, params, sp):
    """Every step size's trial at once (``vmap``); the largest accepted one:
    ``(found, X, U, J, any_finite, lin)``."""
    Xs, Us, Js = jax.vmap(lambda a: _trial_at(plan, s, ps, a, params))(alphas)
    goods = jax.vmap(lambda a, J: _decreases(ps, a, J, sp))(alphas, Js)
    lin0 = s.lin if plan.noisy else None
    lin = lin0
    if plan.noisy:  # every step size's test (an expansion and a pass each)

        def test(X, U):
            return _overshoots(plan, s, ps, X, U, params, sp)

        over, lins = jax.vmap(test)(Xs, Us)
        tested = goods & ~over  # (none: the largest decreasing one)
        goods = jnp.where(jnp.any(tested), tested, goods)
    idx = jnp.argmax(goods)
    if plan.noisy:
        lin = _select(goods[idx], jax.tree.map(lambda a: a[idx], lins), lin0)
    finite = jnp.any(jnp.isfinite(Js))
    X, U, J = Xs[idx], Us[idx], Js[idx]
    if plan.extrapolate:
        go = goods[idx] & (idx == 0)
        X, U, J = _extrapolate(plan, s, ps, go, alphas[0], X, U, J, params)
    return goods[idx], X, U, J, finite, lin


def _sequential_search(plan: _Plan, s: _State, ps: _Pass, alphas, params, sp):
    """Largest step first, stopping at the first accepted one:
    ``(found, X, U, J, any_finite, lin)``."""
    lin0 = s.lin if plan.noisy else None

    def untried(c):
        return ~c[1] & (c[0] < alphas.shape[0])

    def attempt(c):  # the next trial that decreases the objective
        i, _, X_, U_, J_, fin = c
        Xn, Un, J = _trial_at(plan, s, ps, alphas[i], params)
        ok = _decreases(ps, alphas[i], J, sp)
        X_, U_, J_ = _select(ok, (Xn, Un, J), (X_, U_, J_))
        return i + 1, ok, X_, U_, J_, fin | jnp.isfinite(J)

    c0 = (0, jnp.zeros((), bool), s.X, s.U, ps.J_cur, jnp.zeros((), bool))
    if not plan.noisy:
        i, found, X_, U_, J_, fin = jax.lax.while_loop(untried, attempt, c0)
        if plan.extrapolate:
            go = found & (i == 1)
            X_, U_, J_ = _extrapolate(plan, s, ps, go, alphas[0], X_, U_, J_, params)
        return found, X_, U_, J_, fin, lin0

    # Noisy variants: the overshoot test (an expansion and a backward pass)
    # runs only on a trial that decreases the objective; if it overshoots, the
    # search goes on with the smaller steps, and if every decreasing trial
    # overshoots, the first (largest) of them is taken, as without the test:
    # the test only ever prefers a smaller step (alone, it rejected every step
    # on the finger tap near the start, a cost of 20 where 0.005 is reached).
    # (Not a lax.cond around the test: a host-callback expansion inside a
    # conditional inside the loops hung XLA:CPU on the finger.)
    def tested(c):
        i, _, best, fin, first, has = c
        start = (i, jnp.zeros((), bool), s.X, s.U, ps.J_cur, fin)
        i, dec, Xc, Uc, Jc, fin = jax.lax.while_loop(untried, attempt, start)
        over, lin_n = _overshoots(plan, s, ps, Xc, Uc, params, sp)
        ok = dec & ~over  # (the test is wasted when none decreased)
        cand = (Xc, Uc, Jc, lin_n)
        first = _select(dec & ~has, cand, first)
        return i, ok, _select(ok, cand, best), fin, first, has | dec

    none = (s.X, s.U, ps.J_cur, lin0)
    fin0, no = jnp.zeros((), bool), jnp.zeros((), bool)
    _, found, best, fin, first, has = jax.lax.while_loop(
        untried, tested, (0, no, none, fin0, none, no)
    )
    X_, U_, J_, lin_ = _select(found, best, first)
    return found | has, X_, U_, J_, fin, lin_


class _Search(NamedTuple):
    """A line search's outcome (:func:`_line_search`)."""

    found: jax.Array  # an accepted step
    X: jax.Array
    U: jax.Array
    J: jax.Array
    finite: jax.Array  # some trial had a finite cost
    lin: Linearization | None  # noisy variants: the accepted trial's expansion
    searching: jax.Array  # staged: the search goes on at the next trip


def _line_search(
    plan: _Plan, s: _State, ps: _Pass, can_step, params, sp: SolverParams
) -> _Search:
    """The forward roll-outs of one iteration, ``u = U + alpha k + K (x -
    X)`` for the step sizes ``sp.alphas`` (times clamp_step's ``gamma``)."""
    alphas = sp.alphas * ps.gamma
    lin0 = s.lin if plan.noisy else None
    if plan.staged:
        # One trial per trip: a search whose trial is rejected goes on at the
        # next trip with the next step size, from the same (X, U) and mu,
        # whose backward pass (recomputed there: the same inputs, so the same
        # gains, and for ddp the same regularisation attempts' outcome) costs
        # a pass per rejected trial. A search loop inside the iteration runs,
        # under vmap, every problem's search as long as the batch's longest
        # and copies its carry; rejected trials are rare (on the 100 unicycle
        # problems of the crocoddyl benchmark, 98 in 5216 ilqr iterations,
        # mostly in the first five) but one in the batch is enough. Measured
        # there, in one process: batched ilqr 122 -> 115, 117 -> 116 and 137
        # -> 130 ms, ddp 82 -> 67 ms, the same iterations and costs (bitwise).
        X_new, U_new, J_new = _trial_at(plan, s, ps, alphas[s.trial], params)
        found = _decreases(ps, alphas[s.trial], J_new, sp)
        finite = s.finite | jnp.isfinite(J_new)
        if plan.extrapolate:
            go = found & (s.trial == 0)
            X_new, U_new, J_new = _extrapolate(
                plan, s, ps, go, alphas[0], X_new, U_new, J_new, params
            )
        searching = can_step & ~found & (s.trial + 1 < alphas.shape[0])
        return _Search(found, X_new, U_new, J_new, finite, lin0, searching)
    search = (
        _parallel_search
        if plan.config.line_search == "parallel"
        else _sequential_search
    )

    def skip(_):
        return jnp.zeros((), bool), s.X, s.U, ps.J_cur, jnp.ones((), bool), lin0

    out = jax.lax.cond(
        can_step, lambda _: search(plan, s, ps, alphas, params, sp), skip, None
    )
    return _Search(*out, jnp.zeros((), bool))


def _update(
    plan: _Plan, s: _State, ps: _Pass, search: _Search, can_step, boxed, params,
    sp: SolverParams,
) -> _State:  # fmt: skip
    """The end of an iteration: accept or keep, the mu schedule (down on an
    accepted step, up on a failed search or pass), the stopping rule and the
    status."""
    problem, bwd = plan.problem, ps.bwd
    stepped = can_step & ~search.searching  # this trip ends an iteration
    accept = can_step & search.found
    failed = stepped & ~search.found

    X = jnp.where(accept, search.X, s.X)
    U = jnp.where(accept, search.U, s.U)
    if plan.lean:
        lin = None
    elif plan.noisy:  # the accepted trial's expansion (s.lin otherwise)
        lin = search.lin
    else:
        lin = jax.lax.cond(
            accept, lambda X, U: _linearize(plan, X, U, params), lambda X, U: s.lin,
            X, U,
        )  # fmt: skip
    mu, delta = ps.mu, ps.delta
    mu_d, delta_d = mu_down(mu, delta, sp)
    mu_u, delta_u = mu_up(mu, delta, sp)
    raise_mu = failed | ps.retry
    mu_new = jnp.where(accept, mu_d, jnp.where(raise_mu, mu_u, mu))
    delta = jnp.where(accept, delta_d, jnp.where(raise_mu, delta_u, delta))
    cost = jnp.where(accept, search.J, ps.J_cur)
    it = s.it + stepped.astype(jnp.int32)
    # (a select, not ``.at[it].set``: under vmap that scatter became a loop
    # over the batch, a trip per problem)
    slot = jnp.arange(s.history.shape[0]) == it
    history = jnp.where(slot & stepped, cost, s.history)

    # a failed search that more mu cannot help: stop_rule
    unresolvable = failed & (ps.expected <= 100 * plan.eps * jnp.abs(ps.J_cur))
    recheck, capped, stuck, mu_new, delta = stop_rule(
        failed, unresolvable, mu, mu_new, delta, s.rechecked, sp
    )
    status = jnp.select(
        [
            ps.certified,
            (~bwd.ok & ~ps.retry) | (capped & ~search.finite),
            boxed | (stuck & plan.clamp_step & (ps.gamma < 1.0)),
            stuck,
        ],
        [CONVERGED, DIVERGED, INFEASIBLE_BOX, STALLED],
        MAX_ITERATIONS,
    ).astype(jnp.int32)
    done = (~can_step & ~ps.retry) | stuck

    return _State(
        X=X,
        U=U,
        lin=lin,
        k=jnp.where(ps.new, bwd.k, s.k) if plan.carry_k else None,
        K=jnp.where(ps.new, bwd.K, s.K) if plan.carry_K else None,
        history=history,
        it=it,
        done=s.done | done,
        S=ps.S,
        trial=jnp.where(search.searching, s.trial + 1, 0) if plan.staged else None,
        finite=search.searching & search.finite if plan.staged else None,
        **kept(
            s,
            mu=mu_new,
            delta=delta,
            cost=cost,
            status=status,
            noise=_noise_term(problem, X, U, ps.P, params),
            expected=ps.expected,
            grad=ps.grad,
            rechecked=(s.rechecked | recheck) & ~accept,
        ),
    )


def _iterate(plan: _Plan, s: _State, params, sp: SolverParams) -> _State:
    """One trip of the solver's loop: backward pass and certificate, line
    search, update.

    A finished state (``s.done``) comes out unchanged, so that a batch can run
    every problem's iteration and keep the finished ones by the selects the
    iteration has anyway (``live`` gates every update) rather than by
    selecting the whole state afterwards (measured on the 100 unicycle
    problems of benchmarks/trajopt_crocoddyl.py, in one process: ilqr 126 ->
    122 and 151 -> 145 ms, ddp 86 -> 83 ms)."""
    ps = _backward_step(plan, s, params, sp)
    can_step = ~s.done & ps.bwd.ok & ~ps.certified & (s.it < plan.config.max_iterations)
    if plan.clamp_step:
        boxed = can_step & (ps.gamma <= plan.eps)  # no feasible step left
        can_step = can_step & ~boxed
    else:
        boxed = jnp.zeros((), bool)
    search = _line_search(plan, s, ps, can_step, params, sp)
    return _update(plan, s, ps, search, can_step, boxed, params, sp)


def _finish(plan: _Plan, s: _State, params, sp: SolverParams) -> TrajOptResult:
    """The result of a finished state: gains and value Hessians carried or
    (``lean_gains``) from the last iteration's backward pass, recomputed."""
    k, K, Vxx = s.k, s.K, s.S
    if not plan.carry_K:
        _, _, bwd = _regularised_pass(plan, s, params, sp)
        k, K = bwd.k, bwd.K
        Vxx = s.S if plan.carry_S else bwd.Vxx
    return result_of(s, k, K, Vxx)


class SolverSteps(NamedTuple):
    """The solver's loop in three pure, jit-able pieces for one problem
    (:func:`solver_steps`); ``solve`` is

        state = init(x0, U0, X0)
        state = jax.lax.while_loop(lambda s: ~s.done, iterate, state)
        result = finish(state)

    Attributes:
        init: ``(x0: [n], U0: [T, m], X0: [T+1, n] | None = None) -> state``
            (``X0``: initial states of ``fddp``).
        iterate: ``state -> state``: one trip of the loop (an iteration, or
            a regularisation attempt / line-search trial that does not count
            as one); a finished state (``state.done``) comes out unchanged, so
            it can be ``vmap``-ed over a batch.
        finish: ``state -> TrajOptResult``.

    The state is a NamedTuple whose fields ``X``, ``U``, ``cost``, ``it``,
    ``mu``, ``done`` and ``status`` mean what the result's do; the rest are
    internal to the variant.
    """

    init: Callable
    iterate: Callable
    finish: Callable


def solver_steps(
    problem: Problem,
    config: SolverConfig,
    params,
    sp: SolverParams,
    dtype,
    lean_gains: bool = False,
) -> SolverSteps:
    """The :class:`SolverSteps` of ``config``'s variant for ``problem`` with
    the cost parameters ``params``, solver numbers ``sp`` and float ``dtype``
    (the seam for code that drives the loop itself: benchmarks that time an
    iteration, tests of a single trip).

    ``lean_gains`` (the batch solver's choice): the result's gains and value
    Hessians come from one backward pass in ``finish`` instead of being
    carried by every iteration (:class:`_Plan`).
    """
    config = config.for_problem(problem)
    if config.variant in SHOOTING_VARIANTS:
        return SolverSteps(*fddp.machinery(problem, config, params, sp, dtype,
                                           lean_gains))  # fmt: skip
    plan = _plan(problem, config, dtype, lean_gains)
    return SolverSteps(
        init=lambda x0, U0, X0=None: _init_state(plan, x0, U0, params, sp, X0),
        iterate=lambda s: _iterate(plan, s, params, sp),
        finish=lambda s: _finish(plan, s, params, sp),
    )


def _check_states(config: SolverConfig, X0, shape) -> None:
    """An initial state trajectory only for a shooting variant, of ``shape``."""
    if X0 is None:
        return
    if config.variant not in SHOOTING_VARIANTS:
        raise ValueError(
            f"an initial state trajectory needs variant='fddp' (got {config.variant!r})"
        )
    if tuple(jnp.shape(X0)) != tuple(shape):
        raise ValueError(
            f"initial states must have shape {tuple(shape)} (got {jnp.shape(X0)})"
        )


def solve(
    problem: Problem,
    config: SolverConfig,
    x0,
    U0,
    params,
    sp: SolverParams,
    X0=None,
) -> TrajOptResult:
    """Run the solver from ``x0: [n]`` and initial controls ``U0: [T, m]``
    (``variant="fddp"``: and optionally initial states ``X0: [T+1, n]``,
    whose first row is replaced by ``x0``; None: the roll-out of ``U0``).

    Never raises inside ``jit``: failures are reported in ``status``.
    """
    _check_states(config, X0, (U0.shape[0] + 1, x0.shape[0]))
    init, iterate, finish = solver_steps(problem, config, params, sp, x0.dtype)
    state = jax.lax.while_loop(lambda s: ~s.done, iterate, init(x0, U0, X0))
    return finish(state)


def make_solver(problem: Problem, config: SolverConfig) -> Callable:
    """Validate settings, then return ``jit(solve)`` as
    ``f(x0, U0, params, sp, X0=None)`` (``X0``: initial states of ``fddp``).

    Raises:
        ValueError: invalid provider / variant / box mode for this problem.
    """
    config = config.for_problem(problem)
    check_provider(problem, config.derivatives, config.expansion)
    if config.box != "none" and not problem.bounded:
        raise ValueError(f"box={config.box!r} needs a problem with control bounds")

    @jax.jit
    def run(x0, U0, params, sp, X0=None):
        return solve(problem, config, x0, U0, params, sp, X0)

    return run


def make_batch_solver(problem: Problem, config: SolverConfig, chunk: int | None = None):
    """Solve a batch of start states, each problem only as long as it needs.

    ``vmap`` of a ``while_loop`` runs every problem until the slowest one is
    done. Here the vmapped loop advances all unfinished problems until so many
    have finished that the rest fit the next smaller batch size (or for at
    most ``chunk`` trips of the loop, when given); then the unfinished ones are
    gathered into that batch. The sizes are powers of 2 (and ``N`` itself),
    padded with copies: one compilation per size; a batch's cost per
    iteration grows about linearly with its size plus a fixed part (measured
    on the unicycle benchmark: powers of 2 16 % faster than powers of 4;
    regrouping exactly when the batch can halve 23 % faster for ``ilqr`` and
    15 % for ``ddp`` than every 8 iterations; sizes also at 3 times powers of
    2 no faster). The results equal ``vmap(solve)``'s up to rounding (XLA's
    code differs with the batch size), so an iteration count can differ by one
    where a certificate number sits at its tolerance.

    For pure-JAX dynamics with ``autodiff`` derivatives and the sequential
    line search, a trip of the loop is one backward pass and one line-search
    trial: a rejected trial's search goes on at the next trip with the next
    step size (the iteration ends at an accepted or the last trial;
    ``iterations`` and ``cost_history`` count iterations, as for one solve),
    so that no problem waits for another's search.

    Returns:
        ``f(X0: [N, n], U0: [T, m], params, sp, XS=None) -> TrajOptResult``
        (leading axis ``N``; ``XS: [N, T+1, n]`` initial states of ``fddp``),
        a Python function around jitted pieces.
    """
    make_solver(problem, config)  # validates
    if chunk is not None:
        _check_int("chunk", chunk, 1)
    cap = config.max_iterations + 1 if chunk is None else chunk

    def pieces(params, sp, dtype):
        return solver_steps(problem, config, params, sp, dtype, lean_gains=True)

    @jax.jit
    def init(X0, U0, params, sp, XS):
        def one(x0, xs):
            return pieces(params, sp, X0.dtype)[0](x0, U0, xs)

        return jax.vmap(one, in_axes=(0, None if XS is None else 0))(X0, XS)

    @jax.jit
    def advance(states, idx, n_real, params, sp):
        sub = jax.tree.map(lambda a: a[idx], states)
        _, body, _ = pieces(params, sp, states.X.dtype)
        size = idx.shape[0]  # regroup once the unfinished fit the next size down
        smaller = (1 << (size - 1).bit_length()) // 2  # 100 -> 64, 64 -> 32, 1 -> 0
        real = jnp.arange(idx.shape[0]) < n_real  # the rest are padding copies

        def again(c):
            left = jnp.sum(real & ~c[0].done)
            return (left > smaller) & (c[1] < cap)

        def step(c):
            return jax.vmap(body)(c[0]), c[1] + 1  # (finished ones unchanged)

        if size == 1:  # the last problem alone: the unbatched loop (no selects)
            one = jax.tree.map(lambda a: a[0], sub)
            one, _ = jax.lax.while_loop(
                lambda c: ~c[0].done & (c[1] < cap),
                lambda c: (body(c[0]), c[1] + 1),
                (one, 0),
            )
            sub = jax.tree.map(lambda a: a[None], one)
        else:
            sub, _ = jax.lax.while_loop(again, step, (sub, 0))
        return jax.tree.map(lambda a, b: a.at[idx].set(b), states, sub)

    @jax.jit
    def finish(states, params, sp):
        return jax.vmap(pieces(params, sp, states.X.dtype)[2])(states)

    def run(X0, U0, params, sp, XS=None) -> TrajOptResult:
        if XS is not None:
            _check_states(config, XS[0], (U0.shape[0] + 1, X0.shape[1]))
            if XS.shape[0] != X0.shape[0]:
                raise ValueError(f"initial states for {X0.shape[0]} problems, "
                                 f"got {XS.shape[0]}")  # fmt: skip
        states = init(X0, U0, params, sp, XS)
        n = X0.shape[0]
        while True:
            active = np.flatnonzero(~np.asarray(states.done))
            if active.size == 0:
                return finish(states, params, sp)
            size = min(n, 1 << int(active.size - 1).bit_length())
            idx = jnp.asarray(np.resize(active, size))
            states = advance(states, idx, active.size, params, sp)

    return run
