"""``python -m experiments.repro.tune_all TASK [overrides] [--algos a,b]``: tune
every algorithm (or those listed) on one task (the grids of ``configs/sweep``), write
``results/tuning/<task>[_dof<d>]_<algo>.json`` and print the values to put
in ``configs/tuned/<algo>_<task>.yaml``."""

from __future__ import annotations

import pathlib
import sys

import pijax  # noqa: F401  (XLA flags first)
from experiments import io
from experiments.repro import configs, tuning

ALGOS = ("reinforce", "gpomdp", "enac", "fd", "power", "pi2")


def write_readme(out=pathlib.Path("results/tuning")) -> None:
    """``results/tuning/README.md``: the chosen point of every JSON in ``out``."""
    import json

    from experiments.repro import report

    lines = [
        "# Tuning on learning speed (preset lab2010)",
        "",
        "`python -m experiments.repro.tune_all <task> [task.dof=d] [--algos ...]`:",
        "every point of the algorithm's grid (`configs/sweep/tune_viapoint*.yaml`,",
        "the grid Hydra's multirun sweeps too) in one vmapped `run_batched` call",
        "with common random numbers, 1 run x 200 updates; score: area under the",
        "log-cost curve (mean of log(cost / initial)). `n10`: roll-outs to 10 % of",
        "the initial cost. `edge`: the chosen value is the smallest or largest of",
        "its grid axis.",
        "",
        "| task | algorithm | chosen | score (log AUC) | n10 | final | edge |",
        "|---|---|---|---|---|---|---|",
    ]
    for path in sorted(out.glob("*.json")):
        key, algo = path.stem.rsplit("_", 1)
        rows = json.loads(path.read_text())["rows"]
        best = rows[0]
        names = [k for k in ("noise", "lr", "lam") if k in best]
        chosen = ", ".join(f"{k}={best[k]:g}" for k in names)
        edge = ", ".join(tuning.on_edge(configs.grid(algo), best)) or "—"
        lines.append(
            f"| {key} | {algo} | {chosen} | {float(best['auc']):.3f} | "
            f"{report._n(float(best['n10']))} | {float(best['final']):.4g} | {edge} |"
        )
    report.write(out / "README.md", lines)


def main(argv=None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    if argv == ["--readme"]:
        write_readme()
        return
    algos = ALGOS
    if "--algos" in argv:
        i = argv.index("--algos")
        algos, argv = tuple(argv[i + 1].split(",")), argv[:i] + argv[i + 2 :]
    task, overrides = argv[0], argv[1:]
    dof = [o.split("=")[1] for o in overrides if o.startswith("task.dof=")]
    key = task + (f"_dof{dof[0]}" if dof else "")
    out = pathlib.Path("results/tuning")
    for algo in algos:
        rows = tuning.tune(task, algo, overrides=overrides)
        io.write_json(out / f"{key}_{algo}.json", {"rows": rows})
        best = rows[0]
        vals = ", ".join(
            f"{k}: {best[k]:g}" for k in ("noise", "lr", "lam") if k in best
        )
        edge = tuning.on_edge(configs.grid(algo), best)
        print(f"TUNED {algo} {key}: {{{vals}}}  edge={edge}", flush=True)


if __name__ == "__main__":
    main()
