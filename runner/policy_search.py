"""Family runner for episodic learners (PI2 and the policy-gradient baselines).

All ``runs`` execute inside one jit-compiled call, vmapped over runs; updates
advance in chunks of ``checkpoint_every`` (a ``lax.scan``), after each of
which the state is checkpointed atomically so that ``resume=true`` continues a
killed run to the same final numbers.

A run is judged after it ends (``metrics.json`` ``status``): ``"all_nan"`` when
some run never produced one valid roll-out (nothing was learned from it),
``"diverged"`` when some run's final noiseless cost is NaN / infinite or more
than ``divergence_ratio`` times its initial cost, else ``"ok"``. The runner
turns the first two into their own exit codes (``pijax.runner.run``).
"""

from __future__ import annotations

import json
import logging
import os
import pathlib
import sys
from typing import Any

import jax.numpy as jnp
import numpy as np
from pijax.envs import metrics as task_metrics
from pijax.runner import io, plots

from pijax import engine, memory

log = logging.getLogger(__name__)

CHECKPOINT = "checkpoint.npz"
# Keys that do not change a run's numbers (a checkpoint may be resumed across them).
_NOT_HASHED = (
    "resume",
    "overwrite",
    "progress",
    "debug",
    "memory_limit_gb",
    "divergence_ratio",
)


class Interrupted(RuntimeError):
    """Raised when ``debug.stop_after`` stops a run on purpose (tests of resume)."""


def validate(cfg: dict) -> None:
    """Refuse impossible runner settings before any work."""
    for key in ("runs", "updates", "checkpoint_every"):
        v = cfg[key]
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"{key} must be an integer >= 1, got {v!r}")


def hashed_config(cfg: dict) -> dict:
    """The part of the config a checkpoint must match to be resumed."""
    return {k: v for k, v in cfg.items() if k not in _NOT_HASHED}


def check_resume(cfg: dict, out_dir) -> dict | None:
    """Read and vet the checkpoint a ``resume=true`` run would continue.

    Reads only the checkpoint's metadata, so it runs before anything is built
    or compiled.

    Returns:
        Its extra arrays (``done``, ``eval_costs``, ...), or ``None`` when there
        is nothing to resume (``resume=false`` or no checkpoint).

    Raises:
        ValueError: unreadable / foreign file, or a checkpoint of another
            configuration (the message names the keys that differ).
    """
    path = pathlib.Path(out_dir) / CHECKPOINT
    if not cfg.get("resume") or not path.exists():
        return None
    if not path.is_file():
        raise ValueError(f"checkpoint {path} is not a file")
    extra = io.load_extra(path)
    want = hashed_config(cfg)
    if "hash" not in extra or str(extra["hash"]) != io.config_hash(want):
        diff = []
        if "config" in extra:
            diff = io.config_diff(json.loads(str(extra["config"])), io._plain(want))
        detail = f" (differs in {'; '.join(diff[:4])})" if diff else ""
        raise ValueError(
            f"checkpoint {path} belongs to a different configuration{detail}; "
            "remove it or use another hydra.run.dir"
        )
    done = int(extra["done"])
    if not 0 < done <= int(cfg["updates"]):
        raise ValueError(f"checkpoint {path} is damaged (done={done})")
    return extra


