"""Reproductions of thesis section 6.4: Figs 6.1-6.3, the multi-DOF table, tuning.

Usage::

    python -m experiments.reproduce fig6_1      # reach_1dof, 15 and 2 roll-outs
    python -m experiments.reproduce fig6_2      # viapoint_1dof, all algorithms
    python -m experiments.reproduce fig6_3      # viapoint_ndof 2/10/50 DOF + table
    python -m experiments.reproduce all         # the three and results/summary.md
    python -m experiments.reproduce summary     # summary.md from the saved curves
    python -m experiments.reproduce tune --task viapoint_ndof --dof 10

Options: ``--runs 10 --updates 1000 --seed 0 --out results``. Settings are
those of ``pijax-run`` (Hydra compose of ``configs/``: the task's preset, each
algorithm's per-task tuned values of ``configs/tuned/``); runs go through
:func:`pijax.engine.run_batched`. The pieces live in :mod:`experiments.repro`.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

import jax.numpy as jnp
import numpy as np

import pijax  # noqa: F401  (XLA flags before any JAX computation)
from experiments import io
from experiments.repro import figures, metrics, optimum, report, tuning
from experiments.repro import runs as repro_runs

GRADIENT = ("reinforce", "gpomdp", "enac", "fd")
LAB_NOTE = (
    "PI2 (lab) runs PI2 as the lab's `runPI2Learning.m` does: reuse of the best "
    "roll-outs (here 10 new + 5 reused per update) and noise annealed to 0.1x "
    "over the run (the lab anneals linearly, `max(0.1, (U - i) / U)`; pijax's "
    "PI2 anneals geometrically, `decay = 0.1^(1/U)`)."
)


FINDINGS = [
    "## Where the thesis's claims hold and where not (measured, lab2010)",
    "",
    "- Roll-outs to 10 % of the initial cost do not show PI2 3x faster than the",
    "  best of REINFORCE / GPOMDP / eNAC: the initial cost is dominated by the",
    "  via-point miss (1e8 (G - y)^2), which one or two gradient steps remove.",
    "  Roll-outs to 1 % do separate the methods: on viapoint_1dof PI2 reaches",
    "  it and REINFORCE, GPOMDP and eNAC never do (FD needs 5x, PoWER never),",
    "  and at 10 DOF PI2 needs 2.8x fewer than the best gradient baseline",
    "  (GPOMDP).",
    "- PI2 with a constant noise plateaus at a level set by its noise (final",
    "  cost 5.7x the thesis's at 10 DOF, 34x at 50 DOF): the tuning on the",
    "  log-cost area over 200 updates picks a large noise. PI2 as the lab runs",
    "  it (reuse + annealing) reaches 0.73x / 0.85x / 2.7x the thesis's PI2",
    "  column at 2 / 10 / 50 DOF, the lowest cost of every algorithm at 10 and",
    "  50 DOF and tied with PoWER at 2 DOF.",
    "- The gradient methods at 50 DOF run with the 10-DOF tuned values (not",
    "  tuned at 50 DOF, for time); REINFORCE and eNAC diverge there.",
    "- reach_1dof is well conditioned under lab2010 too (Hessian condition",
    "  number 13): PI2 reaches 10 % with 3.3x fewer roll-outs than REINFORCE",
    "  (1.8x on the random draws before issue 15: this count moves with the",
    "  draws), not 10x.",
]


def _lab_overrides(updates: int) -> list[str]:
    return ["algo.rollouts=10", "algo.reuse=5", f"algo.decay={0.1 ** (1 / updates)}"]


def run_all(task, algos, n_runs, updates, seed, overrides=(), lab=True):
    """``(task, {algo: Runs})``; ``"pi2_lab"`` is PI2 with the lab's settings."""
    results, t = {}, None
    for a in algos:
        t, results[a] = repro_runs.run(task, a, n_runs, updates, seed, list(overrides))
    if lab:
        _, results["pi2_lab"] = repro_runs.run(
            task, "pi2", n_runs, updates, seed, [*overrides, *_lab_overrides(updates)]
        )
    return t, results


def _save_curves(path, results: dict) -> None:
    """The learning curves of ``results`` (``<algo>`` and ``<algo>__x``), so
    that ``summary`` rebuilds results/summary.md without rerunning."""
    arrays = {a: r.curve for a, r in results.items()}
    arrays.update({f"{a}__x": r.rollouts for a, r in results.items()})
    arrays.update({f"{a}__nan": np.asarray(r.nan_rollouts) for a, r in results.items()})
    io.write_npz(path, **arrays)


def _load_curves(path) -> dict:
    """``{algo: Curves}`` saved by :func:`_save_curves`."""
    data = np.load(path)
    return {
        k: _Curves(data[k], data[f"{k}__x"], int(data[f"{k}__nan"]))
        for k in data.files
        if "__" not in k
    }


