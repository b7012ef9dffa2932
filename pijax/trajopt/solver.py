"""iLQR, iLQG, DDP and stochastic DDP as one jit-compiled solver (thesis Table 8.1),
and FDDP (``variant="fddp"``, multiple shooting from initial states
``solver(x0, U0, params, sp, X0)``: :mod:`pijax.trajopt.fddp`, whose loop
shares this module's statuses, certificate and ``mu`` schedule).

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
that finds no such step raises ``mu``. (For pure-JAX dynamics the batch
solver's sequential search takes one trial per trip of its loop, the next
step size at the next trip: the same steps, :func:`make_batch_solver`.)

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
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from pijax.trajopt.backward import backward_pass, psd_part, runs_batch_last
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
# Overshoot test of the noisy variants' line search (:func:`_machinery`): the
# c_2 of a strong Wolfe curvature condition (0.9, the usual one for Newton-type
# steps).
_CURVATURE = 0.9
BOX_MODES = ("none", "boxqp", "clamp_step")
AUTO = "auto"  # derivatives / box chosen for the problem (SolverConfig.for_problem)
LINE_SEARCHES = ("sequential", "parallel")

CONVERGED, MAX_ITERATIONS, DIVERGED, STALLED, INFEASIBLE_BOX = 0, 1, 2, 3, 4
STATUS_NAMES = {
    CONVERGED: "converged",
    MAX_ITERATIONS: "max_iterations",
    DIVERGED: "diverged",
    STALLED: "stalled",
    INFEASIBLE_BOX: "infeasible_box",
}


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
            swing-ups need several hundred iterations (pendulum iLQR ~760).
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
    mu_init=0.0,
    mu_min=1e-6,
    mu_max=1e10,
    mu_factor=1.6,
    eig_lambda=1e-6,
    alphas=None,
    accept_ratio=0.1,
    tol_fun=None,
    tol_grad=None,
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
        iterations: iterations run (steps tried) ``[]``.
        mu: final regulariser ``[]``.
        status: a key of :data:`STATUS_NAMES` ``[]``.
        Vxx: value Hessians at the solution ``[T+1, n, n]``.
        expected_reduction: the local model's reduction of a full step at the
            solution ``[]`` (the certificate's first number).
        grad: ``max_k |Q_u|`` at the solution, projected onto the box ``[]``.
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
    expected_reduction: jax.Array
    grad: jax.Array


class _State(NamedTuple):
    """The loop state. ``lin``, ``k``, ``K`` and ``S`` are ``None`` where the
    iteration does not need them (:func:`_machinery`'s ``lean`` state)."""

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
    # The batch solver's line search, one trial per trip (:func:`_machinery`'s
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


def _forward(
    problem: Problem, X, U, k, K, alpha, params, lower, upper, clip, unroll=None,
    lanes=False,
):  # fmt: skip
    """Closed-loop rollout ``u = U + alpha k + K (x - X)`` (thesis Table 8.1).

    With ``lanes`` every array carries a trailing batch axis
    (``X: [T+1, n, B]``, ``params`` leaves ``[..., B]``) and the step runs
    vmapped over it.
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
    """One line-search trial: :func:`_forward` and the deterministic cost of
    its trajectory, ``(X, U, J)``. Under ``vmap`` it runs once with the batch
    axis last (:func:`~pijax.trajopt.linalg.batch_last`; measured on the
    batched unicycle: 0.40 against 0.69 ms a trial for 100 problems).
    """

    def cost(X, U, p):
        return trajectory_cost(problem, X, U, p)

    def run(lanes):
        def trial(X, U, k, K, alpha, params, lower, upper):
            Xn, Un = _forward(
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


def _projected_gradient(Qu, U, lower, upper):
    """``Q_u`` with the components that push a saturated control outwards
    zeroed: ``[T, m]`` (the KKT residual of the box)."""
    tol = 10 * jnp.finfo(U.dtype).eps * (1.0 + jnp.abs(U))
    at_lo = (U <= lower + tol) & (Qu > 0)
    at_hi = (U >= upper - tol) & (Qu < 0)
    return jnp.where(at_lo | at_hi, 0.0, Qu)


def _mu_up(mu, delta, sp: SolverParams):
    delta = jnp.maximum(sp.mu_factor, delta * sp.mu_factor)
    return jnp.maximum(sp.mu_min, mu * delta), delta


def _mu_down(mu, delta, sp: SolverParams):
    delta = jnp.minimum(1.0 / sp.mu_factor, delta / sp.mu_factor)
    mu = mu * delta
    return jnp.where(mu > sp.mu_min, mu, 0.0), delta


def _stop_rule(failed, unresolvable, mu_pass, mu, delta, rechecked, sp):
    """The shooting variants' rule after a failed line search:
    ``(recheck, capped, stuck, mu, delta)``. A failed search with an expected
    reduction below the precision of the cost (``unresolvable``), or with mu
    past its cap, cannot be helped by more mu. At a mu above mu_min the model's
    reduction is the regularised one, so the first such search resets mu to 0
    instead (``recheck``): the next pass checks the certificate at minimal
    regularisation, and only a second one without an accepted step between is
    stalled."""
    recheck = unresolvable & (mu_pass > sp.mu_min) & ~rechecked
    capped = failed & (mu > sp.mu_max) & ~recheck
    stuck = (unresolvable & ~recheck) | capped
    mu = jnp.where(recheck, 0.0, mu)
    delta = jnp.where(recheck, 1.0, delta)
    return recheck, capped, stuck, mu, delta


def _result(s, k, K, Vxx) -> TrajOptResult:
    """A solver state's :class:`TrajOptResult` (the state of any variant with
    the fields ``X, U, cost, history, it, mu, status, expected, grad``), with
    the gains ``k, K`` and value Hessians ``Vxx`` its ``finish`` settled on."""
    return TrajOptResult(
        X=s.X,
        U=s.U,
        k=k,
        K=K,
        cost=s.cost,
        cost_history=s.history,
        iterations=s.it,
        mu=s.mu,
        status=s.status,
        Vxx=Vxx,
        expected_reduction=s.expected,
        grad=s.grad,
    )


def _machinery(
    problem: Problem, config: SolverConfig, params, sp, dtype, lean_gains=False
):
    """The solver's three pieces for one problem: ``init(x0, U0) -> _State``,
    one iteration ``body(state) -> _State`` and ``finish(state) ->
    TrajOptResult``.

    The loop carries only what the next iteration reads. With ``autodiff``
    derivatives the expansion is recomputed from ``(X, U)`` at the start of
    each iteration rather than carried (a rejected step repeats a cheap
    linearisation; for pure-JAX dynamics the batched backward pass computes
    it step by step, :class:`~pijax.trajopt.derivatives.Stepwise`), except by
    the noisy variants, whose line search expands the accepted trial anyway.
    With ``lean_gains`` (the batch solver) the gains and value Hessians of
    the result also come from one backward pass at the final trajectory in
    ``finish`` (for a certified solution the numbers the last
    iteration computed: the same inputs) instead of being carried; the
    box-QP's warm start ``k`` and the noise term's ``S`` are carried only where
    they are used. Under ``vmap`` every carried array is copied and selected
    per iteration (measured on the batched unicycle: 20 % of the solve for the
    expansion, 15 % for ``k``, ``K`` and ``S``); for one problem carrying them
    costs less than the extra backward pass.
    """
    config = config.for_problem(problem)
    if config.variant in SHOOTING_VARIANTS:
        from pijax.trajopt import fddp

        return fddp.machinery(problem, config, params, sp, dtype, lean_gains)
    expansion = config.expansion
    eps = jnp.finfo(dtype).eps
    lower, upper = problem.bounds(dtype)
    use_boxqp = config.box == "boxqp" and problem.bounded
    clamp_step = config.box == "clamp_step" and problem.bounded
    clip = problem.bounded and config.box != "none"
    cheap = config.derivatives == "autodiff"  # host / MJX expansions are dear
    noisy = expansion.noise_order > 0 and problem.noise is not None
    # The expansion is recomputed, not carried, where it is cheap; the noisy
    # variants carry it anyway: their line search expands the accepted trial
    # (overshoot test), and that expansion is the next iteration's.
    lean = cheap and not noisy
    carry_K = not (cheap and lean_gains)  # else recomputed in ``finish``
    carry_k = use_boxqp or carry_K  # the box-QP's warm start
    carry_S = noisy or carry_K  # the noise term's value Hessians

    def lin_of(X, U):
        return linearize(
            problem, X, U, params, expansion, config.derivatives, config.mjx_batch_size
        )

    # Safeguard of the second-order variants: where the full expansion has no
    # positive-definite H at this mu (far from the optimum the dynamics'
    # curvature times a large V_x makes the local model unbounded below), the
    # iteration takes the Gauss-Newton model (the second-order terms dropped:
    # iLQR's, or iLQG's for sddp) before mu is raised.
    second_order = expansion.dynamics_order > 1 or expansion.noise_order > 1
    gauss_newton = Expansion(1, min(expansion.noise_order, 1))

    # The lean expansion of pure-JAX dynamics is left to the backward pass
    # (derivatives.Stepwise), whose batched pass computes each step's terms
    # where it reaches them (backward_pass's step_terms). Not through an MJX
    # step (a problem with a native model): inside the loop its Jacobians
    # compile and run far slower (measured for one pendulum solve with the
    # expansion inside the loop: DDP first call 13.9 -> 102 s, iLQR 0.17 ->
    # 0.55 s a solve; a batch through MJX that way is not measured).
    in_pass = lean and problem.native is None
    # The batch solver's sequential line search takes one trial per trip of
    # the solver's loop (see ``body``), where the expansion is in the pass: a
    # rejected trial then costs a backward pass more (on the batched unicycle
    # about 2.5 trials' time, for 2 % of the iterations); through an MJX step
    # the expansion it repeats is dearer, and that case is not measured.
    staged = in_pass and lean_gains and config.line_search == "sequential"
    terms = {gn: step_terms(problem, gauss_newton if gn else expansion)
             for gn in (False, True)}  # fmt: skip

    def backward(lin, U, mu, k_warm, q: SolverParams, gn=False, lanes=False):
        return backward_pass(
            lin,
            U,
            mu,
            q.eig_lambda,
            lower,
            upper,
            k_warm,
            gauss_newton if gn else expansion,
            eig_fix=config.eig_fix,
            use_boxqp=use_boxqp,
            boxqp_iterations=config.boxqp_iterations,
            unroll=config.unroll,
            lanes=lanes,
            step_terms=terms[gn] if isinstance(lin, Stepwise) else None,
        )

    def retries(full, gn, mu, delta, q: SolverParams, batched=False, lanes=False):
        """Backward passes ``full(mu)`` (then ``gn(mu)``, the Gauss-Newton
        model, for second-order variants), raising ``mu`` until every
        ``Q_uu + mu I`` is PD: for one problem (``mu: []``) or a batch
        (``mu: [B]``, passes of the whole batch). The sequence of attempts is
        the same for every problem (full at mu, Gauss-Newton at mu, full at
        the raised mu, ...), so all problems still searching are at the same
        attempt: ``phase`` is one number, and each attempt is one pass of one
        model (the Gauss-Newton one without the second-order terms). With
        ``lanes`` the batch's passes take and give arrays with the batch axis
        last (``backward_pass(..., lanes=True)``)."""

        def todo(mu, phase, bwd):  # the Gauss-Newton model is tried at every mu
            gn_left = (phase == 0) if second_order else jnp.zeros((), bool)
            return ~bwd.ok & ((mu <= q.mu_max) | gn_left)

        def again(c):
            return jnp.any(todo(c[0], c[2], c[3]))

        def retry(c):
            mu, delta, phase, bwd = c
            redo = todo(mu, phase, bwd)
            to_gn = (phase == 0) if second_order else jnp.zeros((), bool)
            mu_u, delta_u = _mu_up(mu, delta, q)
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

    def one(lin, U, mu, delta, k_warm, q):
        if isinstance(lin, Stepwise):  # expanded once for all attempts
            lin = expand_steps(lin, U, terms[False])

        def model(gn):
            return lambda mu: backward(lin, U, mu, k_warm, q, gn)

        return retries(model(False), model(True), mu, delta, q)

    def batch(lin, U, mu, delta, k_warm, q):  # leading batch axis (q too)
        m = U.shape[-1]
        if runs_batch_last(lin, expansion, m, config.eig_fix, use_boxqp):
            # Every attempt runs on the expansion moved batch-last once, not
            # per attempt by the pass's own batch rule inside this loop and
            # its conditional. Measured on 100 unicycle problems, one thread:
            # a DDP pass 0.84 ms on batch-last arrays against 1.63 ms with
            # the layout copies of its second-order terms (fxx, fxu, fuu), and
            # the batched ddp solve 128 -> 91 ms (same iterates, bitwise).
            last = jax.tree.map(lambda a: jnp.moveaxis(a, 0, -1), (lin, U, k_warm))

            def lanes(gn):
                return lambda mu: backward(*last[:2], mu, last[2], q, gn, lanes=True)

            mu, delta, bwd = retries(
                lanes(False), lanes(True), mu, delta, q, batched=True, lanes=True
            )
            return mu, delta, jax.tree.map(lambda a: jnp.moveaxis(a, -1, 0), bwd)

        def model(gn):
            per = jax.vmap(lambda *a: backward(*a, gn))
            return lambda mu: per(lin, U, mu, k_warm, q)

        return retries(model(False), model(True), mu, delta, q, batched=True)

    # Under vmap the loop runs once for the batch (batch_rule), not per problem
    # with both models' selects. (A custom_vmap function closes over no
    # tracer: the solver's numbers are an argument.) The first-order variants
    # use it only in ``finish``: their iterations take one attempt per trip.
    regularised = batch_rule(one, batch) if second_order else one

    def expansion_at(s: _State):  # recomputed (lean) or carried
        if in_pass:
            return stepwise(problem, s.X, params)
        return lin_of(s.X, s.U) if lean else s.lin

    def regularised_pass(s: _State):
        """The regularised backward pass at ``(s.X, s.U)``: ``(mu, delta,
        BackwardResult)``."""
        return regularised(expansion_at(s), s.U, s.mu, s.delta, warm(s), sp)

    def warm(s: _State):  # the box-QP's warm start (unused without the box-QP)
        return s.k if carry_k else jnp.zeros_like(s.U)

    def init(x0, U0, X0=None) -> _State:
        del X0  # single shooting (checked by _check_states)
        U0 = jnp.clip(U0, lower, upper) if clip else U0
        X0 = rollout(problem, x0, U0, params)
        J0 = trajectory_cost(problem, X0, U0, params)
        T, n, m = U0.shape[0], x0.shape[0], U0.shape[1]
        history = jnp.full((config.max_iterations + 1,), jnp.nan, dtype).at[0].set(J0)
        bad0 = ~jnp.isfinite(J0)
        return _State(
            X=X0,
            U=U0,
            lin=None if lean else lin_of(X0, U0),
            k=jnp.zeros_like(U0) if carry_k else None,
            K=jnp.zeros((T, m, n), dtype) if carry_K else None,
            mu=sp.mu_init,
            delta=jnp.ones((), dtype),
            cost=J0,
            history=history,
            it=jnp.zeros((), jnp.int32),
            done=bad0,
            status=jnp.where(bad0, DIVERGED, MAX_ITERATIONS).astype(jnp.int32),
            S=jnp.zeros((T + 1, n, n), dtype) if carry_S else None,
            noise=jnp.zeros((), dtype),  # the noise term of ``cost`` (S = 0)
            expected=jnp.full((), jnp.inf, dtype),
            grad=jnp.full((), jnp.inf, dtype),
            rechecked=jnp.zeros((), bool),
            trial=jnp.zeros((), jnp.int32) if staged else None,
            finite=jnp.zeros((), bool) if staged else None,
        )

    def body(s: _State) -> _State:
        # A finished state (``s.done``) comes out unchanged, so that a batch
        # can run every problem's iteration and keep the finished ones by the
        # selects the iteration has anyway (``live`` gates every update)
        # rather than by selecting the whole state afterwards (measured on the
        # 100 unicycle problems of benchmarks/trajopt_crocoddyl.py, in one
        # process: ilqr 126 -> 122 and 151 -> 145 ms, ddp 86 -> 83 ms).
        live = ~s.done
        if second_order:
            mu, delta, bwd = regularised_pass(s)
            retry = jnp.zeros((), bool)
        else:
            # One attempt per trip of the solver's loop: a failed pass raises
            # mu for the next trip (same X, U; not an iteration). The same
            # sequence of passes as a loop inside the iteration, but no loop
            # or conditional that copies the pass's outputs in the common case
            # (measured: 15-20 % of a batched unicycle solve).
            bwd = backward(expansion_at(s), s.U, s.mu, warm(s), sp)
            mu, delta = s.mu, s.delta
            retry = live & ~bwd.ok & (s.mu <= sp.mu_max)
        new_bwd = live & bwd.ok  # the pass's outputs replace the carried ones
        if carry_S:
            # Re-base the current expected cost on the new S (eq. 8.7, last line).
            S = jnp.where(new_bwd, bwd.Vxx, s.S)
            P = _noise_psd(problem, S, expansion)
            J_cur = s.cost - s.noise + _noise_term(problem, s.X, s.U, P, params)
        else:
            S, P, J_cur = None, None, s.cost

        # The certificate, before any step (module docstring).
        Qu = _projected_gradient(bwd.Qu, s.U, lower, upper) if clip else bwd.Qu
        grad = jnp.max(jnp.abs(Qu))
        gamma = _max_feasible_step(s.U, bwd.k, lower, upper) if clamp_step else 1.0
        expected_full = -(gamma * bwd.dV[0] + gamma**2 * bwd.dV[1])
        certified = (
            bwd.ok
            & (mu <= sp.mu_min)
            & (expected_full <= sp.tol_fun * jnp.abs(J_cur))
            & (grad <= sp.tol_grad)
        )
        can_step = live & bwd.ok & ~certified & (s.it < config.max_iterations)
        if clamp_step:
            boxed = can_step & (gamma <= eps)  # no feasible step left
            can_step = can_step & ~boxed
        else:
            boxed = jnp.zeros((), bool)

        # the expansion the noisy variants' trials compute (always carried)
        lin0 = s.lin if noisy else None

        def select(ok, new, old):  # pytrees: new where ok, else old
            return jax.tree.map(lambda a, b: jnp.where(ok, a, b), new, old)

        alphas = sp.alphas * gamma

        def trial(alpha):
            Xn, Un, J = _trial(
                problem,
                s.X,
                s.U,
                bwd.k,
                bwd.K,
                alpha,
                params,
                lower,
                upper,
                clip,
                config.unroll,
            )
            J = J + _noise_term(problem, Xn, Un, P, params)  # (P of bwd.Vxx)
            return Xn, Un, J

        def decreases(alpha, J):  # a real decrease, a fair share of the model's
            expected = -(alpha * bwd.dV[0] + alpha**2 * bwd.dV[1])
            actual = J_cur - J
            ok = actual >= sp.accept_ratio * expected
            return jnp.isfinite(J) & (actual > 0) & ok

        def line_search(_):
            def overshoots(Xn, Un):
                # The noisy variants' fixed point (module docstring): the field
                # Q_u(U; S(U)) at the trial, from a backward pass there (its own
                # S, eqs 8.6-8.7), opposes the step by more than _CURVATURE times
                # the start's slope along it (the upper side of the strong Wolfe
                # curvature condition). Waived where the pass at the trial fails
                # or the step is truncated by the box (clamp_step, gamma < 1).
                # Returns the trial's expansion too: if the trial is accepted it
                # is the next iteration's (carried).
                lin_n = lin_of(Xn, Un)
                at = backward(lin_n, Un, mu, warm(s), sp)
                Q_at = _projected_gradient(at.Qu, Un, lower, upper) if clip else at.Qu
                dU = Un - s.U
                back = jnp.sum(Q_at * dU) > _CURVATURE * jnp.abs(jnp.sum(Qu * dU))
                return at.ok & back & (gamma >= 1.0), lin_n

            if config.line_search == "parallel":
                Xs, Us, Js = jax.vmap(trial)(alphas)
                goods = jax.vmap(decreases)(alphas, Js)
                lin_ = lin0
                if noisy:  # every step size's test (an expansion and a pass each)
                    over, lins = jax.vmap(overshoots)(Xs, Us)
                    tested = goods & ~over  # (none: the largest decreasing one)
                    goods = jnp.where(jnp.any(tested), tested, goods)
                idx = jnp.argmax(goods)
                if noisy:
                    lin_ = select(
                        goods[idx], jax.tree.map(lambda a: a[idx], lins), lin0
                    )
                finite = jnp.any(jnp.isfinite(Js))
                return goods[idx], Xs[idx], Us[idx], Js[idx], finite, lin_

            # sequential: largest step first, stop at the first accepted one
            def untried(c):
                return ~c[1] & (c[0] < alphas.shape[0])

            def attempt(c):  # the next trial that decreases the objective
                i, _, X_, U_, J_, fin = c
                Xn, Un, J = trial(alphas[i])
                ok = decreases(alphas[i], J)
                X_, U_, J_ = select(ok, (Xn, Un, J), (X_, U_, J_))
                return i + 1, ok, X_, U_, J_, fin | jnp.isfinite(J)

            c0 = (0, jnp.zeros((), bool), s.X, s.U, J_cur, jnp.zeros((), bool))
            if not noisy:
                _, found, X_, U_, J_, fin = jax.lax.while_loop(untried, attempt, c0)
                return found, X_, U_, J_, fin, lin0

            # Noisy variants: the overshoot test (an expansion and a backward
            # pass) runs only on a trial that decreases the objective; if it
            # overshoots, the search goes on with the smaller steps, and if
            # every decreasing trial overshoots, the first (largest) of them is
            # taken, as without the test: the test only ever prefers a smaller
            # step (alone, it rejected every step on the finger tap near the
            # start, a cost of 20 where 0.005 is reached). (Not a lax.cond
            # around the test: a host-callback expansion inside a conditional
            # inside the loops hung XLA:CPU on the finger.)
            def tested(c):
                i, _, best, fin, first, has = c
                start = (i, jnp.zeros((), bool), s.X, s.U, J_cur, fin)
                i, dec, Xc, Uc, Jc, fin = jax.lax.while_loop(untried, attempt, start)
                over, lin_n = overshoots(Xc, Uc)  # (wasted when none decreased)
                ok = dec & ~over
                cand = (Xc, Uc, Jc, lin_n)
                first = select(dec & ~has, cand, first)
                return i, ok, select(ok, cand, best), fin, first, has | dec

            none = (s.X, s.U, J_cur, lin0)
            fin0, no = jnp.zeros((), bool), jnp.zeros((), bool)
            _, found, best, fin, first, has = jax.lax.while_loop(
                untried, tested, (0, no, none, fin0, none, no)
            )
            X_, U_, J_, lin_ = select(found, best, first)
            return found | has, X_, U_, J_, fin, lin_

        def skip(_):
            return jnp.zeros((), bool), s.X, s.U, J_cur, jnp.ones((), bool), lin0

        if staged:
            # One trial per trip: a search whose trial is rejected goes on at
            # the next trip with the next step size, from the same (X, U) and
            # mu, whose backward pass (recomputed there: the same inputs, so
            # the same gains, and for ddp the same regularisation attempts'
            # outcome) costs a pass per rejected trial. A search loop inside
            # the iteration runs, under vmap, every problem's search as long
            # as the batch's longest and copies its carry; rejected trials are
            # rare (on the 100 unicycle problems of the crocoddyl benchmark,
            # 98 in 5216 ilqr iterations, mostly in the first five) but one
            # in the batch is enough. Measured there, in one process: batched
            # ilqr 122 -> 115, 117 -> 116 and 137 -> 130 ms, ddp 82 -> 67 ms,
            # the same iterations and costs (bitwise).
            X_new, U_new, J_new = trial(alphas[s.trial])
            found = decreases(alphas[s.trial], J_new)
            any_finite = s.finite | jnp.isfinite(J_new)
            lin_new = lin0
            searching = can_step & ~found & (s.trial + 1 < alphas.shape[0])
        else:
            found, X_new, U_new, J_new, any_finite, lin_new = jax.lax.cond(
                can_step, line_search, skip, None
            )
            searching = jnp.zeros((), bool)
        stepped = can_step & ~searching  # this trip ends an iteration
        accept = can_step & found
        failed = stepped & ~found

        X = jnp.where(accept, X_new, s.X)
        U = jnp.where(accept, U_new, s.U)
        if lean:
            lin = None
        elif noisy:  # the accepted trial's expansion (lin_new is s.lin otherwise)
            lin = lin_new
        else:
            lin = jax.lax.cond(accept, lin_of, lambda X, U: s.lin, X, U)
        mu_pass = mu
        mu_d, delta_d = _mu_down(mu, delta, sp)
        mu_u, delta_u = _mu_up(mu, delta, sp)
        mu = jnp.where(accept, mu_d, jnp.where(failed | retry, mu_u, mu))
        delta = jnp.where(accept, delta_d, jnp.where(failed | retry, delta_u, delta))
        cost = jnp.where(accept, J_new, J_cur)
        it = s.it + stepped.astype(jnp.int32)
        # (a select, not ``.at[it].set``: under vmap that scatter became a loop
        # over the batch, a trip per problem)
        slot = jnp.arange(s.history.shape[0]) == it
        history = jnp.where(slot & stepped, cost, s.history)

        # a failed search that more mu cannot help: _stop_rule
        unresolvable = failed & (expected_full <= 100 * eps * jnp.abs(J_cur))
        recheck, capped, stuck, mu, delta = _stop_rule(
            failed, unresolvable, mu_pass, mu, delta, s.rechecked, sp
        )
        status = jnp.select(
            [
                certified,
                (~bwd.ok & ~retry) | (capped & ~any_finite),
                boxed | (stuck & clamp_step & (gamma < 1.0)),
                stuck,
            ],
            [CONVERGED, DIVERGED, INFEASIBLE_BOX, STALLED],
            MAX_ITERATIONS,
        ).astype(jnp.int32)
        done = (~can_step & ~retry) | stuck

        def kept(new, old):  # the scalars of a finished state stay as they are
            return jnp.where(live, new, old)

        return _State(
            X=X,
            U=U,
            lin=lin,
            k=jnp.where(new_bwd, bwd.k, s.k) if carry_k else None,
            K=jnp.where(new_bwd, bwd.K, s.K) if carry_K else None,
            mu=kept(mu, s.mu),
            delta=kept(delta, s.delta),
            cost=kept(cost, s.cost),
            history=history,
            it=it,
            done=s.done | done,
            status=kept(status, s.status),
            S=S,
            noise=kept(_noise_term(problem, X, U, P, params), s.noise),
            expected=kept(expected_full, s.expected),
            grad=kept(grad, s.grad),
            rechecked=kept((s.rechecked | recheck) & ~accept, s.rechecked),
            trial=jnp.where(searching, s.trial + 1, 0) if staged else None,
            finite=searching & any_finite if staged else None,
        )

    def finish(s: _State) -> TrajOptResult:
        k, K, Vxx = s.k, s.K, s.S
        if not carry_K:  # the last iteration's backward pass, recomputed
            _, _, bwd = regularised_pass(s)
            k, K = bwd.k, bwd.K
            Vxx = s.S if carry_S else bwd.Vxx
        return _result(s, k, K, Vxx)

    return init, body, finish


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
    init, body, finish = _machinery(problem, config, params, sp, x0.dtype)
    state = jax.lax.while_loop(lambda s: ~s.done, body, init(x0, U0, X0))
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
        return _machinery(problem, config, params, sp, dtype, lean_gains=True)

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
