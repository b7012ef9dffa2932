"""Runs of one algorithm on one task, through :func:`pijax.engine.run_batched`."""

from __future__ import annotations

import dataclasses

import numpy as np
from pijax.experiments.kit import configs
from pijax.runner.registry import get_algorithm

from pijax import envs
from pijax.engine import run_batched


@dataclasses.dataclass
class Runs:
    """Runs of one algorithm on one task.

    Attributes:
        curve: ``[R, U + 1]`` noiseless cost, column 0 the initial cost.
        rollouts: ``[U + 1]`` new roll-outs drawn so far.
        theta0, theta: ``[R, D, B]`` initial and final parameters.
        nan_rollouts: total non-finite roll-outs.
        wall_s: wall time (compilation included).
        algo_cfg: the resolved algorithm settings.
    """

    curve: np.ndarray
    rollouts: np.ndarray
    theta0: np.ndarray
    theta: np.ndarray
    nan_rollouts: int
    wall_s: float
    algo_cfg: dict

    @property
    def final(self) -> np.ndarray:
        return self.curve[:, -1]


def run(task_name, algo, runs, updates, seed, overrides=(), quiet=False):
    """``(task, Runs)`` of ``algo`` on ``task_name`` with the config defaults.

    ``overrides`` are Hydra overrides (``"task.dof=2"``, ``"algo.rollouts=2"``).
    """
    # updates: the run length PI2's linear annealing spans (algo.updates)
    task_cfg, algo_cfg = configs.load(
        task_name, algo, [*overrides, f"updates={int(updates)}"]
    )
    task = envs.make_task(task_name, **task_cfg)
    learner, params = get_algorithm(algo).build(algo_cfg, task)
    res = run_batched(learner, task, params, seed=seed, runs=runs, updates=updates)
    out = Runs(
        curve=res.curve,
        rollouts=res.rollouts,
        theta0=res.theta0,
        theta=res.theta,
        nan_rollouts=int(res.final.nan_rollouts.sum()),
        wall_s=res.final.wall_time_s,
        algo_cfg=algo_cfg,
    )
    if not quiet:
        print(
            f"  {task_name} {' '.join(overrides)} {algo:9s}: final "
            f"{out.final.mean():.4g} +- {out.final.std():.3g} ({out.wall_s:.0f} s)",
            flush=True,
        )
    return task, out