def total_memory() -> int | None:
    """Physical memory in bytes (``None`` where unknown)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover
        return None


def check_memory(cfg: dict, size: tuple[int, int, int]) -> int:
    """Refuse a run whose roll-out tensors would not fit (``ValueError``): the
    library's estimate (:func:`pijax.memory.policy_search_bytes`) of the
    task's roll-out shape ``size = (N, D, B)`` against ``memory_limit_gb``
    (``null``: ``MEMORY_FRACTION`` of RAM).

    Returns:
        The estimate in bytes.
    """
    algo = cfg["algo"]
    need, formula = memory.policy_search_bytes(
        size,
        runs=int(cfg["runs"]),
        rollouts=int(algo.get("rollouts", 1)),
        reuse=int(algo.get("reuse", 0) or 0),
        itemsize=8 if cfg.get("x64") else 4,
    )
    lower = "runs, algo.rollouts or the task size"
    return refuse_above_limit(cfg, need, formula, lower)


def refuse_above_limit(cfg: dict, need: int, formula: str, lower: str) -> int:
    """``ValueError`` when ``need`` bytes exceed the run's memory limit.

    Args:
        cfg: the run's config (``memory_limit_gb``).
        need: the estimate in bytes; formula: how it was computed;
        lower: which settings to lower (for the message).

    Returns:
        ``need``.
    """
    limit_gb = cfg.get("memory_limit_gb")
    ram = total_memory()
    if limit_gb is None:
        if ram is None:  # pragma: no cover
            return need
        limit, what = MEMORY_FRACTION * ram, f"{MEMORY_FRACTION:g} of the RAM"
    else:
        limit, what = float(limit_gb) * 1e9, "memory_limit_gb"
    if need > limit:
        raise ValueError(
            f"estimated memory {need / 1e9:.3g} GB ({formula}) exceeds "
            f"{limit / 1e9:.3g} GB ({what}); lower {lower}, or raise memory_limit_gb"
        )
    return need


MEMORY_FRACTION = 0.5


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm  # lazy: only when a bar is shown (progress=true)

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
    hashed = hashed_config(cfg)
    cfg_hash = io.config_hash(hashed)
    cfg_text = io.config_text(hashed)
    ckpt_path = out_dir / CHECKPOINT
    for orphan in io.clean_orphans(out_dir):
        log.info("removed %s (left by an interrupted write)", orphan.name)

    resume_from = None
    if check_resume(cfg, out_dir) is not None:  # vetted before anything compiles
        _, like, _ = engine.init_runs(
            learner, task, params, seed=int(cfg["seed"]), runs=n_runs
        )
        state, extra = io.load_pytree(ckpt_path, like)
        resume_from = engine.RunState(
            state=state,
            done=int(extra["done"]),
            eval_costs=extra["eval_costs"],
            nan_rollouts=extra["nan_counts"],
            wall_time_s=float(extra["wall_time_s"]),
        )
        log.info("resuming from update %d of %d", resume_from.done, n_updates)

    bar = _progress(n_updates, bool(cfg.get("progress", True)))
    if bar is not None and resume_from is not None:
        bar.update(resume_from.done)
    last = [resume_from.done if resume_from is not None else 0]

    def on_chunk(rs: engine.RunState) -> None:
        io.save_pytree(
            ckpt_path,
            rs.state,
            hash=np.asarray(cfg_hash),
            config=np.asarray(cfg_text),
            done=np.asarray(rs.done),
            eval_costs=rs.eval_costs,
            nan_counts=rs.nan_rollouts,
            wall_time_s=np.asarray(rs.wall_time_s),
        )
        if bar is not None:
            bar.update(rs.done - last[0])
            bar.set_postfix(cost=f"{np.nanmean(rs.eval_costs[:, -1]):.4g}")
        last[0] = rs.done
        if stop_after is not None and int(stop_after) <= rs.done < n_updates:
            if bar is not None:
                bar.close()
            raise Interrupted(f"stopped after {rs.done} updates (debug.stop_after)")

    res = engine.run_batched(
        learner,
        task,
        params,
        seed=int(cfg["seed"]),
        runs=n_runs,
        updates=n_updates,
        chunk=chunk,
        resume=resume_from,
        on_chunk=on_chunk,
    )
    if bar is not None:
        bar.close()
    return write_results(cfg, out_dir, task, learner, res)


def curve_summary(curve: np.ndarray, tail: int = 100) -> dict[str, float]:
    """Where the mean learning curve of ``curve [R, U + 1]`` went.

    Returns ``curve_start`` (mean initial cost), ``curve_min`` and
    ``curve_min_update`` (the minimum of the mean curve and its update),
    ``curve_end`` (after the last update) and ``curve_tail_over_min``: the
    mean of the last ``tail`` updates over the minimum (1: the curve ends at
    its minimum; above 1: it rose after it).
    """
    mean = np.mean(np.asarray(curve, float), axis=0)
    finite = np.isfinite(mean)
    if not finite.any():
        nan = float("nan")
        keys = ("curve_start", "curve_min", "curve_end", "curve_tail_over_min")
        return {"curve_min_update": -1, **dict.fromkeys(keys, nan)}
    k = int(np.nanargmin(np.where(finite, mean, np.inf)))
    n = min(tail, len(mean) - 1) or 1
    return {
        "curve_start": float(mean[0]),
        "curve_min": float(mean[k]),
        "curve_min_update": k,
        "curve_end": float(mean[-1]),
        "curve_tail_over_min": float(np.mean(mean[-n:]) / mean[k]),
        "curve_tail_updates": n,
    }


def describe_curve(m: dict) -> str:
    """One line: the mean curve's start, minimum and end, relative to each other."""
    if not np.isfinite(m["curve_min"]):
        return "mean learning curve: no finite cost"
    end, start, low = m["curve_end"], m["curve_start"], m["curve_min"]
    return (
        f"mean learning curve: {start:.4g} -> {end:.4g} after {m['updates']} updates "
        f"({end / start:.3g}x the start); minimum {low:.4g} at update "
        f"{m['curve_min_update']}; the last {m['curve_tail_updates']} updates "
        f"average {m['curve_tail_over_min']:.3g}x the minimum"
    )


