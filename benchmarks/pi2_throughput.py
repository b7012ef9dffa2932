"""PI2 updates per second on the 10-DOF via-point task: pijax (jit + vmap over
runs) against a plain NumPy implementation of the same loop, in one process.

1. Equality: for the same exploration noise, one pijax update and one NumPy
   update (``benchmarks/numpy_pi2.py``) agree to 1e-6 (float64), on both of
   pijax's paths: the reference path (``[K, N, D, B]`` tensors) and the
   structured-noise fast path (held draws ``[K, D, B]``, forcing-driven
   rollouts; :mod:`pijax.pi2`).
2. Throughput: ``runs`` independent runs of ``K`` rollouts each; pijax runs all
   runs in one vmapped, jit-compiled ``lax.scan`` over updates (the engine's
   chunk runner); NumPy loops over runs and updates (vectorised over rollouts
   and DOF, looping over time). Each is timed ``--repeats`` times and the best
   is kept (on a shared machine the best is the least disturbed).

The last line is the fast path's speed ratio over NumPy.

Usage: ``python benchmarks/pi2_throughput.py [--dof 10] [--runs 10] [--updates 200]``
"""

from __future__ import annotations

import argparse
import time

import jax  # noqa: E402

import pijax  # noqa: F401  (XLA flags)

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import numpy_pi2  # noqa: E402
from pijax.envs import kinematic  # noqa: E402

from pijax import engine, pi2  # noqa: E402
from pijax import learner as learner_lib  # noqa: E402
from pijax.exploration import make_held_sampler, noise_pattern  # noqa: E402


def same_noise_updates(task, theta, z, pattern):
    """``theta + dtheta`` from the reference and the fast path, for ``eps = z p``."""
    eps = z[:, None] * pattern[None]
    R, act = task.control_weight, task.activation
    batch = learner_lib.make_batch(task, learner_lib.Samples(theta + eps, eps))
    ref_path = theta + pi2.pi2_delta(batch, theta, R, act, 10.0)
    held = learner_lib.HeldNoise(jnp.broadcast_to(theta, z.shape), z)
    fast_batch = learner_lib.make_batch(
        task, learner_lib.Samples(None, None, held, pattern)
    )
    basis = task.constant_basis
    fast = theta + pi2.pi2_delta_held(fast_batch, theta, R, act, 10.0, basis)
    return np.asarray(ref_path), np.asarray(fast), np.asarray(eps)


def best_time(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dof", type=int, default=10)
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--rollouts", type=int, default=15)
    ap.add_argument("--updates", type=int, default=200)
    ap.add_argument("--numpy-updates", type=int, default=20)
    ap.add_argument("--noise", type=float, default=0.1)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    # numpy_pi2 reimplements the pijax2026 scaling
    task = kinematic.viapoint_ndof(kinematic.PIJAX2026, dof=args.dof)
    params = pi2.pi2_params(args.noise)

    # 1. same noise -> same update, on both paths
    theta = task.initial_theta(jax.random.PRNGKey(0))
    pattern = jnp.asarray(noise_pattern("active_basis", task.activation))
    draw = make_held_sampler("active_basis", task.activation)
    z = draw(jax.random.PRNGKey(1), args.noise, args.rollouts)
    ref_path, fast, eps = same_noise_updates(task, theta, z, pattern)
    ref = numpy_pi2.viapoint_ndof_update(task, np.asarray(theta), eps)
    err_ref = float(np.max(np.abs(ref_path - ref)))
    err_fast = float(np.max(np.abs(fast - ref)))
    print(
        f"same-noise update: max |pijax - numpy| = {err_ref:.2e} (reference path), "
        f"{err_fast:.2e} (fast path); max |dtheta| = "
        f"{float(np.abs(ref - np.asarray(theta)).max()):.3g}"
    )
    assert max(err_ref, err_fast) < 1e-6, "pijax and the NumPy reference disagree"

    # 2. throughput: both pijax paths through the engine's chunk runner
    rates = {}
    for label, structured in (("reference path", False), ("fast path", True)):
        config = pi2.PI2Config(n_rollouts=args.rollouts, structured=structured)
        learner = pi2.make_pi2(config, task)
        _, state, _ = engine.init_runs(learner, task, params, seed=2, runs=args.runs)
        run = engine.make_chunk_runner(learner, task)(args.updates)
        t = time.perf_counter()
        jax.block_until_ready(run(state, params))
        compile_s = time.perf_counter() - t
        out = {}

        def once(run=run, state=state, out=out):
            out["info"] = jax.block_until_ready(run(state, params)[1])

        jax_s = best_time(once, args.repeats)
        assert np.all(np.isfinite(np.asarray(out["info"].eval_cost)))
        rates[label] = args.runs * args.updates / jax_s
        print(
            f"pijax {label:14s}: {rates[label]:10.1f} updates/s  ({args.runs}x"
            f"{args.updates} updates in {jax_s:.3f} s; compile {compile_s:.1f} s)"
        )

    rng = np.random.default_rng(0)
    act = np.asarray(task.activation)
    mask = (act == act.max(axis=-1, keepdims=True)).astype(float)
    keys = jax.random.split(jax.random.PRNGKey(2), args.runs)
    th_np = np.asarray(jax.vmap(task.initial_theta)(keys))

    def numpy_loop():
        for r in range(args.runs):
            th = th_np[r]
            for _ in range(args.numpy_updates):
                zz = rng.standard_normal((args.rollouts, 1) + th.shape) * args.noise
                th = numpy_pi2.viapoint_ndof_update(task, th, zz * mask[None])

    np_s = best_time(numpy_loop, args.repeats)
    np_rate = args.runs * args.numpy_updates / np_s
    print(
        f"numpy               : {np_rate:10.1f} updates/s  "
        f"({args.runs}x{args.numpy_updates} updates in {np_s:.3f} s)"
    )
    print(
        f"task viapoint_ndof dof={args.dof}, K={args.rollouts}, runs={args.runs}, "
        f"N={task.spec.n_steps} steps, float64; best of {args.repeats}"
    )
    print(f"reference path / numpy = {rates['reference path'] / np_rate:.1f}x")
    print(f"speed ratio pijax / numpy = {rates['fast path'] / np_rate:.1f}x")


if __name__ == "__main__":
    main()
