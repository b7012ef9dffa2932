"""Beyond the thesis: PI2 against PI2-CMA, PI^BB and CMA-ES on every episodic task.

Usage::

    python -m pijax.experiments.compare_beyond                      # all tasks
    python -m pijax.experiments.compare_beyond --tasks reach_1dof --runs 2 --updates 50
    python -m pijax.experiments.compare_beyond --out results/beyond_thesis

Every (task, algorithm) pair runs with the settings ``pijax-run`` would use
(``configs/task/*.yaml``, ``configs/algo/*.yaml`` with ``configs/tuned/``
values), ``runs`` independent runs vmapped by :func:`pijax.engine.run_batched`
under the same seed (the same initial parameters for every algorithm). Writes,
atomically, ``README.md`` (the table), ``metrics.json`` and one learning-curve
figure per task into ``--out``. Tasks registered later (``gap_jump``) join
the comparison when they appear in ``envs.TASKS`` (see :data:`TASKS`).

Columns: roll-outs until the mean noiseless cost first falls to 10 % and 1 %
of the initial cost and to 1.1x the best final mean cost of any algorithm on
that task (the 1-DOF via-point's optimum is above 10 % of its initial cost),
the final cost (mean ± std over runs), and the wall time per update of all
runs together, timed on the second half of the updates (the first half
includes compilation).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import time

import jax.numpy as jnp
import numpy as np
from pijax.experiments.kit.configs import load
from pijax.experiments.kit.report import THESIS_TABLE
from pijax.runner import io, plots
from pijax.runner.registry import get_algorithm

from pijax import engine, envs

ALGOS = ("pi2", "pi2_cma", "pibb", "cmaes")
LABELS = {a: plots.ALGO_LABELS[a] for a in ALGOS}
# (label, task name, task overrides, updates (None: the task's), runs per
# algorithm (default --runs)). Kept small for a shared 2-core machine; the
# 50-DOF CMA-ES (a full 500 x 500 covariance, one eigendecomposition per
# update) runs once. gap_jump joins once it is registered.
TASKS = (
    ("reach_1dof", "reach_1dof", {}, None, {}),
    ("viapoint_1dof", "viapoint_1dof", {}, None, {}),
    ("viapoint_ndof 2 DOF", "viapoint_ndof", {"dof": 2}, None, {}),
    ("viapoint_ndof 10 DOF", "viapoint_ndof", {"dof": 10}, 300, {}),
    ("viapoint_ndof 50 DOF", "viapoint_ndof", {"dof": 50}, 100, {"cmaes": 1}),
    ("arm3_waypoints", "arm3_waypoints", {}, None, {}),
    ("gap_jump", "gap_jump", {}, None, {}),
    ("rhythmic_viapoint", "rhythmic_viapoint", {}, None, {}),
)
THESIS_DOF = {2: 0, 10: 1, 50: 2}
FRACTIONS = (0.1, 0.01)
NEAR_BEST = 1.1  # roll-outs to NEAR_BEST x the best final mean cost of the task


def run_pair(task_name, algo, task_kw, runs, updates, seed):
    """One algorithm on one task; returns a dict of numbers (curves as arrays)."""
    # the settings of ``pijax-run task=<task> algo=<algo>`` (tuned files included)
    overrides = [f"task.{k}={v}" for k, v in task_kw.items()]
    if updates:  # the run length PI2's linear annealing spans
        overrides.append(f"updates={int(updates)}")
    task_cfg, algo_cfg = load(task_name, algo, overrides)
    task = envs.make_task(task_name, **task_cfg)
    learner, params = get_algorithm(algo).build(algo_cfg, task)
    updates = int(updates or task_cfg["updates"])
    half = max(1, updates // 2)
    marks = []

    def on_chunk(rs):
        marks.append((rs.done, time.perf_counter()))

    res = engine.run_batched(
        learner,
        task,
        params,
        seed=seed,
        runs=runs,
        updates=updates,
        chunk=half,
        on_chunk=on_chunk,
    )
    (d1, t1), (d2, t2) = marks[0], marks[1] if len(marks) > 1 else marks[0]
    per_update = (t2 - t1) / max(d2 - d1, 1) if d2 > d1 else float("nan")
    curve = res.curve
    mean = curve.mean(axis=0)
    return {
        "rollouts": res.rollouts,
        "mean": mean,
        "std": curve.std(axis=0),
        "initial": float(mean[0]),
        "final": curve[:, -1],
        "to_fraction": {
            f: threshold_rollouts(res.rollouts, mean, f * mean[0]) for f in FRACTIONS
        },
        "s_per_update": per_update,
        "wall_s": res.final.wall_time_s,
        "nan_rollouts": int(res.final.nan_rollouts.sum()),
        "updates": updates,
        "runs": runs,
        "rollouts_per_update": learner.n_new_rollouts,
        "described": {  # run 0, for trajectory figures (not written to JSON)
            "initial": task.describe(jnp.asarray(res.theta0[0])),
            f"after {updates} updates": task.describe(jnp.asarray(res.theta[0])),
        },
    }


def threshold_rollouts(rollouts, mean, threshold) -> float:
    """First roll-out count with ``mean <= threshold`` (``inf``: never)."""
    hit = np.nonzero(mean <= threshold)[0]
    return float(rollouts[hit[0]]) if hit.size else float("inf")


def _fmt_rollouts(x: float, total: int) -> str:
    return f"never in {total}" if not np.isfinite(x) else f"{int(x)}"


def thesis_pi2(task_name: str, task_kw: dict) -> str:
    dof = task_kw.get("dof")
    if task_name == "viapoint_ndof" and dof in THESIS_DOF:
        m, s = THESIS_TABLE["pi2"][THESIS_DOF[dof]]
        return f"{m} ± {s}"
    return "—"


def near_best(per_algo: dict) -> dict:
    """Roll-outs of each algorithm to ``NEAR_BEST`` x the task's best final mean."""
    best = min(np.mean(r["final"]) for r in per_algo.values())
    return {
        a: threshold_rollouts(r["rollouts"], r["mean"], NEAR_BEST * best)
        for a, r in per_algo.items()
    }


