"""Receding-horizon control (MPC) with warm start on top of :func:`solve`.

At each control step the solver runs from the measured state with the previous
solution shifted by one step (last control repeated) as its initial guess, and
the first control of the local policy is applied to the plant.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp

from pijax.trajopt.problem import Problem, step
from pijax.trajopt.solver import SolverConfig, SolverParams, make_solver, solve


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


def make_mpc(
    problem: Problem, config: SolverConfig, n_steps: int, plant: Callable | None = None
) -> Callable:
    """Return jitted ``mpc(x0, U0, params, sp) -> MPCResult`` over ``n_steps``.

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

    @jax.jit
    def mpc(x0, U0, params, sp: SolverParams) -> MPCResult:
        def body(carry, t):
            x, U = carry
            res = solve(problem, config, x, U, params, sp)
            u = res.U[0]
            x_next = plant_step(x, u, t, params)
            U_next = jnp.concatenate([res.U[1:], res.U[-1:]], axis=0)  # warm start
            return (x_next, U_next), (x_next, u, res.iterations, res.status)

        _, (X, U, it, st) = jax.lax.scan(body, (x0, U0), jnp.arange(n_steps))
        return MPCResult(jnp.concatenate([x0[None], X]), U, it, st)

    return mpc
