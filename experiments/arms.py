"""Reproduce thesis Figs 6.7-6.13: PI2 learning trajectories and gain schedules.

Usage::

    python -m pijax.experiments.arms              # all three tasks, results/arms
    python -m pijax.experiments.arms --task door --runs 2 --physics mjx

Each task is built exactly as the runner builds it (Hydra config
``task=<name> algo=pi2``, so the thesis settings of ``configs/task/*.yaml`` and
``configs/tuned/pi2_<task>.yaml`` apply). Writes, per task, into
``--out``: ``<task>_learning_curve.png`` (Figs 6.7 / 6.9 / 6.12, the door's
gain cost drawn separately), ``<task>_trajectories.png`` (joint trajectories and
gain schedules after 0 / 30 / 100 updates, 0 / 6 / 100 for the door; Figs 6.8,
6.11, 6.13), ``<task>_ee_paths.png`` (Fig. 6.10), ``<task>_motion.gif`` (final
motion), ``<task>_metrics.json`` (with the runner's ``task_metrics`` block:
each task's ``metrics``, per run, mean and worst); and ``README.md``
summarising all tasks.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import time

import jax
import numpy as np
from pijax.envs import metrics as task_metrics
from pijax.experiments.kit import configs
from pijax.runner import io, plots_arms
from pijax.runner.registry import get_algorithm

import pijax  # noqa: F401  (XLA flags before any JAX computation)
from pijax import engine, envs

TASK_NAMES = ("arm3_waypoints", "arm6_waypoint", "door")
SNAPSHOT = {"arm3_waypoints": 30, "arm6_waypoint": 30, "door": 6}


def compose(task_name: str, overrides=()) -> dict:
    """The runner's resolved config for ``task=<task_name> algo=pi2``."""

    return configs.composed([f"task={task_name}", "algo=pi2", *overrides])


def learn(task, learner, params, n_runs: int, n_updates: int, seed: int = 0):
    """PI2 runs through :func:`pijax.engine.run_batched`, one update per chunk.

    Returns:
        ``(thetas [U+1, R, D, B], RunResult, seconds per update)``; the
        first update (which compiles) is left out of the timing.
    """
    thetas, marks = [], []

    def keep(rs: engine.RunState) -> None:
        thetas.append(np.asarray(rs.state.theta))
        marks.append(rs.wall_time_s)

    res = engine.run_batched(
        learner,
        task,
        params,
        seed=seed,
        runs=n_runs,
        updates=n_updates,
        chunk=1,
        on_chunk=keep,
    )
    per_update = (marks[-1] - marks[0]) / (n_updates - 1) if n_updates > 1 else marks[0]
    return np.stack([res.theta0, *thetas]), res, per_update


def reproduce(
    name: str, out: pathlib.Path, runs: int, updates: int, physics: str | None
):

    overrides = [f"task.physics={physics}"] if physics else []
    cfg = compose(name, overrides)
    task = envs.make_task(name, **cfg["task"])
    learner, params = get_algorithm("pi2").build(cfg["algo"], task)
    t0 = time.perf_counter()
    thetas, res, per_update = learn(task, learner, params, runs, updates, cfg["seed"])
    wall = time.perf_counter() - t0
    terms = jax.jit(jax.vmap(jax.vmap(task.cost_terms)))(thetas)  # [U+1, runs]
    terms = {k: np.asarray(v) for k, v in terms.items()}

    def curve(key):  # band: 10-90 % over runs (pijax.runner.plots.band)
        v = terms[key]
        return {"mean": v.mean(1), "std": v.std(1), "runs": v.T}

    curves = {"total cost": curve("total")}
    if name == "door":
        curves["gain cost"] = curve("gain")
    plots_arms.plot_arm_learning_curve(
        out / f"{name}_learning_curve.png", curves, f"{name}: PI2, {runs} runs"
    )
    mid = min(SNAPSHOT[name], updates)
    snaps = {f"{u} updates": task.describe(thetas[u, 0]) for u in (0, mid, updates)}
    plots_arms.plot_arm_gains(
        out / f"{name}_trajectories.png", snaps, f"{name} (run 0)"
    )
    plots_arms.plot_ee_paths(
        out / f"{name}_ee_paths.png", snaps, f"{name}: end effector"
    )
    final = snaps[f"{updates} updates"]
    render = plots_arms.render_motion(
        out / f"{name}_motion.gif", task.model, final["qpos"], final.get("via_point")
    )
    metrics = {
        "task": name,
        "physics": task.settings.physics,
        "runs": runs,
        "updates": updates,
        "rollouts_per_update": learner.n_new_rollouts,
        "reuse": int(cfg["algo"]["reuse"]),
        "noise": cfg["algo"]["noise"],
        "decay": cfg["algo"]["decay"],
        "initial_cost": float(terms["total"][0].mean()),
        "final_cost_mean": float(terms["total"][-1].mean()),
        "final_cost_std": float(terms["total"][-1].std()),
        "time_per_update_s": per_update,
        "wall_time_s": wall,
        "render": render,
        "initial": task.metrics(thetas[0, 0]),
        "final_run0": task.metrics(thetas[-1, 0]),
        # the runner's block (metrics.json): per run, mean and worst over runs
        "task_metrics": task_metrics.for_runs(task, thetas[-1], terms["total"][-1]),
        "eval_cost_learner": res.final.eval_costs.mean(0),
        "nan_rollouts": int(res.final.nan_rollouts.sum()),
    }
    if name == "door":
        metrics["gain_cost_curve"] = terms["gain"].mean(1)
    io.write_json(out / f"{name}_metrics.json", io.with_provenance(metrics))
    return metrics


