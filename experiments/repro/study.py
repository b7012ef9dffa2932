"""Thesis section 6.4, Figs 6.1-6.3 and the multi-DOF table: the runs, the
figures and each figure's ``summary.md`` (:mod:`pijax.experiments.repro`).

Settings are those of ``pijax-run`` (Hydra compose of ``configs/``: the
task's preset, each algorithm's per-task tuned values of ``configs/tuned/``);
runs go through :func:`pijax.engine.run_batched` (:mod:`pijax.experiments.kit`).
"""

from __future__ import annotations

import pathlib
import time

import jax.numpy as jnp
import numpy as np
from pijax.experiments.kit import figures, optimum, report
from pijax.experiments.kit import runs as repro_runs
from pijax.runner import io

import pijax  # noqa: F401  (XLA flags before any JAX computation)

GRADIENT = ("reinforce", "gpomdp", "enac", "fd")
BASELINES = ("reinforce", "gpomdp", "enac")  # the thesis's claims name these
PI2S = ("pi2", "pi2_literal")
PI2_NOTE = (
    "PI2 is pijax's default, PI2 as the lab's `runPI2Learning.m` runs it: 10 "
    "new + 5 reused roll-outs per update and the exploration std annealed "
    "linearly, `max(0.1, (U - n - 1) / U)`; PI2 (literal) is Table 6.1 read "
    "literally (`algo=pi2_literal`: 15 new roll-outs, constant noise)."
)
# Fig. 6.1d: 2 new roll-outs per update. The thesis's own remedy for the
# fluctuation it shows (6.4.1: "adding the optimal trajectory from the previous
# parameter update as one of the roll-outs") is PI2's reuse of the best one.
TWO_ROLLOUTS = {"pi2": ["algo.rollouts=2", "algo.reuse=1"]}


def run_all(task, algos, n_runs, updates, seed, overrides=()):
    """``(task, {algo: Runs})``."""
    results, t = {}, None
    for a in algos:
        t, results[a] = repro_runs.run(task, a, n_runs, updates, seed, list(overrides))
    return t, results


VIA_KEYS = ("via_error", "via_error_m", "final_position_error")


def _save_curves(path, results: dict, task=None) -> None:
    """The learning curves of ``results`` (``<algo>``, ``<algo>__x``, ...) and,
    with ``task``, each run's via-point / end-point error (``<algo>__m_<key>``),
    so that ``summary`` rebuilds results/summary.md without rerunning."""
    arrays = {a: r.curve for a, r in results.items()}
    arrays.update({f"{a}__x": r.rollouts for a, r in results.items()})
    arrays.update({f"{a}__nan": np.asarray(r.nan_rollouts) for a, r in results.items()})
    if task is not None and hasattr(task, "metrics"):
        for a, r in results.items():
            per_run = [task.metrics(np.asarray(th)) for th in r.theta]
            for key in VIA_KEYS:
                if key in per_run[0]:
                    arrays[f"{a}__m_{key}"] = np.asarray(
                        [float(m[key]) for m in per_run]
                    )
    io.write_npz(path, **arrays)


def _load_curves(path) -> dict:
    """``{algo: Curves}`` saved by :func:`_save_curves`."""
    data = np.load(path)
    out = {}
    for k in data.files:
        if "__" in k:
            continue
        m = {
            f.split("__m_")[1]: data[f] for f in data.files if f.startswith(f"{k}__m_")
        }
        out[k] = _Curves(data[k], data[f"{k}__x"], int(data[f"{k}__nan"]), m)
    return out


class _Curves:
    def __init__(self, curve, rollouts, nan_rollouts, task_metrics=None):
        self.curve, self.rollouts, self.nan_rollouts = curve, rollouts, nan_rollouts
        self.task_metrics = task_metrics or {}

    @property
    def final(self):
        return self.curve[:, -1]