class _Curves:
    def __init__(self, curve, rollouts, nan_rollouts):
        self.curve, self.rollouts, self.nan_rollouts = curve, rollouts, nan_rollouts

    @property
    def final(self):
        return self.curve[:, -1]


def _describe(task, results) -> dict:
    out = {"initial": task.describe(jnp.asarray(results["pi2"].theta0[0]))}
    out.update({a: task.describe(jnp.asarray(r.theta[0])) for a, r in results.items()})
    return out


def _optimum(task, results) -> float:
    """Exact optimum of the noiseless cost: Newton from the minimum-jerk fit and
    from PI2's final parameters of run 0 (N-DOF is not convex: the lower)."""
    starts = [None] + [r.theta[0] for a, r in results.items() if a.startswith("pi2")]
    return min(optimum.exact_optimum(task, s, iters=60)[0] for s in starts)


def _header(title, n_runs, updates, seed, wall) -> list[str]:
    return [
        f"# {title}",
        "",
        f"{n_runs} runs x {updates} updates, seed {seed}; wall time {wall:.0f} s "
        "(under load). Task constants: preset `lab2010` (envs/kinematic.py).",
        "",
    ]


def fig6_1(
    out, runs=10, updates=1000, seed=0, algos=("pi2",) + GRADIENT, lab=True
) -> dict:
    """Fig. 6.1: reach_1dof with 15 (a-c) and 2 (d) roll-outs per update."""
    out = pathlib.Path(out) / "fig6_1"
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    task, res = run_all("reach_1dof", algos, runs, updates, seed, lab=lab)
    opt = _optimum(task, res)
    figures.trajectories(out / "fig6_1ab.png", _describe(task, res), "reach_1dof")
    figures.learning_curves(out / "fig6_1c.png", res, "reach_1dof, 15 roll-outs", opt)
    _save_curves(out / "curves.npz", res)
    res2 = {}
    two = ["algo.rollouts=2"]
    for a in [a for a in algos if a != "enac"]:  # eNAC needs >= 11 (thesis)
        _, res2[a] = repro_runs.run("reach_1dof", a, runs, updates, seed, two)
    figures.learning_curves(out / "fig6_1d.png", res2, "reach_1dof, 2 roll-outs", opt)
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
        LAB_NOTE,
        "",
        "## (d) 2 roll-outs per update (eNAC needs at least 11, thesis 6.4.1)",
        "",
        *report.speed_table(res2, opt),
        "",
        "## Settings (configs/algo, tuned values of configs/tuned)",
        "",
        *report.settings_lines(res),
    ]
    report.write(out / "summary.md", lines)
    return {"results": res, "optimum": opt, "wall_s": wall}


def fig6_2(
    out, runs=10, updates=1000, seed=0, algos=("pi2",) + GRADIENT + ("power",), lab=True
) -> dict:
    """Fig. 6.2: viapoint_1dof, all algorithms including PoWER."""
    out = pathlib.Path(out) / "fig6_2"
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    task, res = run_all("viapoint_1dof", algos, runs, updates, seed, lab=lab)
    opt, theta_opt = optimum.exact_optimum(task)
    y_opt = task.describe(jnp.asarray(theta_opt))["y"][30, 0]
    figures.trajectories(out / "fig6_2a.png", _describe(task, res), "viapoint_1dof")
    figures.learning_curves(out / "fig6_2b.png", res, "viapoint_1dof", opt)
    _save_curves(out / "curves.npz", res)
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
        LAB_NOTE,
        "",
        "Mean y(300 ms) after learning: "
        + ", ".join(f"{figures.LABELS[a]} {v:.3f}" for a, v in y300.items()),
        "",
        "## Settings (configs/algo, tuned values of configs/tuned)",
        "",
        *report.settings_lines(res),
    ]
    report.write(out / "summary.md", lines)
    return {"results": res, "optimum": opt, "wall_s": wall}


def fig6_3(
    out,
    runs=10,
    updates=1000,
    seed=0,
    dofs=report.THESIS_DOFS,
    algos=("pi2",) + GRADIENT + ("power",),
    lab=True,
) -> dict:
    """Fig. 6.3 and the 6.4.3 table: viapoint_ndof with ``dofs`` DOF."""
    out = pathlib.Path(out) / "fig6_3"
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    by_dof, optima, sections = {}, {}, []
    for d in dofs:
        task, res = run_all(
            "viapoint_ndof", algos, runs, updates, seed, [f"task.dof={d}"], lab
        )
        by_dof[d], optima[d] = res, _optimum(task, res)
        _save_curves(out / f"curves_{d}dof.npz", res)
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
        LAB_NOTE,
        "",
        *sections,
    ]
    report.write(out / "summary.md", lines)
    return {"by_dof": by_dof, "optima": optima, "table": table, "wall_s": wall}


