"""Reproduce thesis Figs 6.7-6.13: PI2 learning trajectories and gain schedules.

Usage::

    python -m experiments.arms                      # all three tasks, results/arms
    python -m experiments.arms --task door --runs 2 --physics mjx

Each task is built exactly as the runner builds it (Hydra config
``task=<name> algo=pi2``, so the thesis settings of ``configs/task/*.yaml`` and
``configs/algo/pi2.yaml``'s ``tuned`` entries apply). Writes, per task, into
``--out``: ``<task>_learning_curve.png`` (Figs 6.7 / 6.9 / 6.12, the door's
gain cost drawn separately), ``<task>_trajectories.png`` (joint trajectories and
gain schedules after 0 / 30 / 100 updates, 0 / 6 / 100 for the door; Figs 6.8,
6.11, 6.13), ``<task>_ee_paths.png`` (Fig. 6.10), ``<task>_motion.gif`` (final
motion), ``<task>_metrics.json``; and ``README.md`` summarising all tasks.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import time

os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen rendering; read at mujoco import

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import pijax  # noqa: F401, E402  (XLA flags before any JAX computation)
from experiments import io, plots_arms  # noqa: E402
from pijax.learner import update  # noqa: E402

TASK_NAMES = ("arm3_waypoints", "arm6_waypoint", "door")
SNAPSHOT = {"arm3_waypoints": 30, "arm6_waypoint": 30, "door": 6}


def compose(task_name: str, overrides=()) -> dict:
    """The runner's resolved config for ``task=<task_name> algo=pi2``."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    from experiments.run import _plain

    conf = pathlib.Path(__file__).resolve().parents[1] / "configs"
    with initialize_config_dir(version_base=None, config_dir=str(conf)):
        cfg = hydra_compose(
            "config", overrides=[f"task={task_name}", "algo=pi2", *overrides]
        )
    return _plain(cfg)


def learn(task, learner, params, n_runs: int, n_updates: int, seed: int = 0):
    """Run PI2: ``thetas [U+1, runs, D, B]``, eval costs, seconds per update."""
    k_init, k_learn = jax.random.split(jax.random.PRNGKey(seed))
    theta0 = jax.vmap(task.initial_theta)(jax.random.split(k_init, n_runs))
    state = jax.vmap(learner.init, in_axes=(0, 0, None))(
        jax.random.split(k_learn, n_runs), theta0, params
    )
    step = jax.jit(
        jax.vmap(lambda s, p: update(learner, task, s, p), in_axes=(0, None))
    )
    state, info = step(state, params)  # compile (this update is kept)
    jax.block_until_ready(info)
    thetas, costs = [theta0, state.theta], [info.eval_cost]
    t0 = time.perf_counter()
    for _ in range(n_updates - 1):
        state, info = step(state, params)
        thetas.append(state.theta)
        costs.append(info.eval_cost)
    jax.block_until_ready(state.theta)
    per_update = (time.perf_counter() - t0) / max(n_updates - 1, 1)
    return jnp.stack(thetas), np.asarray(jnp.stack(costs)), per_update


def analyse(task, theta, name: str) -> dict:
    """The numbers the issue asks for, of the noiseless rollout of ``theta``."""
    d = task.describe(theta)
    t, kp = d["t"][:-1], d["kp"]
    out = {}
    if name == "arm3_waypoints":
        errs = []
        for j, (tv, g) in enumerate(zip(d["via_times"], d["via_angles"], strict=True)):
            i = int(round(tv / task.spec.dt))
            errs.append(float(d["q"][i, j] - g))
        out["waypoint_errors_rad"] = errs
        late = t >= 1.6
        out["gain_peak_times_s"] = [float(t[np.argmax(kp[:, j])]) for j in range(3)]
        out["mean_gain_after_1.6s"] = kp[late].mean(0).tolist()
        out["frac_at_min_after_1.6s"] = (
            np.isclose(kp[late], task.k_min, atol=1e-3).mean(0).tolist()
        )
        out["k_min"] = task.k_min.tolist()
    if name == "arm6_waypoint":
        i = int(round(d["via_time"] / task.spec.dt))
        out["waypoint_error_m"] = float(np.linalg.norm(d["ee"][i] - d["via_point"]))
        out["gain_peak_times_s"] = [float(t[np.argmax(kp[:, j])]) for j in range(6)]
        after = t > d["via_time"] + 0.05
        out["frac_at_min_after_via"] = (
            np.isclose(kp[after], task.k_min, atol=1e-3).mean(0).tolist()
        )
    if name == "door":
        out["psi_N"] = float(d["qpos"][-1, task.n_joints])
        out["mean_gain_per_joint"] = kp.mean(0).tolist()
        out["initial_gains"] = task.init_gains.tolist()
        out["gains_below_initial"] = bool(kp.mean() < task.init_gains.mean())
    terms = {k: float(v) for k, v in task.cost_terms(theta).items()}
    out["cost"] = terms
    return out


def reproduce(
    name: str, out: pathlib.Path, runs: int, updates: int, physics: str | None
):
    import envs
    from experiments.registry import get_algorithm

    overrides = [f"task.physics={physics}"] if physics else []
    cfg = compose(name, overrides)
    task = envs.make_task(name, **cfg["task"])
    learner, params = get_algorithm("pi2").build(cfg["algo"], task)
    t0 = time.perf_counter()
    thetas, costs, per_update = learn(task, learner, params, runs, updates, cfg["seed"])
    wall = time.perf_counter() - t0
    terms = jax.jit(jax.vmap(jax.vmap(task.cost_terms)))(thetas)  # [U+1, runs]
    terms = {k: np.asarray(v) for k, v in terms.items()}

    curves = {
        "total cost": {"mean": terms["total"].mean(1), "std": terms["total"].std(1)}
    }
    if name == "door":
        curves["gain cost"] = {
            "mean": terms["gain"].mean(1),
            "std": terms["gain"].std(1),
        }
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
        "initial": analyse(task, thetas[0, 0], name),
        "final_run0": analyse(task, thetas[-1, 0], name),
        "final_runs": [analyse(task, thetas[-1, r], name) for r in range(runs)],
        "eval_cost_learner": costs.mean(1),
    }
    if name == "door":
        metrics["gain_cost_curve"] = terms["gain"].mean(1)
    io.write_json(out / f"{name}_metrics.json", metrics)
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
        lines += [
            f"## {name}",
            "",
            "```json",
            json.dumps(io._jsonable(m["final_run0"]), indent=1),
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
        cmd = "python -m experiments.arms " + " ".join(
            sys.argv[1:] if argv is None else argv
        )
        write_readme(out, metrics, cmd.strip(), time.perf_counter() - t0)


if __name__ == "__main__":
    main()
