"""Reproductions of thesis section 6.4: Figs 6.1-6.3, the multi-DOF table, tuning.

Usage::

    python -m experiments.reproduce fig6_1      # reach_1dof, 15 and 2 rollouts
    python -m experiments.reproduce fig6_2      # viapoint_1dof, all algorithms
    python -m experiments.reproduce fig6_3      # viapoint_ndof 2/10/50 DOF + table
    python -m experiments.reproduce all         # the three, and the speed-up figure
    python -m experiments.reproduce tune --task viapoint_1dof   # redo the tuning

Options: ``--runs 10 --updates 1000 --seed 0 --out results``. Each figure
writes PNGs and ``summary.md`` under ``<out>/<figure>/``. Every algorithm's
runs execute vmapped inside one jit-compiled call (no subprocesses); the
settings are the ones ``pijax-run`` uses: ``configs/algo/<name>.yaml`` with
its per-task tuned noise / learning rate, ``configs/task/<task>.yaml``.
"""

from __future__ import annotations

import argparse
import dataclasses
import pathlib
import sys
import time

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from omegaconf import OmegaConf  # noqa: E402

import envs  # noqa: E402
import pijax  # noqa: F401  (XLA flags before any JAX computation)
from experiments import io, plots  # noqa: E402
from experiments.registry import get_algorithm  # noqa: E402
from pijax.learner import make_run  # noqa: E402
from pijax.task import noiseless_cost  # noqa: E402

CONFIGS = pathlib.Path(__file__).resolve().parent.parent / "configs"
GRADIENT = ("reinforce", "gpomdp", "enac", "fd")
LABELS = {
    "pi2": "PI2",
    "reinforce": "REINFORCE",
    "gpomdp": "GPOMDP (PG)",
    "enac": "eNAC",
    "fd": "FD",
    "power": "PoWER",
}
# thesis 6.4.3 table: final cost mean, std for 2, 10, 50 DOF
THESIS_TABLE = {
    "pi2": ((98000, 5000), (15700, 1300), (2800, 150)),
    "reinforce": ((125000, 2000), (22000, 700), (19500, 24000)),
    "gpomdp": ((128000, 2000), (28000, 23000), (27000, 40000)),
    "enac": ((113000, 10000), (48000, 8000), (22000, 2000)),
}
THESIS_DOFS = (2, 10, 50)


def load_config(task_name: str, algo: str, **task_overrides) -> tuple[dict, dict]:
    """``(task_cfg, algo_cfg)`` resolved as ``pijax-run`` would (tuned values)."""
    task_cfg = OmegaConf.load(CONFIGS / "task" / f"{task_name}.yaml")
    algo_cfg = OmegaConf.load(CONFIGS / "algo" / f"{algo}.yaml")
    root = OmegaConf.create({"task": task_cfg, "algo": algo_cfg})
    for k, v in task_overrides.items():
        OmegaConf.update(root, f"task.{k}", v)
    plain = OmegaConf.to_container(root, resolve=True)
    return plain["task"], plain["algo"]


@dataclasses.dataclass
class RunResult:
    """Runs of one algorithm on one task.

    Attributes:
        curve: ``[runs, U + 1]`` noiseless cost after each update (0: initial).
        rollouts: ``[U + 1]`` rollouts used so far.
        theta0, theta: ``[runs, D, B]`` initial and final parameters.
        nan_rollouts: total non-finite rollouts.
        wall_s: wall time of the jit call (compilation included).
    """

    curve: np.ndarray
    rollouts: np.ndarray
    theta0: np.ndarray
    theta: np.ndarray
    nan_rollouts: int
    wall_s: float

    @property
    def final(self) -> np.ndarray:
        return self.curve[:, -1]


