"""pijax DDP / iLQR against crocoddyl on crocoddyl's unicycle (horizon 100).

    PYTHONPATH=. python benchmarks/trajopt_crocoddyl.py [--problems 100]

Both solvers must reach the same final cost (1e-6); prints the time per solve
for one problem and for a batch of problems with different start states
(pijax: one vmapped call; crocoddyl: one solve per problem), and the ratios,
all measured in this process. Needs ``pip install crocoddyl`` (benchmark only).
"""

from __future__ import annotations

import argparse
import sys
import time

import jax

import pijax  # noqa: F401  (XLA flags before any JAX computation)

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

from envs.trajopt_tasks import unicycle  # noqa: E402
from pijax.trajopt import SolverConfig, make_solver, solver_params  # noqa: E402

T = 100


def _croc_solver(croc, x0):
    """crocoddyl's DDP on its unicycle; building it is not timed."""
    model = croc.ActionModelUnicycle()
    problem = croc.ShootingProblem(np.asarray(x0, float), [model] * T, model)
    return croc.SolverDDP(problem)


def _croc_solve(solver, maxiter=200):
    solver.solve([], [], maxiter)  # from the default (zero-control) guess each time
    return solver


def _best_time(fn, reps):
    best = np.inf
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--problems", type=int, default=100)
    ap.add_argument("--variant", default="ddp")
    ap.add_argument("--reps", type=int, default=10)
    args = ap.parse_args(argv)
    try:
        import crocoddyl as croc
    except ImportError:
        print("crocoddyl is not installed (pip install crocoddyl); skipping benchmark")
        return 0

    task = unicycle(horizon=T)
    config = SolverConfig(variant=args.variant, max_iterations=200)
    solver = make_solver(task.problem, config)
    sp = solver_params(tol_fun=1e-10, tol_grad=1e-7)
    U0 = jnp.zeros((T, 2))
    batch = jax.jit(jax.vmap(solver, in_axes=(0, None, None, None)))

    rng = np.random.default_rng(0)
    X0 = np.concatenate([task.x0[None], rng.uniform(-1, 1, (args.problems - 1, 3))])

    # --- one problem
    x0 = jnp.asarray(X0[0])
    res = jax.block_until_ready(solver(x0, U0, task.params, sp))
    croc_solvers = [_croc_solver(croc, x) for x in X0]
    ref = _croc_solve(croc_solvers[0])
    diff = abs(float(res.cost) - ref.cost)
    print(
        f"unicycle T={T}, x0={X0[0]}: pijax {args.variant} cost {float(res.cost):.10f} "
        f"({int(res.iterations)} it), crocoddyl cost {ref.cost:.10f} ({ref.iter} it), "
        f"|diff| = {diff:.2e}"
    )
    t_pj = _best_time(
        lambda: jax.block_until_ready(solver(x0, U0, task.params, sp)), args.reps
    )
    t_cr = _best_time(lambda: _croc_solve(croc_solvers[0]), args.reps)
    print(
        f"one problem : pijax {1e3 * t_pj:8.3f} ms  crocoddyl {1e3 * t_cr:8.3f} ms  "
        f"ratio pijax/crocoddyl = {t_pj / t_cr:.2f}"
    )

    # --- a batch of problems
    Xb = jnp.asarray(X0)
    out = jax.block_until_ready(batch(Xb, U0, task.params, sp))
    croc_costs = np.array([_croc_solve(c).cost for c in croc_solvers])
    diffs = np.abs(np.asarray(out.cost) - croc_costs)
    t_pjb = _best_time(
        lambda: jax.block_until_ready(batch(Xb, U0, task.params, sp)), args.reps
    )
    t_crb = _best_time(lambda: [_croc_solve(c) for c in croc_solvers], args.reps)
    print(
        f"{args.problems} problems: pijax (vmap) {1e3 * t_pjb:8.2f} ms  "
        f"crocoddyl (loop) {1e3 * t_crb:8.2f} ms  "
        f"ratio pijax/crocoddyl = {t_pjb / t_crb:.2f}; "
        f"pijax iterations max {int(np.max(out.iterations))}"
    )
    agree = diffs < 1e-6
    print(f"final costs agree to 1e-6 on {int(agree.sum())}/{len(agree)} start states")
    for i in np.flatnonzero(~agree):  # non-convex: different local minima
        print(
            f"  start {X0[i]}: pijax {float(out.cost[i]):.6f} "
            f"crocoddyl {croc_costs[i]:.6f} (different local minimum)"
        )
    return 0 if diff < 1e-6 else 1


if __name__ == "__main__":
    sys.exit(main())
