"""Markdown tables of the reproductions (atomic writes)."""

from __future__ import annotations

import pathlib

import numpy as np
from pijax.experiments.kit import metrics
from pijax.experiments.kit.figures import LABELS
from pijax.runner import io

# thesis 6.4.3 table: final cost mean, std for 2, 10, 50 DOF
THESIS_TABLE = {
    "pi2": ((98000, 5000), (15700, 1300), (2800, 150)),
    "reinforce": ((125000, 2000), (22000, 700), (19500, 24000)),
    "gpomdp": ((128000, 2000), (28000, 23000), (27000, 40000)),
    "enac": ((113000, 10000), (48000, 8000), (22000, 2000)),
}
THESIS_DOFS = (2, 10, 50)


def fmt(m: float, s: float | None = None) -> str:
    if not np.isfinite(m):
        return "diverged"
    big = abs(m) >= 1e7 or (s is not None and np.isfinite(s) and abs(s) >= 1e7)
    txt = f"{m:.3g}" if big or abs(m) < 100 else f"{m:.0f}"
    if s is None or not np.isfinite(s):
        return txt
    return txt + (f" ± {s:.0f}" if 100 <= abs(m) and not big else f" ± {s:.2g}")


def _n(n: float) -> str:
    return f"{n:.0f}" if np.isfinite(n) else "never"


def _r(x: float) -> str:
    return f"{x:.2g}" if np.isfinite(x) else "—"


SETTLE_FACTORS = (2.0, 3.0)


def best_final(results: dict) -> float:
    """The lowest mean final cost reached by any method in ``results``."""
    finals = [float(np.mean(r.final)) for r in results.values()]
    finite = [f for f in finals if np.isfinite(f)]
    return min(finite) if finite else float("nan")


def speed(results: dict) -> dict[str, dict[str, float]]:
    """``{algo: {"n10", "n1", "n2x", "n3x", "final", ...}}`` of each result.

    ``n10`` / ``n1``: roll-outs until the mean curve first reaches 10 % / 1 %
    of the initial cost; ``n2x`` / ``n3x``: roll-outs from which it stays
    within 2x / 3x of the lowest final cost of any method in ``results`` (the
    thesis's reading of Figs 6.1c, 6.2, 6.3, :func:`metrics.rollouts_to_settle`).
    """
    best = best_final(results)
    out = {}
    for a, r in results.items():
        out[a] = {
            "n10": metrics.rollouts_to_fraction(r.curve, r.rollouts, 0.1),
            "n1": metrics.rollouts_to_fraction(r.curve, r.rollouts, 0.01),
            **{
                f"n{k:g}x": metrics.rollouts_to_settle(r.curve, r.rollouts, k * best)
                for k in SETTLE_FACTORS
            },
            "final": float(np.mean(r.final)),
            "final_std": float(np.std(r.final)),
            "initial": float(np.mean(r.curve[:, 0])),
            "nan": r.nan_rollouts,
            "best": best,
        }
    return out


def speed_table(results: dict, optimum: float | None) -> list[str]:
    """Roll-outs to 10 % / 1 % of the initial cost, to settle within 2x / 3x
    of the best final cost of any method, and the final cost; ratios to PI2
    (> 1: PI2 needs fewer roll-outs)."""
    sp = speed(results)
    ref = sp.get("pi2")
    keys = ("n10", "n1", "n2x", "n3x")
    rows = [
        "| algorithm | to 10 % | ratio | to 1 % | ratio | within 2x best | ratio "
        "| within 3x best | ratio | final cost | final / optimum | NaN roll-outs |",
        "|---" * 12 + "|",
    ]
    for a, s in sp.items():
        cells = []
        for k in keys:
            r = metrics.ratio(s[k], ref[k]) if ref else float("nan")
            cells += [_n(s[k]), _r(r)]
        opt = s["final"] / optimum if optimum else float("nan")
        rows.append(
            f"| {LABELS[a]} | "
            + " | ".join(cells)
            + f" | {fmt(s['final'], s['final_std'])} | {_r(opt)} | {s['nan']} |"
        )
    if sp:
        rows += [
            "",
            f"Best final cost of any method: {fmt(next(iter(sp.values()))['best'])}; "
            "'within 2x / 3x best': roll-outs from which the mean curve stays "
            "within 2x / 3x of it to the end; 'never': it ends above.",
        ]
    return rows


def settings_lines(results: dict) -> list[str]:
    keys = (
        "rollouts",
        "reuse",
        "anneal",
        "noise",
        "decay",
        "lr",
        "lam",
        "score",
        "cost_to_go",
    )
    return [
        f"- {LABELS[a]}: "
        + ", ".join(f"{k}={r.algo_cfg[k]}" for k in keys if k in r.algo_cfg)
        for a, r in results.items()
    ]


def ndof_table(by_dof: dict, algos) -> list[str]:
    """The 6.4.3 table, pijax beside the thesis, per DOF count."""
    dofs = list(by_dof)
    head = "| algorithm | " + " | ".join(
        f"{d} DOF pijax | {d} DOF thesis | ratio" for d in dofs
    )
    rows = [head + " |", "|---" * (1 + 3 * len(dofs)) + "|"]
    for a in algos:
        cells = []
        for d in dofs:
            r = by_dof[d].get(a)
            m = float(np.mean(r.final)) if r is not None else float("nan")
            s = float(np.std(r.final)) if r is not None else float("nan")
            ref = THESIS_TABLE.get(a)
            if ref and d in THESIS_DOFS:
                tm, ts = ref[THESIS_DOFS.index(d)]
                cells += [fmt(m, s), f"{tm} ± {ts}", _r(m / tm)]
            else:
                cells += [fmt(m, s), "—", "—"]
        rows.append(f"| {LABELS[a]} | " + " | ".join(cells) + " |")
    return rows


def write(path, lines: list[str]) -> None:
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = "\n".join(lines) + "\n"
    io._atomic_write(path, lambda fh: fh.write(text.encode()))
