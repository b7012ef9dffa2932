"""Receding-horizon control (MPC) with warm start: one loop for every planner.

:func:`closed_loop` is the loop: at each control step the planner re-plans from
the measured state, its first control is applied to the plant, and the plan is
shifted by one step (last control repeated, :func:`shift`) as the next warm
start. :func:`make_mpc` runs it with the DDP family's :func:`solve`;
:func:`pijax.mppi.make_mppi` and :func:`pijax.pi_control.make_pi_control` run
it with their sampling planners.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp

from pijax.trajopt.problem import Problem, rollout, step
from pijax.trajopt.solver import (
    SHOOTING_VARIANTS,
    SolverConfig,
    SolverParams,
    make_solver,
    solve,
)


class MPCResult(NamedTuple):
    """Attributes:
    X: closed-loop states ``[N+1, n]``.
    U: applied controls ``[N, m]``.
    iterations: solver iterations per control step ``[N]``.
    status: solver status per control step ``[N]``.
    """

    X: jax.Array
    U: jax.Array
    iterations: jax.Array
    status: jax.Array


def shift(U):
    """Warm start: ``U: [T, m]`` (or states ``[T+1, n]``) advanced one step,
    the last row repeated."""
    return jnp.concatenate([U[1:], U[-1:]], axis=0)


def closed_loop(replan: Callable, plant: Callable, x0, carry0, n_steps: int):
    """The receding-horizon loop (``lax.scan`` over control steps).

    Args:
        replan: ``(carry, x, t) -> (carry_next, u, aux)``: plan from state ``x``
            at step ``t``, return the control to apply and the warm-started
            carry for the next step (e.g. the shifted plan).
        plant: ``(x, u, t) -> x_next``.
        x0: ``[n]`` start state.
        carry0: the planner's initial carry.
        n_steps: closed-loop steps ``N``.

    Returns:
        ``X: [N+1, n]`` states, ``U: [N, m]`` applied controls, ``aux``
        stacked over steps.
    """

    def body(c, t):
        x, carry = c
        carry, u, aux = replan(carry, x, t)
        x_next = plant(x, u, t)
        return (x_next, carry), (x_next, u, aux)

    _, (X, U, aux) = jax.lax.scan(body, (x0, carry0), jnp.arange(n_steps))
    return jnp.concatenate([x0[None], X]), U, aux


def make_mpc(
    problem: Problem, config: SolverConfig, n_steps: int, plant: Callable | None = None
) -> Callable:
    """Return jitted ``mpc(x0, U0, params, sp) -> MPCResult`` over ``n_steps``.

    ``variant="fddp"`` is warm-started with the shifted plan's states as well
    (its multiple-shooting guess; the measured state replaces the first), the
    first plan from the roll-out of ``U0``; every other variant with the
    shifted controls.

    Args:
        problem: the horizon-``T`` problem re-solved at every step.
        config: solver settings (a small ``max_iterations`` suits warm starts).
        n_steps: closed-loop steps ``N``.
        plant: ``plant(x, u, t, params) -> x_next``; the model's step if None.
    """
    make_solver(problem, config)  # validates settings before any work

    def plant_step(x, u, t, params):
        if plant is None:
            return step(problem, x, u, t, params)
        return plant(x, u, t, params)

    shooting = config.variant in SHOOTING_VARIANTS

    @jax.jit
    def mpc(x0, U0, params, sp: SolverParams) -> MPCResult:
        def replan(c, x, t):
            U, X = c if shooting else (c, None)
            res = solve(problem, config, x, U, params, sp, X)
            c = (shift(res.U), shift(res.X)) if shooting else shift(res.U)
            return c, res.U[0], (res.iterations, res.status)

        c0 = (U0, rollout(problem, x0, U0, params)) if shooting else U0
        X, U, (it, st) = closed_loop(
            replan, lambda x, u, t: plant_step(x, u, t, params), x0, c0, n_steps
        )
        return MPCResult(X, U, it, st)

    return mpc
