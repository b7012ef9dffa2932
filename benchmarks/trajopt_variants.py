"""Time per iteration and iterations to converge: ilqr, ilqg, ddp, sddp.

    PYTHONPATH=. python benchmarks/trajopt_variants.py [--tasks pendulum cartpole]

MJX pendulum and cart-pole swing-up, horizon 200, box-QP controls, float32.
Dynamics derivatives by ``mjx_autodiff`` for every variant, plus ``native_fd``
for the first-order ones; every time is also printed as a ratio to iLQR with
native FD measured in this process.
"""

from __future__ import annotations

import argparse

import jax.numpy as jnp  # noqa: E402
from pijax.envs.trajopt_tasks import cartpole, pendulum  # noqa: E402
from pijax.runner.trajopt import timed  # noqa: E402

import pijax  # noqa: F401  (XLA flags before any JAX computation)
from pijax.trajopt import (  # noqa: E402
    STATUS_NAMES,
    SolverConfig,
    make_solver,
    solver_params,  # noqa: E402
)

RUNS = [
    ("ilqr", "native_fd"),
    ("ilqg", "native_fd"),
    ("ilqr", "mjx_autodiff"),
    ("ilqg", "mjx_autodiff"),
    ("ddp", "mjx_autodiff"),
    ("sddp", "mjx_autodiff"),
]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", nargs="+", default=["pendulum", "cartpole"])
    ap.add_argument("--horizon", type=int, default=200)
    args = ap.parse_args(argv)
    make = {"pendulum": pendulum, "cartpole": cartpole}
    sp = solver_params()  # the library defaults (certified stopping rule)
    for name in args.tasks:
        task = make[name](horizon=args.horizon)
        x0, U0 = jnp.asarray(task.x0), task.initial_controls()
        ref = None
        for variant, deriv in RUNS:
            config = SolverConfig(variant, deriv, box="boxqp", max_iterations=300)
            solver = make_solver(task.problem, config)
            res, compile_s, wall = timed(solver, x0, U0, task.params, sp)
            it = int(res.iterations)
            per_it = wall / max(it, 1)
            ref = per_it if ref is None else ref
            print(
                f"{name:9s} T={args.horizon} {variant:5s} {deriv:13s} "
                f"iterations {it:4d} ({STATUS_NAMES[int(res.status)]:14s}) "
                f"{1e3 * per_it:8.2f} ms/iteration "
                f"(x{per_it / ref:5.2f} vs ilqr/native_fd) "
                f"solve {wall:6.2f} s, compile+first {compile_s:6.1f} s, "
                f"cost {float(res.cost):.5f}, terminal error "
                f"{task.terminal_error(res.X):.4f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