def _describe(task, results) -> dict:
    out = {"initial": task.describe(jnp.asarray(results["pi2"].theta0[0]))}
    out.update({a: task.describe(jnp.asarray(r.theta[0])) for a, r in results.items()})
    return out


def _optima(task, results) -> list:
    """Exact optima ``(cost, theta)`` of the noiseless cost: Newton from the
    minimum-jerk fit and from PI2's final parameters of run 0."""
    starts = [None] + [r.theta[0] for a, r in results.items() if a.startswith("pi2")]
    return [optimum.exact_optimum(task, s, iters=60) for s in starts]


def _optimum(task, results) -> float:
    """The lowest of :func:`_optima` (N-DOF is not convex)."""
    return min(c for c, _ in _optima(task, results))


def _optimum_theta(task, results):
    return min(_optima(task, results), key=lambda o: o[0])[1]


def _header(title, n_runs, updates, seed, wall) -> list[str]:
    return [
        f"# {title}",
        "",
        f"{n_runs} runs x {updates} updates, seed {seed}; wall time {wall:.0f} s "
        "(under load). Task constants: preset `lab2010` (envs/kinematic.py).",
        "",
    ]


def _settings(res) -> list[str]:
    return [
        "## Settings (configs/algo, tuned values of configs/tuned)",
        "",
        *report.settings_lines(res),
    ]


def fig6_1(out, runs=10, updates=1000, seed=0, algos=PI2S + GRADIENT) -> dict:
    """Fig. 6.1: reach_1dof with 15 (a-c) and 2 (d) roll-outs per update."""
    out = pathlib.Path(out) / "fig6_1"
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    task, res = run_all("reach_1dof", algos, runs, updates, seed)
    opt = _optimum(task, res)
    figures.trajectories(out / "fig6_1ab.png", _describe(task, res), "reach_1dof")
    figures.learning_curves(out / "fig6_1c.png", res, "reach_1dof, 15 roll-outs", opt)
    _save_curves(out / "curves.npz", res, task)
    res2 = {}
    for a in [a for a in algos if a != "enac"]:  # eNAC needs >= 11 (thesis)
        two = TWO_ROLLOUTS.get(a, ["algo.rollouts=2"])
        _, res2[a] = repro_runs.run("reach_1dof", a, runs, updates, seed, two)
    figures.learning_curves(out / "fig6_1d.png", res2, "reach_1dof, 2 roll-outs", opt)
    _save_curves(out / "curves_2rollouts.npz", res2)
    y_end = {
        a: float(np.mean(task.describe(jnp.asarray(r.theta[0]))["y"][-1, 0]))
        for a, r in res.items()
    }
    y_opt = float(task.describe(jnp.asarray(_optimum_theta(task, res)))["y"][-1, 0])
    wall = time.perf_counter() - t0
    lines = [
        *_header(
            "Fig. 6.1: 1-DOF reach (thesis 6.4.1, eq. 6.28)", runs, updates, seed, wall
        ),
        "![a,b](fig6_1ab.png) ![c](fig6_1c.png) ![d](fig6_1d.png)",
        "",
        f"Exact optimum of the noiseless cost: {opt:.5g}.",
        "",
        "## (c) 15 roll-outs per update",
        "",
        *report.speed_table(res, opt),
        "",
        PI2_NOTE,
        "",
        "End point y(0.5 s) of the learned reach (run 0): "
        + ", ".join(f"{figures.LABELS[a]} {v:.3f}" for a, v in y_end.items())
        + f"; of the exact optimum: {y_opt:.3f} (the goal g = 1 is charged "
        "by eq. 6.28's 1e5 (g - y_N)^2 against the acceleration and parameter "
        "costs: the optimum itself stops short of it).",
        "",
        "## (d) 2 roll-outs per update (eNAC needs at least 11, thesis 6.4.1)",
        "",
        "PI2: 2 new roll-outs plus the best one of the previous update (the "
        "thesis's remedy, 6.4.1) and the linear annealing; PI2 (literal): 2 new "
        "roll-outs, constant noise.",
        "",
        *report.speed_table(res2, opt),
        "",
        *_settings(res),
    ]
    report.write(out / "summary.md", lines)
    return {"results": res, "optimum": opt, "wall_s": wall}


