"""``python -m pijax.experiments.repro.tune_all TASK [overrides] [--algos a,b]``: tune
every algorithm (or those listed) on one task by the rule of
:mod:`pijax.experiments.repro.tuning` (the grids of ``configs/sweep``, widened where
the chosen value sits on an edge), write
``results/tuning/<task>[_dof<d>]_<algo>.json`` and print the values to put in
``configs/tuned/<algo>_<task>.yaml``. ``--readme`` rewrites
``results/tuning/README.md`` and ``--configs`` the tuned files of the kinematic
tasks from the JSON files (a value equal to the composed default it overrides
is left out, as a comment, and printed: one statement per default)."""

from __future__ import annotations

import json
import pathlib
import sys

from pijax.experiments.kit import configs, report
from pijax.experiments.repro import tuning
from pijax.runner import io

import pijax  # noqa: F401  (XLA flags first)

ALGOS = ("reinforce", "gpomdp", "enac", "fd", "power", "pi2", "pi2_literal")
NAMES = ("noise", "lr", "lam")


def write_readme(out=pathlib.Path("results/tuning")) -> None:
    """``results/tuning/README.md``: the chosen point of every JSON in ``out``."""
    lines = [
        "# Tuning on the final cost (preset lab2010)",
        "",
        "`python -m pijax.experiments.repro.tune_all <task> [task.dof=d]"
        " [--algos ...]`.",
        "The rule, fixed before looking at any outcome (issue 29; code:",
        "`experiments/repro/tuning.py`):",
        "",
        "- every point of the algorithm's grid (`configs/sweep/tune_viapoint*.yaml`,",
        "  the grid Hydra's multirun sweeps too) runs the task's full run",
        f"  (1000 updates) in one vmapped `run_batched` call, {tuning.TUNE_RUNS} runs",
        "  per point (at 50 DOF 1 run per point, `--runs 1`: time on 2 cores; fixed",
        "  before the 50-DOF runs), common random numbers (every point sees the",
        "  same initial parameters and exploration keys);",
        "- score (lower is better): the final cost, the mean over runs of the mean",
        f"  noiseless cost over the last {tuning.FINAL_FRACTION:.0%} of the updates;",
        f"- points within {tuning.TIE - 1:.0%} of the best score are tied; among",
        "  them the one whose mean curve settles first (stays within",
        f"  {tuning.SETTLE:g}x of the best score) wins;",
        "- a point with a non-finite roll-out or a final cost above its initial",
        "  cost is unstable and ranks last;",
        "- a chosen value on an edge of its grid axis widens that axis by one step",
        "  (the ratio of its last two values) until it is inside",
        f"  (at most {tuning.MAX_WIDEN} steps); `edge` lists what is still on one.",
        "",
        "Every method is tuned at every task and DOF count it is run at.",
        "",
        "| task | algorithm | chosen | score (final) | settle (roll-outs) | points "
        "| runs | edge |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for path in sorted(out.glob("*.json")):
        data = json.loads(path.read_text())
        if "points" not in data:
            continue
        key, algo = data["key"], data["algo"]
        best = data["rows"][0]
        chosen = ", ".join(f"{k}={best[k]:g}" for k in NAMES if k in best)
        edge = ", ".join(tuning.on_edge(data["points"], best)) or "—"
        lines.append(
            f"| {key} | {algo} | {chosen} | {float(best['score']):.4g} | "
            f"{report._n(float(best['settle']))} | {len(data['points'])} | "
            f"{data.get('runs', tuning.TUNE_RUNS)} | {edge} |"
        )
    report.write(out / "README.md", lines)


TUNED = configs.CONFIGS / "tuned"
HEADER = """# @package algo
# {algo} on {task}: tuned values, applied through the root config's
# defaults list (optional tuned: ${{algo}}_${{task}}); command-line overrides win.
# WRITTEN by `python -m pijax.experiments.repro.tune_all --configs` from
# results/tuning/{task}*_{algo}.json (rule: results/tuning/README.md).
"""


def _value(v: float) -> str:
    """A YAML float (a dot in the mantissa: YAML 1.1 reads ``1e-05`` as text)."""
    txt = f"{v:.6g}"
    if "e" in txt:
        mantissa, exponent = txt.split("e")
        return (
            f"{float(mantissa):.6g}".rstrip(".")
            + ("" if "." in mantissa else ".0")
            + f"e{exponent}"
        )
    return txt if "." in txt else f"{txt}.0"


def inherited(algo: str, task: str, dof: str = "") -> dict:
    """The ``algo`` node that ``pijax-run algo=<algo> task=<task>
    [task.dof=<dof>]`` composes without its tuned file: the values a tuned
    file overrides (the library's base, the algorithm file, the task's)."""
    overrides = ["~tuned"] + ([f"task.dof={dof}"] if dof else [])
    return configs.load(task, algo, overrides)[1]


def deviations(values: dict, default: dict) -> tuple[dict, list[str]]:
    """``(kept, skipped)``: the tuned ``values`` that differ from the composed
    ``default`` they override, and the names of those equal to it (numbers by
    value: ``1`` equals ``1.0``), which a tuned file must not restate (one
    statement per default, ``tests/test_config_nodes.py``)."""
    kept, skipped = {}, []
    for key, value in values.items():
        was = default.get(key)
        number = isinstance(was, int | float) and not isinstance(was, bool)
        if number and float(was) == float(value):
            skipped.append(key)
        else:
            kept[key] = value
    return kept, skipped


SKIPPED = "# {key}: {value} (tuned, equal to the inherited default: not restated)\n"


def _per_dof(by_dof: dict, fallback: dict, same: set) -> str:
    """The per-DOF table and the keys that read it, the keys in ``same`` (equal
    to the default at every DOF count) as comments."""
    text = ""
    if set(fallback) - same:
        text += "per_dof:  # by task.dof; other DOF counts take the 10-DOF values\n"
        for d in sorted(by_dof, key=int):
            vals = ", ".join(
                f"{k}: {_value(v)}" for k, v in by_dof[d].items() if k not in same
            )
            text += f"  dof{d}: {{{vals}}}\n"
    for k, v in fallback.items():
        if k in same:
            text += SKIPPED.format(key=k, value=_value(v))
        else:
            text += (
                f"{k}: ${{oc.select:algo.per_dof.dof${{task.dof}}.{k},{_value(v)}}}\n"
            )
    return text


def write_configs(
    out=pathlib.Path("results/tuning"), tuned=TUNED, default=inherited
) -> list:
    """``configs/tuned/<algo>_<task>.yaml`` of the kinematic tasks from the
    JSON files (per DOF count for viapoint_ndof; other DOF counts take the
    10-DOF values). A tuned value equal to the composed default it overrides
    (``default(algo, task, dof)``, :func:`inherited`) is not written as a key
    but as a comment saying so, and printed; for a per-DOF table, a key whose
    value equals the default at every DOF count. Returns the paths written."""
    chosen: dict = {}
    for path in sorted(out.glob("*.json")):
        data = json.loads(path.read_text())
        if "points" not in data:
            continue
        best = data["rows"][0]
        task, _, dof = data["key"].partition("_dof")
        vals = {k: float(best[k]) for k in NAMES if k in best}
        chosen.setdefault((data["algo"], task), {})[dof] = vals
    written = []
    for (algo, task), by_dof in sorted(chosen.items()):
        text = HEADER.format(algo=algo, task=task)
        skipped = {
            d: deviations(vals, default(algo, task, d))[1] for d, vals in by_dof.items()
        }
        same = set.intersection(*(set(names) for names in skipped.values()))
        # the values of a single file, or a per-DOF file's fallback
        fallback = by_dof.get("", by_dof.get("10", next(iter(by_dof.values()))))
        if "" in by_dof:
            for k, v in by_dof[""].items():
                line = SKIPPED if k in same else "{key}: {value}\n"
                text += line.format(key=k, value=_value(v))
        else:
            text += _per_dof(by_dof, fallback, same)
        path = tuned / f"{algo}_{task}.yaml"
        for k in sorted(same):
            print(
                f"{path.name}: {k} not written, equal to the composed default "
                f"({_value(fallback[k])})"
            )
        path.write_text(text)
        written.append(path)
    return written


def main(argv=None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    if argv == ["--readme"]:
        write_readme()
        return
    if argv == ["--configs"]:
        for path in write_configs():
            print(path)
        return
    algos, runs = ALGOS, tuning.TUNE_RUNS
    if "--runs" in argv:  # 50 DOF: 1 run per point (time on 2 cores)
        i = argv.index("--runs")
        runs, argv = int(argv[i + 1]), argv[:i] + argv[i + 2 :]
    if "--algos" in argv:
        i = argv.index("--algos")
        algos, argv = tuple(argv[i + 1].split(",")), argv[:i] + argv[i + 2 :]
    task, overrides = argv[0], argv[1:]
    dof = [o.split("=")[1] for o in overrides if o.startswith("task.dof=")]
    key = task + (f"_dof{dof[0]}" if dof else "")
    out = pathlib.Path("results/tuning")
    for algo in algos:
        rows, points = tuning.tune(task, algo, runs=runs, overrides=overrides)
        io.write_json(
            out / f"{key}_{algo}.json",
            {"key": key, "algo": algo, "runs": runs, "rows": rows, "points": points},
        )
        best = rows[0]
        vals = ", ".join(f"{k}: {best[k]:g}" for k in NAMES if k in best)
        edge = tuning.on_edge(points, best)
        print(f"TUNED {algo} {key}: {{{vals}}}  edge={edge}", flush=True)


if __name__ == "__main__":
    main()