def run_algorithm(task, learner, params, runs: int, updates: int, seed: int):
    """All ``runs`` of ``learner`` vmapped in one jit call (as policy_search)."""
    master = jax.random.PRNGKey(seed)
    k_init, k_learn = jax.random.split(master)
    theta0 = jax.vmap(task.initial_theta)(jax.random.split(k_init, runs))
    keys = jax.random.split(k_learn, runs)

    def go(keys, theta0, params):
        state = jax.vmap(learner.init, in_axes=(0, 0, None))(keys, theta0, params)
        initial = jax.vmap(lambda th: noiseless_cost(task, th))(theta0)
        body = jax.vmap(make_run(learner, task, updates), in_axes=(0, None))
        state, info = body(state, params)
        return state.theta, initial, info.eval_cost, jnp.sum(info.nan_rollouts)

    t0 = time.perf_counter()
    theta, initial, costs, nans = jax.block_until_ready(
        jax.jit(go)(keys, theta0, params)
    )
    wall = time.perf_counter() - t0
    curve = np.concatenate([np.asarray(initial)[:, None], np.asarray(costs)], axis=1)
    return RunResult(
        curve=curve,
        rollouts=np.arange(updates + 1) * learner.n_new_rollouts,
        theta0=np.asarray(theta0),
        theta=np.asarray(theta),
        nan_rollouts=int(nans),
        wall_s=wall,
    )


def run_named(task_name, algo, runs, updates, seed, algo_overrides=None, **task_kw):
    """Build ``algo`` on ``task_name`` from the configs and run it."""
    task_cfg, algo_cfg = load_config(task_name, algo, **task_kw)
    algo_cfg.update(algo_overrides or {})
    task = envs.make_task(task_name, **task_cfg)
    learner, params = get_algorithm(algo).build(algo_cfg, task)
    res = run_algorithm(task, learner, params, runs, updates, seed)
    print(
        f"  {task_name}{task_kw or ''} {algo:9s} K={learner.n_new_rollouts:2d}: "
        f"final {res.final.mean():.4g} +- {res.final.std():.3g}  "
        f"({res.wall_s:.1f} s)",
        flush=True,
    )
    return task, res


def rollouts_to_threshold(res: RunResult, threshold: float) -> float:
    """First rollout count at which the mean curve is <= ``threshold`` (inf: never)."""
    hit = np.flatnonzero(np.nanmean(res.curve, axis=0) <= threshold)
    return float(res.rollouts[hit[0]]) if hit.size else float("inf")


def _diverged(r: RunResult) -> bool:
    """A run set whose final cost is non-finite or above its initial cost."""
    return not np.all(np.isfinite(r.final)) or r.final.mean() > r.curve[:, 0].mean()


def _curves(results: dict[str, RunResult]) -> dict[str, dict]:
    """Learning curves to plot; diverged algorithms are left out (and listed)."""
    return {
        LABELS[a]: {
            "rollouts": r.rollouts,
            "mean": r.curve.mean(0),
            "std": r.curve.std(0),
        }
        for a, r in results.items()
        if not _diverged(r)
    }


def _plot_curves(path, results: dict[str, RunResult], title: str) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    plots.learning_curves(ax, _curves(results), title)
    ax.set_yscale("log")
    plots.save_figure(fig, path)


def _diverged_lines(results: dict[str, RunResult]) -> list[str]:
    return [
        f"- {LABELS[a]} diverged (final cost {r.final.mean():.3g}); not plotted."
        for a, r in results.items()
        if _diverged(r)
    ]


def _fmt(m: float, s: float) -> str:
    if not np.isfinite(m):
        return "diverged"
    if abs(m) >= 100 and np.isfinite(s):
        return f"{m:.0f} ± {s:.0f}"
    return f"{m:.3g} ± {s:.2g}"


def quadratic_optimum(task) -> tuple[float, np.ndarray]:
    """Exact minimum of a noiseless cost that is quadratic in ``theta`` (1-DOF DMPs).

    One Newton step from the min-jerk fit; returns ``(cost, theta)``. Used to
    show how far the learners are from the best achievable cost.
    """
    f = lambda th: noiseless_cost(task, th)
    th0 = jnp.asarray(task.theta_min_jerk)
    H = jax.hessian(f)(th0).reshape(th0.size, th0.size)
    g = jax.grad(f)(th0).reshape(-1)
    th = (th0.reshape(-1) - jnp.linalg.solve(H, g)).reshape(th0.shape)
    return float(f(th)), np.asarray(th)