def fig6_2(
    out, runs=10, updates=1000, seed=0, algos=PI2S + GRADIENT + ("power",)
) -> dict:
    """Fig. 6.2: viapoint_1dof, all algorithms including PoWER."""
    out = pathlib.Path(out) / "fig6_2"
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    task, res = run_all("viapoint_1dof", algos, runs, updates, seed)
    opt, theta_opt = optimum.exact_optimum(task)
    y_opt = task.describe(jnp.asarray(theta_opt))["y"][30, 0]
    figures.trajectories(out / "fig6_2a.png", _describe(task, res), "viapoint_1dof")
    figures.learning_curves(out / "fig6_2b.png", res, "viapoint_1dof", opt)
    _save_curves(out / "curves.npz", res, task)
    wall = time.perf_counter() - t0
    y300 = {
        a: float(
            np.mean([task.describe(jnp.asarray(th))["y"][30, 0] for th in r.theta])
        )
        for a, r in res.items()
    }
    lines = [
        *_header(
            "Fig. 6.2: 1-DOF via-point (thesis 6.4.2, eq. 6.29)",
            runs,
            updates,
            seed,
            wall,
        ),
        "![a](fig6_2a.png) ![b](fig6_2b.png)",
        "",
        f"Exact optimum of the noiseless cost: {opt:.5g}, passing y(300 ms) = "
        f"{y_opt:.3f} (G = 0.25).",
        "",
        *report.speed_table(res, opt),
        "",
        PI2_NOTE,
        "",
        "Mean y(300 ms) after learning: "
        + ", ".join(f"{figures.LABELS[a]} {v:.3f}" for a, v in y300.items()),
        "",
        *_settings(res),
    ]
    report.write(out / "summary.md", lines)
    return {"results": res, "optimum": opt, "wall_s": wall}


def fig6_3(
    out,
    runs=10,
    updates=1000,
    seed=0,
    dofs=report.THESIS_DOFS,
    algos=PI2S + GRADIENT + ("power",),
) -> dict:
    """Fig. 6.3 and the 6.4.3 table: viapoint_ndof with ``dofs`` DOF."""
    out = pathlib.Path(out) / "fig6_3"
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    by_dof, optima, sections = {}, {}, []
    for d in dofs:
        task, res = run_all(
            "viapoint_ndof", algos, runs, updates, seed, [f"task.dof={d}"]
        )
        by_dof[d], optima[d] = res, _optimum(task, res)
        _save_curves(out / f"curves_{d}dof.npz", res, task)
        figures.ndof(
            out / f"fig6_3_{d}dof.png", res, _describe(task, res), d, optima[d]
        )
        sections += [
            f"## {d} DOF",
            "",
            f"![{d} DOF](fig6_3_{d}dof.png)",
            "",
            f"Exact (local) optimum of the noiseless cost: {optima[d]:.5g}.",
            "",
            *report.speed_table(res, optima[d]),
            "",
            *report.settings_lines(res),
            "",
        ]
    wall = time.perf_counter() - t0
    table = report.ndof_table(by_dof, list(by_dof[dofs[0]]))
    opt_line = "Exact optima of the noiseless cost: " + ", ".join(
        f"{d} DOF {optima[d]:.5g}" for d in dofs
    )
    lines = [
        *_header(
            "Fig. 6.3 and table: multi-DOF via-point (thesis 6.4.3)",
            runs,
            updates,
            seed,
            wall,
        ),
        "## Final cost, mean ± std over runs, beside the thesis's",
        "",
        *table,
        "",
        opt_line + ".",
        "",
        PI2_NOTE,
        "",
        *sections,
    ]
    report.write(out / "summary.md", lines)
    return {"by_dof": by_dof, "optima": optima, "table": table, "wall_s": wall}
