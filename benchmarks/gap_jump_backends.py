"""MJX vs native ``mujoco.rollout`` on the gap jump (thesis 6.4.4), one process.

At PI2's batch size for the task (5 new + 5 reused roll-outs, from
``configs/algo/pi2.yaml``), prints for both backends the simulation steps per
second of one batched roll-out call and the wall time of one whole PI2 update
(roll-outs, PI2, the noiseless test roll-out), then, last, the ratio
mjx / native of the update time. Compilation is excluded (one warm-up call).

Usage::

    python benchmarks/gap_jump_backends.py [--repeats 3] [--duration 1.0]
"""

from __future__ import annotations

import argparse
import time

import jax  # noqa: E402
import numpy as np  # noqa: E402
from pijax.experiments.gap_jump import compose  # noqa: E402

import pijax  # noqa: F401, E402  (XLA flags before any JAX computation)
from pijax.learner import update  # noqa: E402
from pijax.task import batch_rollouts  # noqa: E402


def _best(fn, repeats: int) -> tuple[float, float]:
    t0 = time.perf_counter()
    jax.block_until_ready(fn())  # compile / warm up
    first = time.perf_counter() - t0
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - t0)
    return min(times), first


def measure(physics: str, duration: float, repeats: int) -> dict:
    from pijax.runner.registry import get_algorithm

    from pijax import envs

    cfg = compose("pi2", [f"task.physics={physics}", f"task.duration={duration}"])
    task = envs.make_task("gap_jump", **cfg["task"])
    learner, params = get_algorithm("pi2").build(cfg["algo"], task)
    batch = int(cfg["algo"]["rollouts"]) + int(cfg["algo"]["reuse"])
    key = jax.random.PRNGKey(0)
    state = learner.init(key, task.initial_theta(key), params)
    _, samples = learner.ask(state, params)
    rollouts = jax.jit(lambda th: batch_rollouts(task, th)[:2])
    t_roll, c_roll = _best(lambda: rollouts(samples.theta_t), repeats)
    step = jax.jit(lambda s: update(learner, task, s, params)[1].eval_cost)
    t_update, c_update = _best(lambda: step(state), repeats)
    servo_steps = task.spec.n_steps * task.substeps  # physics steps per roll-out
    return {
        "batch": batch,
        "steps_per_s": batch * servo_steps / t_roll,
        "update_s": t_update,
        "first_call_s": c_update,
    }


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--duration", type=float, default=1.0, help="movement (s)")
    a = p.parse_args(argv)
    print(f"devices: {jax.devices()}; float: {np.dtype(jax.numpy.zeros(()).dtype)}")
    cols = f"{'batch':>5s} {'steps/s':>10s} {'s/update':>9s} {'1st s':>7s}"
    print(f"{'backend':8s} {cols}")
    res = {b: measure(b, a.duration, a.repeats) for b in ("native", "mjx")}
    for b, r in res.items():
        print(
            f"{b:8s} {r['batch']:5d} {r['steps_per_s']:10.0f} "
            f"{r['update_s']:9.3f} {r['first_call_s']:7.1f}"
        )
    ratio = res["mjx"]["update_s"] / res["native"]["update_s"]
    print(f"gap_jump ratio mjx/native wall time per PI2 update: {ratio:.3f}")


if __name__ == "__main__":
    main()