def _optimum_line(task) -> str:
    cost, theta = quadratic_optimum(task)
    y = task.describe(jnp.asarray(theta))["y"][:, 0]
    idx = int(round(task.info["via_time"] / task.spec.dt))
    return (
        f"Best achievable noiseless cost (exact optimum of the quadratic cost): "
        f"{cost:.5g}, with y(300 ms) = {y[idx]:.3f} (G = {task.info['via']})."
    )


def _final_table(results: dict[str, RunResult], pi2_final: float) -> list[str]:
    thr = 1.1 * pi2_final
    pi2_n = rollouts_to_threshold(results["pi2"], thr) if "pi2" in results else np.nan
    rows = [
        "| algorithm | final cost (mean ± std) | rollouts to 1.1× final PI2 "
        "| ratio to PI2 | NaN rollouts | wall [s] |",
        "|---|---|---|---|---|---|",
    ]
    for a, r in results.items():
        n = rollouts_to_threshold(r, thr)
        ratio = n / pi2_n if np.isfinite(n) and pi2_n > 0 else float("inf")
        n_txt = f"{n:.0f}" if np.isfinite(n) else "never"
        r_txt = f"{ratio:.1f}" if np.isfinite(ratio) else "—"
        rows.append(
            f"| {LABELS[a]} | {_fmt(r.final.mean(), r.final.std())} | {n_txt} "
            f"| {r_txt} | {r.nan_rollouts} | {r.wall_s:.1f} |"
        )
    return rows


def _settings_lines(task_name: str, algos, **task_kw) -> list[str]:
    lines = []
    for a in algos:
        _, cfg = load_config(task_name, a, **task_kw)
        keys = [
            k for k in ("rollouts", "noise", "lr", "lam", "h", "optimizer") if k in cfg
        ]
        lines.append(f"- {LABELS[a]}: " + ", ".join(f"{k}={cfg[k]}" for k in keys))
    return lines


def _write_summary(out: pathlib.Path, lines: list[str]) -> None:
    text = "\n".join(lines) + "\n"
    io._atomic_write(out / "summary.md", lambda fh: fh.write(text.encode()))


# --------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------


def run_and_describe(task_name, algos, runs, updates, seed):
    """Run every algorithm on ``task_name``; describe the initial motion and
    each algorithm's final motion of run 0 for the trajectory plots."""
    results, task = {}, None
    for a in algos:
        task, results[a] = run_named(task_name, a, runs, updates, seed)
    described = {"initial": task.describe(jnp.asarray(results["pi2"].theta0[0]))}
    for a, r in results.items():
        described[LABELS[a]] = task.describe(jnp.asarray(r.theta[0]))
    return task, results, described


def fig6_1(out, runs=10, updates=1000, seed=0, algos=("pi2",) + GRADIENT) -> dict:
    """Fig. 6.1: reach_1dof with 15 (a-c) and 2 (d) rollouts per update."""
    out = pathlib.Path(out) / "fig6_1"
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    task, results, described = run_and_describe(
        "reach_1dof", algos, runs, updates, seed
    )
    plots.plot_dmp_trajectories(
        out / "fig6_1ab.png", described, "reach_1dof after learning"
    )
    _plot_curves(out / "fig6_1c.png", results, "reach_1dof, 15 roll-outs")

    results2, omitted = {}, {}
    for a in algos:
        try:
            _, results2[a] = run_named(
                "reach_1dof", a, runs, updates, seed, {"rollouts": 2}
            )
        except ValueError as e:  # eNAC refuses fewer than B + 1 rollouts
            omitted[a] = str(e)
            print(f"  {a} left out of Fig. 6.1d: {e}", flush=True)
    _plot_curves(out / "fig6_1d.png", results2, "reach_1dof, 2 roll-outs")
    wall = time.perf_counter() - t0
    lines = [
        "# Fig. 6.1: 1-DOF reach (thesis 6.4.1, eq. 6.28)",
        "",
        f"{runs} runs x {updates} updates, seed {seed}; total wall time {wall:.0f} s.",
        "",
        "![a,b](fig6_1ab.png) ![c](fig6_1c.png) ![d](fig6_1d.png)",
        "",
        f"Best achievable noiseless cost (exact optimum of the quadratic cost): "
        f"{quadratic_optimum(task)[0]:.5g}.",
        "",
        "## (c) 15 roll-outs per update",
        "",
        *_final_table(results, results["pi2"].final.mean()),
        "",
        "## (d) 2 roll-outs per update",
        "",
        *_final_table(results2, results2["pi2"].final.mean()),
        "",
        *[f"- {LABELS[a]} left out: {msg}" for a, msg in omitted.items()],
        *_diverged_lines(results2),
        "",
        "## Settings (tuned values from configs/algo)",
        "",
        *_settings_lines("reach_1dof", algos),
    ]
    _write_summary(out, lines)
    return {"c": results, "d": results2, "wall_s": wall}


