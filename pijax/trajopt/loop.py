"""What every variant's loop shares: the statuses, the result, the ``mu``
schedule, the stopping rule after a failed line search, and the certificate's
projected gradient.

The single-shooting solver (:mod:`pijax.trajopt.solver`: ``ilqr``, ``ilqg``,
``ddp``, ``sddp``) and FDDP (:mod:`pijax.trajopt.fddp`, multiple shooting) both
import this module, so that neither imports the other back; the solver
dispatches ``variant="fddp"`` to :mod:`pijax.trajopt.fddp`. ``sp`` below is a
:class:`pijax.trajopt.SolverParams` (``mu_min``, ``mu_max``, ``mu_factor``).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

CONVERGED, MAX_ITERATIONS, DIVERGED, STALLED, INFEASIBLE_BOX = 0, 1, 2, 3, 4
STATUS_NAMES = {
    CONVERGED: "converged",
    MAX_ITERATIONS: "max_iterations",
    DIVERGED: "diverged",
    STALLED: "stalled",
    INFEASIBLE_BOX: "infeasible_box",
}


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


def projected_gradient(Qu, U, lower, upper):
    """``Q_u`` with the components that push a saturated control outwards
    zeroed: ``[T, m]`` (the KKT residual of the box)."""
    tol = 10 * jnp.finfo(U.dtype).eps * (1.0 + jnp.abs(U))
    at_lo = (U <= lower + tol) & (Qu > 0)
    at_hi = (U >= upper - tol) & (Qu < 0)
    return jnp.where(at_lo | at_hi, 0.0, Qu)


def mu_up(mu, delta, sp):
    """Raise the regulariser (Tassa, Erez & Todorov 2012): ``delta <-
    max(delta_0, delta delta_0)``, ``mu <- max(mu_min, mu delta)``;
    returns ``(mu, delta)``."""
    delta = jnp.maximum(sp.mu_factor, delta * sp.mu_factor)
    return jnp.maximum(sp.mu_min, mu * delta), delta


def mu_down(mu, delta, sp):
    """Lower the regulariser after an accepted step: ``delta <- min(1 /
    delta_0, delta / delta_0)``, ``mu <- mu delta`` (0 at or below
    ``mu_min``); returns ``(mu, delta)``."""
    delta = jnp.minimum(1.0 / sp.mu_factor, delta / sp.mu_factor)
    mu = mu * delta
    return jnp.where(mu > sp.mu_min, mu, 0.0), delta


def stop_rule(failed, unresolvable, mu_pass, mu, delta, rechecked, sp):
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


def kept(s, **new) -> dict:
    """The scalars ``new`` of the next state where ``s`` is not finished,
    ``s``'s own where it is (a finished state comes out unchanged)."""
    return {name: jnp.where(s.done, getattr(s, name), v) for name, v in new.items()}


def result_of(s, k, K, Vxx) -> TrajOptResult:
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