def table(results: dict) -> list[str]:
    lines = [
        "| task | algorithm | K | runs x updates | initial cost | roll-outs to 10 % "
        "| roll-outs to 1 % | roll-outs to 1.1x best | final cost "
        "| s / update (all runs) | thesis PI2 final |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, per_algo in results.items():
        near = near_best(per_algo)
        for algo, r in per_algo.items():
            total = r["updates"] * r["rollouts_per_update"]
            fin = np.asarray(r["final"])
            lines.append(
                f"| {label} | {LABELS[algo]} | {r['rollouts_per_update']} | "
                f"{r['runs']} x {r['updates']} | {r['initial']:.4g} | "
                f"{_fmt_rollouts(r['to_fraction'][0.1], total)} | "
                f"{_fmt_rollouts(r['to_fraction'][0.01], total)} | "
                f"{_fmt_rollouts(near[algo], total)} | "
                f"{fin.mean():.4g} ± {fin.std():.2g} | {r['s_per_update']:.2g} | "
                f"{r['thesis'] if algo == 'pi2' else ''} |"
            )
    return lines


def finding(results: dict) -> list[str]:
    """Stulp & Sigaud's claim, PI^BB at least as fast as PI2, task by task."""
    lines = [
        "| task | measure | PI2 | PI^BB | PI^BB at least as fast | final PI^BB / PI2 |",
        "|---|---|---|---|---|---|",
    ]
    for label, per_algo in results.items():
        if "pi2" not in per_algo or "pibb" not in per_algo:
            continue
        a, b = per_algo["pi2"], per_algo["pibb"]
        total = a["updates"] * a["rollouts_per_update"]
        # the most stringent measure either reaches: 1 %, 10 %, 1.1x best
        near = near_best(per_algo)
        options = (
            ("1 % of initial", a["to_fraction"][0.01], b["to_fraction"][0.01]),
            ("10 % of initial", a["to_fraction"][0.1], b["to_fraction"][0.1]),
            ("1.1x best final", near["pi2"], near["pibb"]),
        )
        reached = [o for o in options if np.isfinite(o[1]) or np.isfinite(o[2])]
        measure, xa, xb = (reached or options[-1:])[0]
        verdict = "yes" if xb <= xa else "no"
        if not (np.isfinite(xa) or np.isfinite(xb)):
            verdict = "neither reaches it"
        ratio = np.mean(b["final"]) / np.mean(a["final"])
        lines.append(
            f"| {label} | roll-outs to {measure} | {_fmt_rollouts(xa, total)} | "
            f"{_fmt_rollouts(xb, total)} | {verdict} | {ratio:.2f} |"
        )
    return lines


def rhythmic_figure(path, per_algo: dict) -> None:
    """(y1, y2) paths and y2(t) of run 0 before and after learning, with G."""
    fig, (ax_p, ax_t) = plots.plt.subplots(1, 2, figsize=(11, 4.5))
    first = True
    for algo, r in per_algo.items():
        for stage, d in r["described"].items():
            if stage == "initial" and not first:
                continue
            label = "initial (imitation)" if stage == "initial" else LABELS[algo]
            style = plots.ALGO_STYLES["initial" if stage == "initial" else algo]
            ax_p.plot(d["y"][:, 0], d["y"][:, 1], label=label, lw=1, **style)
            ax_t.plot(d["t"], d["y"][:, 1], label=label, lw=1, **style)
        first = False
    d = next(iter(per_algo.values()))["described"]["initial"]
    via, idx = d["via"], d["via_states"]
    ax_p.plot([via[0]], [via[1]], "kx", ms=10, mew=2, label="G")
    ax_t.plot(d["t"][idx], np.full(len(idx), via[1]), "kx", ms=10, mew=2)
    ax_p.set(xlabel="y1", ylabel="y2", aspect="equal", title="path (run 0)")
    ax_t.set(xlabel="time [s]", ylabel="y2", title="y2 and G once per cycle")
    ax_p.legend(fontsize=8)
    plots.save_figure(fig, path)


def load_metrics(path) -> dict:
    """Results as :func:`main` holds them, from a ``metrics.json`` it wrote."""

    data = json.loads(pathlib.Path(path).read_text())
    for per_algo in data.values():
        for r in per_algo.values():
            # io.write_json stores inf / nan as strings
            r["mean"] = np.asarray(r["mean"], float)
            r["final"] = np.asarray(r["final"], float)
            r["s_per_update"] = float(r["s_per_update"])
            r["rollouts"] = np.arange(len(r["mean"])) * r["rollouts_per_update"]
            r["to_fraction"] = {float(k): float(v) for k, v in r["to_fraction"].items()}
    return data


def write_tables(out: pathlib.Path, results: dict, header: str) -> str:
    body = "\n".join(
        [
            header,
            "",
            *table(results),
            "",
            "## Stulp & Sigaud's finding: PI^BB at least as fast as PI2?",
            "",
            *finding(results),
            "",
        ]
    )
    tmp = out / ".table.md.tmp"  # README.md is written by hand from this table
    tmp.write_text(body)
    os.replace(tmp, out / "table.md")
    return body


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/beyond_thesis")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--updates", type=int, default=None, help="override all tasks")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tasks", nargs="*", default=None, help="labels or task names")
    ap.add_argument("--algos", nargs="*", default=list(ALGOS))
    ap.add_argument(
        "--tables-from",
        nargs="*",
        default=None,
        help="only rebuild table.md in --out from these metrics.json files",
    )
    args = ap.parse_args(argv)
    if args.tables_from:
        out = pathlib.Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        merged = {}
        for path in args.tables_from:
            merged.update(load_metrics(path))
        print(write_tables(out, merged, f"Tables from {', '.join(args.tables_from)}."))
        return
    if args.runs < 1:
        raise SystemExit("compare_beyond: error: --runs must be >= 1")
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, dict] = {}
    t_start = time.perf_counter()
    for label, name, kw, updates, runs in TASKS:
        if name not in envs.TASKS:
            print(f"skip {label}: task {name!r} is not registered")
            continue
        if args.tasks and label not in args.tasks and name not in args.tasks:
            continue
        per_algo = {}
        for algo in args.algos:
            t0 = time.perf_counter()
            n_runs = min(runs.get(algo, args.runs), args.runs)
            r = run_pair(name, algo, kw, n_runs, args.updates or updates, args.seed)
            r["thesis"] = thesis_pi2(name, kw)
            per_algo[algo] = r
            print(
                f"{label:22s} {algo:8s} final {np.mean(r['final']):.4g} "
                f"10%: {r['to_fraction'][0.1]} 1%: {r['to_fraction'][0.01]} "
                f"({time.perf_counter() - t0:.0f} s)",
                flush=True,
            )
        results[label] = per_algo
        curves = {
            LABELS[a]: {
                "rollouts": r["rollouts"],
                "mean": r["mean"],
                "std": r["std"],
                "algo": a,
            }
            for a, r in per_algo.items()
        }
        slug = label.replace(" ", "_")
        plots.plot_learning_curve(out / f"{slug}.png", curves, title=label)
        if name == "rhythmic_viapoint":
            rhythmic_figure(out / f"{slug}_paths.png", per_algo)
    wall = time.perf_counter() - t_start
    io.write_json(
        out / "metrics.json",
        {
            label: {
                a: {
                    k: v
                    for k, v in r.items()
                    if k not in ("rollouts", "std", "described")
                }
                | {"to_fraction": {str(f): x for f, x in r["to_fraction"].items()}}
                for a, r in per_algo.items()
            }
            for label, per_algo in results.items()
        },
    )
    header = (
        f"`python -m pijax.experiments.compare_beyond --runs {args.runs}"
        + (f" --updates {args.updates}" if args.updates else "")
        + f" --seed {args.seed}`: {wall:.0f} s wall time."
    )
    print(write_tables(out, results, header))


if __name__ == "__main__":
    main()