def fig6_2(
    out, runs=10, updates=1000, seed=0, algos=("pi2",) + GRADIENT + ("power",)
) -> dict:
    """Fig. 6.2: viapoint_1dof, all algorithms including PoWER."""
    out = pathlib.Path(out) / "fig6_2"
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    task, results, described = run_and_describe(
        "viapoint_1dof", algos, runs, updates, seed
    )
    plots.plot_dmp_trajectories(out / "fig6_2a.png", described, "viapoint_1dof")
    _plot_curves(out / "fig6_2b.png", results, "viapoint_1dof")
    # ablation: the same tuned numbers with unbiased (constant) exploration
    ablation = {}
    for a in [a for a in algos if a in ("pi2", "reinforce", "gpomdp")]:
        _, ablation[a] = run_named(
            "viapoint_1dof", a, runs, updates, seed, {"noise_mode": "constant"}
        )
    wall = time.perf_counter() - t0
    lines = [
        "# Fig. 6.2: 1-DOF via-point (thesis 6.4.2, eq. 6.29)",
        "",
        f"{runs} runs x {updates} updates, seed {seed}; total wall time {wall:.0f} s.",
        "",
        "![a](fig6_2a.png) ![b](fig6_2b.png)",
        "",
        _optimum_line(task),
        "",
        *_final_table(results, results["pi2"].final.mean()),
        "",
        "## Ablation: `noise_mode=constant` (same tuned numbers)",
        "",
        "Noise on the most active basis function only (`active_basis`) hides",
        "from the likelihood-ratio estimators the part of the gradient where a",
        "basis is not the most active one (see `pijax/policy_gradient.py`), in",
        "particular most of the `5000 theta^T theta` per-step parameter cost: the",
        "learners converge to a point that passes through G but is not the",
        "optimum of the noiseless cost. With one draw held over the whole",
        "movement (`constant`) the gradient estimators are unbiased:",
        "",
        "| algorithm | final cost, constant noise | final cost, active_basis |",
        "|---|---|---|",
        *[
            f"| {LABELS[a]} | {_fmt(r.final.mean(), r.final.std())} | "
            f"{_fmt(results[a].final.mean(), results[a].final.std())} |"
            for a, r in ablation.items()
        ],
        "",
        "## Settings",
        "",
        *_settings_lines("viapoint_1dof", algos),
    ]
    _write_summary(out, lines)
    return {"results": results, "wall_s": wall}


