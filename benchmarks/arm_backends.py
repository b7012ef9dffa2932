"""MJX vs native ``mujoco.rollout`` on the arm tasks, measured in one run.

For each task, at its PI2 batch size (new + reused rollouts, from
``configs/algo/pi2.yaml``), prints the rollout steps per second of one batched
rollout call and the wall time of one whole PI2 update (rollouts, PI2 and the
noiseless test rollout), for both backends, and their ratio mjx / native.

Usage::

    python benchmarks/arm_backends.py [--tasks arm3_waypoints door] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import jax  # noqa: E402
import numpy as np  # noqa: E402
from pijax.experiments.arms import TASK_NAMES, compose  # noqa: E402

import pijax  # noqa: F401  (XLA flags before any JAX computation)
from pijax.learner import update  # noqa: E402
from pijax.task import batch_rollouts  # noqa: E402


def _best(fn, repeats: int) -> float:
    jax.block_until_ready(fn())  # compile / warm up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - t0)
    return min(times)


def measure(name: str, physics: str, repeats: int) -> dict:
    from pijax.runner.registry import get_algorithm

    from pijax import envs

    cfg = compose(name, [f"task.physics={physics}"])
    task = envs.make_task(name, **cfg["task"])
    learner, params = get_algorithm("pi2").build(cfg["algo"], task)
    batch = int(cfg["algo"]["rollouts"]) + int(cfg["algo"]["reuse"])
    key = jax.random.PRNGKey(0)
    theta = task.initial_theta(key)
    state = learner.init(key, theta, params)
    _, samples = learner.ask(state, params)
    # return q and phi: an unused pure_callback / MJX scan would be dead code
    rollouts = jax.jit(lambda th: batch_rollouts(task, th)[:2])
    t_roll = _best(lambda: rollouts(samples.theta_t), repeats)
    step = jax.jit(lambda s: update(learner, task, s, params)[1].eval_cost)
    t_update = _best(lambda: step(state), repeats)
    return {
        "batch": batch,
        "steps_per_s": batch * task.spec.n_steps / t_roll,
        "update_s": t_update,
    }


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", nargs="+", default=list(TASK_NAMES), choices=TASK_NAMES)
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args(argv)
    print(f"devices: {jax.devices()}; float: {np.dtype(jax.numpy.zeros(()).dtype)}")
    header = (
        f"{'task':16s} {'batch':>5s} {'backend':8s} {'steps/s':>10s} {'s/update':>9s}"
    )
    print(header)
    for name in a.tasks:
        res = {b: measure(name, b, a.repeats) for b in ("native", "mjx")}
        for b, r in res.items():
            print(
                f"{name:16s} {r['batch']:5d} {b:8s} "
                f"{r['steps_per_s']:10.0f} {r['update_s']:9.3f}"
            )
        ratio = res["mjx"]["steps_per_s"] / res["native"]["steps_per_s"]
        upd = res["native"]["update_s"] / res["mjx"]["update_s"]
        print(
            f"{name:16s} ratio mjx/native: steps/s {ratio:.3f}, update speed {upd:.3f}"
        )


if __name__ == "__main__":
    main()