def write_results(cfg: dict, out_dir: pathlib.Path, task, learner, res) -> dict:
    """Write ``metrics.json``, ``result.npz`` and the plots of finished runs
    (an :class:`pijax.engine.RunResult` without grid axis); returns the metrics."""
    n_runs, n_updates = int(cfg["runs"]), int(cfg["updates"])
    theta0, initial_cost, state = res.theta0, res.initial_cost, res.final.state
    nan_counts, wall_time = res.final.nan_rollouts, res.final.wall_time_s

    curve = res.curve  # [runs, U + 1]
    rollouts = res.rollouts
    finite = np.isfinite(curve[:, -1])
    ratio = float(cfg.get("divergence_ratio", 1e3))
    grew = finite & (curve[:, -1] > ratio * np.maximum(np.abs(initial_cost), 1e-300))
    diverged = ~finite | grew
    batch = learner.n_new_rollouts + int(cfg["algo"].get("reuse", 0) or 0)
    all_nan = np.all(np.asarray(nan_counts) >= batch, axis=-1)  # [runs]
    status = "all_nan" if all_nan.any() else "diverged" if diverged.any() else "ok"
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
        "diverged_runs": int(diverged.sum()),
        "all_nan_runs": int(all_nan.sum()),
        "status": status,
        "divergence_ratio": ratio,
        "wall_time_s": wall_time,
        "config": cfg,
    }
    metrics.update(curve_summary(curve))
    log.info("%s", describe_curve(metrics))
    final_theta = np.asarray(state.theta)
    metrics["task_metrics"] = task_metrics.for_runs(task, final_theta, curve[:, -1])
    io.write_npz(
        out_dir / "result.npz",
        theta0=np.asarray(theta0),
        theta=final_theta,
        curve=curve,
    )
    io.write_json(out_dir / "metrics.json", io.with_provenance(metrics))

    label = f"{cfg['algo']['name']} ({n_runs} runs)"
    mean = curve.mean(0)
    if np.any(np.isfinite(mean) & (mean > 0)):  # a log axis needs one such cost
        plots.plot_learning_curve(
            out_dir / "learning_curve.png",
            {label: {"rollouts": rollouts, "mean": mean, "std": curve.std(0)}},
            title=cfg["task"]["name"],
        )
    else:
        log.warning("no finite positive mean cost: learning_curve.png not drawn")
    described = {
        "initial": task.describe(jnp.asarray(theta0[0])),
        f"after {n_updates} updates": task.describe(jnp.asarray(final_theta[0])),
    }
    plots.plot_trajectory(
        out_dir / "trajectory.png", task.plot_kind, described, cfg["task"]["name"]
    )
    return metrics