def _all(args) -> None:
    out = pathlib.Path(args.out)
    kw = {"runs": args.runs, "updates": args.updates, "seed": args.seed}
    fig6_1(out, **kw), fig6_2(out, **kw), fig6_3(out, **kw)
    summary(out, args)


def summary(out, args) -> None:
    """results/summary.md and rollouts_to_threshold.png from the curves the
    three figures saved (``curves*.npz``)."""
    out = pathlib.Path(out)
    named = {
        "reach_1dof": _load_curves(out / "fig6_1" / "curves.npz"),
        "viapoint_1dof": _load_curves(out / "fig6_2" / "curves.npz"),
    }
    by_dof = {
        d: _load_curves(out / "fig6_3" / f"curves_{d}dof.npz")
        for d in report.THESIS_DOFS
        if (out / "fig6_3" / f"curves_{d}dof.npz").exists()
    }
    named.update({f"viapoint_ndof {d} DOF": r for d, r in by_dof.items()})
    table = {
        t: {a: s["n10"] for a, s in report.speed(r).items()} for t, r in named.items()
    }
    budget = {t: float(next(iter(r.values())).rollouts[-1]) for t, r in named.items()}
    figures.speed_bars(out / "rollouts_to_threshold.png", table, budget)
    algos = [a for a in figures.LABELS if any(a in r for r in named.values())]
    rows = [
        "| task | " + " | ".join(figures.LABELS[a] for a in algos) + " |",
        "|---" * (1 + len(algos)) + "|",
    ]
    for t, r in named.items():
        sp = report.speed(r)
        cells = []
        for a in algos:
            if a not in sp:
                cells.append("—")
                continue
            n10, n1 = sp[a]["n10"], sp[a]["n1"]
            r10 = metrics.ratio(n10, sp["pi2"]["n10"])
            r1 = metrics.ratio(n1, sp["pi2"]["n1"])
            cells.append(
                f"{report._n(n10)} ({report._r(r10)}x) / "
                f"{report._n(n1)} ({report._r(r1)}x)"
            )
        rows.append(f"| {t} | " + " | ".join(cells) + " |")
    ndof_algos = list(next(iter(by_dof.values()))) if by_dof else []
    lines = [
        "# Thesis section 6.4 reproduced with pijax",
        "",
        f"`python -m experiments.reproduce all --runs {args.runs} --updates "
        f"{args.updates}` (or each figure, then `summary`). Task constants: "
        "preset `lab2010`, the CLMC lab's (envs/kinematic.py); tuned values: "
        "[results/tuning](tuning/README.md).",
        "",
        "## Multi-DOF table (final cost, mean ± std over runs)",
        "",
        *report.ndof_table(by_dof, ndof_algos),
        "",
        "## Roll-outs to reach 10 % / 1 % of the initial cost (ratio to PI2)",
        "",
        "Mean learning curve over runs; ratio > 1: the algorithm needs more",
        "roll-outs than PI2; never: not reached within the run.",
        "",
        "![speed](rollouts_to_threshold.png)",
        "",
        *rows,
        "",
        LAB_NOTE,
        "",
        *FINDINGS,
        "",
        "Figures: [6.1](fig6_1/summary.md), [6.2](fig6_2/summary.md), "
        "[6.3](fig6_3/summary.md).",
    ]
    report.write(out / "summary.md", lines)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m experiments.reproduce")
    parser.add_argument(
        "what", choices=["fig6_1", "fig6_2", "fig6_3", "all", "summary", "tune"]
    )
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--updates", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="results")
    parser.add_argument("--task", default="viapoint_1dof", help="tune: task name")
    parser.add_argument("--dof", type=int, default=None, help="tune: viapoint_ndof DOF")
    parser.add_argument("--algos", default="pi2,reinforce,gpomdp,enac,fd,power")
    args = parser.parse_args(argv)
    if args.runs < 1 or args.updates < 1:
        parser.error("--runs and --updates must be >= 1")
    kw = {"runs": args.runs, "updates": args.updates, "seed": args.seed}
    if args.what == "tune":
        overrides = [f"task.dof={args.dof}"] if args.dof is not None else []
        for a in args.algos.split(","):
            tuning.tune(args.task, a, overrides=overrides, **kw)
        return
    if args.what == "all":
        _all(args)
        return
    if args.what == "summary":
        summary(args.out, args)
        return
    {"fig6_1": fig6_1, "fig6_2": fig6_2, "fig6_3": fig6_3}[args.what](args.out, **kw)


if __name__ == "__main__":
    sys.exit(main())