def write_readme(
    out: pathlib.Path, all_metrics: dict, command: str, wall: float
) -> None:
    lines = [
        "# Arms with learned gain schedules (thesis 6.5-6.7)",
        "",
        f"Generated by `{command}` in {wall:.0f} s (2-core CPU, shared).",
        "",
        "| task | physics | runs x updates | initial cost | final cost | s / update |",
        "|---|---|---|---|---|---|",
    ]
    for name, m in all_metrics.items():
        lines.append(
            f"| {name} | {m['physics']} | {m['runs']} x {m['updates']} "
            f"| {m['initial_cost']:.1f} | {m['final_cost_mean']:.1f} +- "
            f"{m['final_cost_std']:.1f} | {m['time_per_update_s']:.3f} |"
        )
    lines.append("")
    for name, m in all_metrics.items():
        tm = m["task_metrics"]
        shown = {
            "run 0 (the figures)": m["final_run0"],
            f"mean over {m['runs']} runs": tm["mean"],
        }
        lines += [
            f"## {name}",
            "",
            f"`task.metrics` after {m['updates']} updates (worst run: "
            f"{tm['worst_run']}; every run in `{name}_metrics.json`):",
            "",
            "```json",
            json.dumps(io._jsonable(shown), indent=1),
            "```",
            "",
        ]
        lines += [
            f"![]({name}_learning_curve.png)",
            f"![]({name}_trajectories.png)",
            "",
        ]
    (out / "README.md").write_text("\n".join(lines))


def main(argv=None) -> None:
    # offscreen MuJoCo rendering of the motion GIFs; MuJoCo reads MUJOCO_GL when
    # it is first imported (below, with the tasks), and a user's choice stands
    os.environ.setdefault("MUJOCO_GL", "egl")
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="all", choices=("all",) + TASK_NAMES)
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--updates", type=int, default=100)
    p.add_argument("--physics", default=None, choices=(None, "native", "mjx"))
    p.add_argument("--out", default="results/arms")
    a = p.parse_args(argv)
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    names = TASK_NAMES if a.task == "all" else (a.task,)
    t0 = time.perf_counter()
    metrics = {}
    for name in names:
        metrics[name] = reproduce(name, out, a.runs, a.updates, a.physics)
        m = metrics[name]
        print(
            f"{name}: cost {m['initial_cost']:.1f} -> {m['final_cost_mean']:.1f} "
            f"({m['time_per_update_s'] * 1e3:.1f} ms / update, "
            f"{m['wall_time_s']:.0f} s)"
        )
        print(json.dumps(io._jsonable(m["final_run0"])))
    if a.task == "all":
        cmd = "python -m pijax.experiments.arms " + " ".join(
            sys.argv[1:] if argv is None else argv
        )
        write_readme(out, metrics, cmd.strip(), time.perf_counter() - t0)


if __name__ == "__main__":
    main()