def fig6_3(
    out,
    runs=10,
    updates=1000,
    seed=0,
    dofs=THESIS_DOFS,
    algos=("pi2",) + GRADIENT + ("power",),
) -> dict:
    """Fig. 6.3 and the 6.4.3 table: viapoint_ndof with ``dofs`` DOF."""
    import matplotlib.pyplot as plt

    out = pathlib.Path(out) / "fig6_3"
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    by_dof, sections = {}, []
    for d in dofs:
        results, task = {}, None
        for a in algos:
            task, results[a] = run_named("viapoint_ndof", a, runs, updates, seed, dof=d)
        by_dof[d] = results
        fig, (ax_c, ax_p) = plt.subplots(1, 2, figsize=(11, 4.2))
        plots.learning_curves(ax_c, _curves(results), f"{d} DOF")
        ax_c.set_yscale("log")
        described = {"initial": task.describe(jnp.asarray(results["pi2"].theta0[0]))}
        for a, r in results.items():
            described[LABELS[a]] = task.describe(jnp.asarray(r.theta[0]))
        plots.planar_arm_paths(ax_p, described, strobe=LABELS["pi2"])
        ax_p.set_title(f"{d} DOF end-effector paths (run 0)")
        plots.save_figure(fig, out / f"fig6_3_{d}dof.png")
        sections += [
            f"## {d} DOF",
            "",
            f"![{d} DOF](fig6_3_{d}dof.png)",
            "",
            *_final_table(results, results["pi2"].final.mean()),
            "",
            *_diverged_lines(results),
            *_settings_lines("viapoint_ndof", algos, dof=d),
            "",
        ]
    wall = time.perf_counter() - t0

    header = "| algorithm | " + " | ".join(f"{d} DOF (pijax)" for d in dofs)
    thesis_cols = [d for d in dofs if d in THESIS_DOFS]
    header += "".join(f" | {d} DOF (thesis)" for d in thesis_cols) + " |"
    table = [header, "|---" * (1 + len(dofs) + len(thesis_cols)) + "|"]
    for a in algos:
        cells = [
            _fmt(by_dof[d][a].final.mean(), by_dof[d][a].final.std()) for d in dofs
        ]
        for d in thesis_cols:
            ref = THESIS_TABLE.get(a)
            cells.append(
                f"{ref[THESIS_DOFS.index(d)][0]} ± {ref[THESIS_DOFS.index(d)][1]}"
                if ref
                else "—"
            )
        table.append(f"| {LABELS[a]} | " + " | ".join(cells) + " |")
    ranking = []
    for d in dofs:
        order = sorted(algos, key=lambda a: by_dof[d][a].final.mean())
        ranking.append(
            f"- {d} DOF, lowest to highest final cost: "
            + " < ".join(LABELS[a] for a in order)
        )
    lines = [
        "# Fig. 6.3 and table: multi-DOF via-point (thesis 6.4.3, eqs 6.30-6.33)",
        "",
        f"{runs} runs x {updates} updates, seed {seed}; total wall time {wall:.0f} s.",
        "",
        "## Final cost, mean ± std over runs",
        "",
        *table,
        "",
        *ranking,
        "",
        *sections,
    ]
    _write_summary(out, lines)
    return {"by_dof": by_dof, "wall_s": wall, "table": table}


def speedup_figure(out, named_results: dict[str, dict[str, RunResult]]) -> list[str]:
    """Rollouts to reach 1.1x the final PI2 cost, per algorithm and task."""
    import matplotlib.pyplot as plt

    out = pathlib.Path(out)
    tasks = list(named_results)
    algos = sorted(
        {a for r in named_results.values() for a in r}, key=list(LABELS).index
    )
    fig, ax = plt.subplots(figsize=(max(6, 1.6 * len(tasks)), 4))
    width = 0.8 / len(algos)
    rows = ["| task | " + " | ".join(LABELS[a] for a in algos) + " |"]
    rows.append("|---" * (1 + len(algos)) + "|")
    for j, t in enumerate(tasks):
        res = named_results[t]
        thr = 1.1 * res["pi2"].final.mean()
        pi2_n = rollouts_to_threshold(res["pi2"], thr)
        cells = []
        for i, a in enumerate(algos):
            if a not in res:
                cells.append("—")
                continue
            n = rollouts_to_threshold(res[a], thr)
            total = res[a].rollouts[-1]
            h = n if np.isfinite(n) else total
            ax.bar(
                j + i * width,
                max(h, 1),
                width,
                color=f"C{i}",
                hatch=None if np.isfinite(n) else "//",
                label=LABELS[a] if j == 0 else None,
            )
            cells.append(
                f"{n:.0f} ({n / max(pi2_n, 1):.1f}x)"
                if np.isfinite(n)
                else f"never in {total:.0f}"
            )
        rows.append(f"| {t} | " + " | ".join(cells) + " |")
    ax.set_xticks(np.arange(len(tasks)) + 0.4 - width / 2, tasks, rotation=15)
    ax.set_yscale("log")
    ax.set_ylabel("roll-outs to 1.1x final PI2 cost")
    ax.set_title("hatched: threshold never reached (bar = budget)")
    ax.legend(fontsize=8)
    plots.save_figure(fig, out / "rollouts_to_threshold.png")
    return rows


