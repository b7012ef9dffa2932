"""Family runner for episodic learners (PI2 and the policy-gradient baselines).

All ``runs`` execute inside one jit-compiled call, vmapped over runs; updates
advance in chunks of ``checkpoint_every`` (a ``lax.scan``), after each of
which the state is checkpointed atomically so that ``resume=true`` continues a
killed run to the same final numbers.
"""

from __future__ import annotations

import logging
import pathlib
import sys
import time
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from experiments import io, plots
from pijax.learner import make_run
from pijax.task import noiseless_cost

log = logging.getLogger(__name__)

CHECKPOINT = "checkpoint.npz"


class Interrupted(RuntimeError):
    """Raised when ``debug.stop_after`` stops a run on purpose (tests of resume)."""


def validate(cfg: dict) -> None:
    """Refuse impossible runner settings before any work."""
    for key in ("runs", "updates", "checkpoint_every"):
        if int(cfg[key]) < 1:
            raise ValueError(f"{key} must be >= 1, got {cfg[key]}")


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover
        return None
    return tqdm(total=total, desc="updates", unit="upd", file=sys.stderr, leave=False)


def run(cfg: dict, out_dir: pathlib.Path, task, learner, params) -> dict[str, Any]:
    """Run ``cfg["runs"]`` independent learning runs and write the results.

    Args:
        cfg: resolved config (plain dict).
        out_dir: output folder (exists).
        task: an :class:`pijax.task.EpisodicTask`.
        learner, params: from the algorithm registry.

    Returns:
        The metrics dict written to ``metrics.json``.
    """
    validate(cfg)
    n_runs, n_updates = int(cfg["runs"]), int(cfg["updates"])
    chunk = min(int(cfg["checkpoint_every"]), n_updates)
    stop_after = (cfg.get("debug") or {}).get("stop_after")
    cfg_hash = io.config_hash(
        {k: v for k, v in cfg.items() if k not in ("resume", "progress", "debug")}
    )
    ckpt_path = out_dir / CHECKPOINT

    master = jax.random.PRNGKey(int(cfg["seed"]))
    k_init, k_learn = jax.random.split(master)
    init_keys = jax.random.split(k_init, n_runs)
    learn_keys = jax.random.split(k_learn, n_runs)
    theta0 = jax.vmap(task.initial_theta)(init_keys)
    state = jax.vmap(learner.init, in_axes=(0, 0, None))(learn_keys, theta0, params)
    evaluate = jax.jit(jax.vmap(lambda th: noiseless_cost(task, th)))
    initial_cost = np.asarray(evaluate(theta0))

    done = 0
    eval_costs = np.zeros((n_runs, 0))
    nan_counts = np.zeros((n_runs, 0), dtype=np.int64)
    wall_before = 0.0
    if cfg.get("resume") and ckpt_path.exists():
        state, extra = io.load_pytree(ckpt_path, state)
        if str(extra["hash"]) != cfg_hash:
            raise ValueError(
                f"{ckpt_path} belongs to a different configuration; "
                "remove it or use another hydra.run.dir"
            )
        done = int(extra["done"])
        eval_costs, nan_counts = extra["eval_costs"], extra["nan_counts"]
        wall_before = float(extra["wall_time_s"])
        log.info("resuming from update %d of %d", done, n_updates)

    compiled: dict[int, Any] = {}

    def runner(length: int):
        if length not in compiled:
            body = make_run(learner, task, length)
            compiled[length] = jax.jit(jax.vmap(body, in_axes=(0, None)))
        return compiled[length]

    bar = _progress(n_updates, bool(cfg.get("progress", True)))
    if bar is not None:
        bar.update(done)
    t0 = time.perf_counter()
    while done < n_updates:
        length = min(chunk, n_updates - done)
        state, info = runner(length)(state, params)
        eval_costs = np.concatenate([eval_costs, np.asarray(info.eval_cost)], axis=1)
        nan_counts = np.concatenate([nan_counts, np.asarray(info.nan_rollouts)], axis=1)
        done += length
        wall = wall_before + time.perf_counter() - t0
        io.save_pytree(
            ckpt_path,
            state,
            hash=np.asarray(cfg_hash),
            done=np.asarray(done),
            eval_costs=eval_costs,
            nan_counts=nan_counts,
            wall_time_s=np.asarray(wall),
        )
        if bar is not None:
            bar.update(length)
            bar.set_postfix(cost=f"{np.nanmean(eval_costs[:, -1]):.4g}")
        if stop_after is not None and done >= int(stop_after) and done < n_updates:
            if bar is not None:
                bar.close()
            raise Interrupted(f"stopped after {done} updates (debug.stop_after)")
    if bar is not None:
        bar.close()
    wall_time = wall_before + time.perf_counter() - t0

    curve = np.concatenate([initial_cost[:, None], eval_costs], axis=1)  # [runs, U + 1]
    rollouts = np.arange(n_updates + 1) * learner.n_new_rollouts
    finite = np.isfinite(curve[:, -1])
    metrics = {
        "task": cfg["task"]["name"],
        "algo": cfg["algo"]["name"],
        "seed": int(cfg["seed"]),
        "runs": n_runs,
        "updates": n_updates,
        "rollouts_per_update": learner.n_new_rollouts,
        "rollouts": rollouts,
        "learning_curve": curve.mean(axis=0),
        "learning_curve_std": curve.std(axis=0),
        "initial_cost_mean": float(initial_cost.mean()),
        "final_cost_mean": float(curve[finite, -1].mean())
        if finite.any()
        else float("nan"),
        "final_cost_std": float(curve[finite, -1].std())
        if finite.any()
        else float("nan"),
        "final_costs": curve[:, -1],
        "nan_rollouts": int(nan_counts.sum()),
        "diverged_runs": int((~finite).sum()),
        "wall_time_s": wall_time,
        "config": cfg,
    }
    final_theta = np.asarray(state.theta)
    io.write_npz(
        out_dir / "result.npz",
        theta0=np.asarray(theta0),
        theta=final_theta,
        curve=curve,
    )
    io.write_json(out_dir / "metrics.json", metrics)

    label = f"{cfg['algo']['name']} ({n_runs} runs)"
    plots.plot_learning_curve(
        out_dir / "learning_curve.png",
        {label: {"rollouts": rollouts, "mean": curve.mean(0), "std": curve.std(0)}},
        title=cfg["task"]["name"],
    )
    described = {
        "initial": task.describe(jnp.asarray(theta0[0])),
        f"after {n_updates} updates": task.describe(jnp.asarray(final_theta[0])),
    }
    plots.plot_trajectory(
        out_dir / "trajectory.png", task.plot_kind, described, cfg["task"]["name"]
    )
    return metrics