# --------------------------------------------------------------------------
# tuning: the grid of configs/sweep/tune_viapoint.yaml, vmapped in one call
# --------------------------------------------------------------------------

NOISE_GRID = (0.01, 0.03, 0.1, 0.3, 1.0, 3.0)
LR_GRID = {  # learning rates (eNAC's natural gradient scales with sigma^2)
    "reinforce": (1e-8, 1e-7, 1e-6, 1e-5),
    "gpomdp": (1e-8, 1e-7, 1e-6, 1e-5),
    "fd": (1e-8, 1e-7, 1e-6, 1e-5),
    "enac": (1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1),
}
LAM_GRID = (1e2, 1e3, 1e4, 1e5)


def _grid(algo: str):
    """``(names, list of dicts)`` of the tuned numbers of ``algo``."""
    if algo == "pi2":
        return [{"noise": n} for n in NOISE_GRID]
    if algo == "power":
        return [{"noise": n, "lam": lam} for n in NOISE_GRID for lam in LAM_GRID]
    return [{"noise": n, "lr": lr} for n in NOISE_GRID for lr in LR_GRID[algo]]


def tune(
    task_name, algo, runs=3, updates=1000, seed=0, criterion="final", **task_kw
) -> list[dict]:
    """Score every grid point of ``algo`` (vmapped); lowest score first.

    Score (``criterion="final"``): mean over runs of ``log`` of the mean
    noiseless cost over the last 10% of updates; ``"auc"``: mean of ``log``
    cost over the whole learning curve (rewards speed as well). A grid point
    with any non-finite rollout or a final cost above the initial one is
    numerically unstable and scores ``inf``.
    """
    if criterion not in ("final", "auc"):
        raise ValueError(f"criterion must be 'final' or 'auc', got {criterion!r}")
    task_cfg, algo_cfg = load_config(task_name, algo, **task_kw)
    task = envs.make_task(task_name, **task_cfg)
    grid = _grid(algo)
    builds = [get_algorithm(algo).build({**algo_cfg, **g}, task) for g in grid]
    learner = builds[0][0]
    params = jax.tree.map(lambda *xs: jnp.stack(xs), *[b[1] for b in builds])
    master = jax.random.PRNGKey(seed)
    k_init, k_learn = jax.random.split(master)
    theta0 = jax.vmap(task.initial_theta)(jax.random.split(k_init, runs))
    keys = jax.random.split(k_learn, runs)

    def one(params):
        state = jax.vmap(learner.init, in_axes=(0, 0, None))(keys, theta0, params)
        body = jax.vmap(make_run(learner, task, updates), in_axes=(0, None))
        _, info = body(state, params)
        return info.eval_cost, jnp.sum(info.nan_rollouts)

    t0 = time.perf_counter()
    costs, nans = jax.block_until_ready(jax.jit(jax.vmap(one))(params))
    wall = time.perf_counter() - t0
    costs, nans = np.asarray(costs), np.asarray(nans)  # [G, runs, U]
    initial = np.asarray(jax.vmap(lambda th: noiseless_cost(task, th))(theta0))
    tail = max(1, updates // 10) if criterion == "final" else updates
    rows = []
    for g, c, n in zip(grid, costs, nans, strict=True):
        end = c[:, -tail:].mean(axis=1)
        stable = n == 0 and np.all(np.isfinite(c)) and np.all(c[:, -1] < initial)
        score = float(np.mean(np.log(end))) if stable else float("inf")
        rows.append(
            {**g, "score": score, "final": float(c[:, -1].mean()), "nan": int(n)}
        )
    rows.sort(key=lambda r: r["score"])
    print(f"  tuned {algo} on {task_name}{task_kw or ''} in {wall:.0f} s: {rows[0]}")
    return rows


# --------------------------------------------------------------------------
# CLI
# --------------------------------------------------------------------------


def _all(args) -> None:
    t0 = time.perf_counter()
    out = pathlib.Path(args.out)
    kw = {"runs": args.runs, "updates": args.updates, "seed": args.seed}
    r1 = fig6_1(out, **kw)
    r2 = fig6_2(out, **kw)
    r3 = fig6_3(out, **kw)
    named = {"reach_1dof": r1["c"], "reach_1dof (2 roll-outs)": r1["d"]}
    named["viapoint_1dof"] = r2["results"]
    named.update({f"viapoint_ndof {d} DOF": r for d, r in r3["by_dof"].items()})
    rows = speedup_figure(out, named)
    wall = time.perf_counter() - t0
    lines = [
        "# Thesis section 6.4 reproduced with pijax",
        "",
        f"`python -m experiments.reproduce all --runs {args.runs} --updates "
        f"{args.updates}`: {wall:.0f} s wall time on this machine "
        f"(Fig. 6.1 {r1['wall_s']:.0f} s, Fig. 6.2 {r2['wall_s']:.0f} s, "
        f"Fig. 6.3 + table {r3['wall_s']:.0f} s).",
        "",
        "## Multi-DOF table (final cost, mean ± std over runs)",
        "",
        *r3["table"],
        "",
        "## Roll-outs to reach 1.1x the final PI2 cost (ratio to PI2)",
        "",
        "![speed-up](rollouts_to_threshold.png)",
        "",
        *rows,
        "",
        "Figures: [6.1](fig6_1/summary.md), [6.2](fig6_2/summary.md), "
        "[6.3](fig6_3/summary.md).",
    ]
    _write_summary(out, lines)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m experiments.reproduce")
    parser.add_argument("what", choices=["fig6_1", "fig6_2", "fig6_3", "all", "tune"])
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--updates", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="results")
    parser.add_argument("--task", default="viapoint_1dof", help="tune: task name")
    parser.add_argument("--dof", type=int, default=None, help="tune: viapoint_ndof DOF")
    parser.add_argument("--algos", default="pi2,reinforce,gpomdp,enac,fd,power")
    parser.add_argument("--criterion", default="final", choices=["final", "auc"])
    args = parser.parse_args(argv)
    if args.runs < 1 or args.updates < 1:
        parser.error("--runs and --updates must be >= 1")
    kw = {"runs": args.runs, "updates": args.updates, "seed": args.seed}
    if args.what == "tune":
        task_kw = {"dof": args.dof} if args.dof is not None else {}
        key = args.task + (f"_dof{args.dof}" if args.dof is not None else "")
        if args.criterion != "final":
            key += f"_{args.criterion}"
        best = {}
        for a in args.algos.split(","):
            rows = tune(args.task, a, criterion=args.criterion, **kw, **task_kw)
            best[a] = rows[0]
            io.write_json(
                pathlib.Path(args.out) / "tuning" / f"{key}_{a}.json", {"rows": rows}
            )
        print("tuned values (paste under `tuned:` in configs/algo/<name>.yaml):")
        for a, r in best.items():
            vals = ", ".join(f"{k}: {r[k]:g}" for k in ("noise", "lr", "lam") if k in r)
            print(f"  {a}: {key}: {{{vals}}}   # score {r['score']:.3f}")
        return
    if args.what == "all":
        _all(args)
        return
    {"fig6_1": fig6_1, "fig6_2": fig6_2, "fig6_3": fig6_3}[args.what](args.out, **kw)


if __name__ == "__main__":
    sys.exit(main())
