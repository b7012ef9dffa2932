"""Figures of thesis section 6.4 on the thesis's axes (linear cost, log
roll-outs) beside a log-cost panel, with the exact optimum of the noiseless
cost as a reference line.

Every algorithm has one colour and line style in every figure
(:data:`pijax.runner.plots.ALGO_STYLES`), so curves and trajectories that lie
on top of each other (Fig. 6.1a,b: "the different algorithms are essentially
indistinguishable") still show one legend entry per visible line. A curve
that diverges is cut at the top of the axis (1.05x the initial cost) and
marked there; it never rescales the plot.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from pijax.runner import plots

LABELS = {
    a: plots.ALGO_LABELS[a]
    for a in ("pi2", "pi2_literal", "reinforce", "gpomdp", "enac", "fd", "power")
}
STYLES = {a: plots.ALGO_STYLES[a] for a in ("initial", *LABELS)}


def _curves(results) -> dict:
    return {
        LABELS[a]: {
            "rollouts": r.rollouts,
            "mean": r.curve.mean(0),
            "std": r.curve.std(0),
            "algo": a,
        }
        for a, r in results.items()
    }


def draw_curves(ax, results: dict, title: str, optimum, yscale="linear") -> None:
    """Mean +- std cost against roll-outs (log x) and the optimum."""
    plots.learning_curves(ax, _curves(results), title, yscale)
    if optimum is not None:
        ax.axhline(optimum, color="0.3", lw=0.8, ls=":", label="exact optimum")
    ax.legend(fontsize=7)


def learning_curves(path, results: dict, title: str, optimum=None) -> None:
    """The thesis's linear cost axis (left) and a log-cost panel (right)."""
    fig, (ax_lin, ax_log) = plt.subplots(1, 2, figsize=(12, 4.2))
    draw_curves(ax_lin, results, title, optimum)
    draw_curves(ax_log, results, title + " (log cost)", optimum, "log")
    plots.save_figure(fig, path)


def trajectories(path, described: dict, title: str) -> None:
    """Position and velocity of 1-DOF movements (Fig. 6.1a,b / 6.2a).

    ``described`` maps an algorithm name (or ``"initial"``) to ``describe``.
    """
    fig, (ax_p, ax_v) = plt.subplots(1, 2, figsize=(10, 4))
    for name, d in described.items():
        style = STYLES[name]
        label = LABELS.get(name, name)
        ax_p.plot(d["t"], d["y"][:, 0], label=label, **style)
        ax_v.plot(d["t"], d["yd"][:, 0], label=label, **style)
    info = next(iter(described.values()))
    if "via_time" in info and np.ndim(info.get("via")) == 0:
        ax_p.plot([info["via_time"]], [info["via"]], "kx", ms=10, mew=2, label="G")
    ax_p.set(xlabel="Time [s]", ylabel="Position [rad]")
    ax_v.set(xlabel="Time [s]", ylabel="Velocity [rad/s]")
    ax_p.legend(fontsize=8)
    fig.suptitle(title)
    plots.save_figure(fig, path)


def ndof(path, results: dict, described: dict, dof: int, optimum=None) -> None:
    """Fig. 6.3: learning curves (linear, log) and end-effector paths."""
    fig, (ax_c, ax_l, ax_p) = plt.subplots(1, 3, figsize=(17, 4.4))
    draw_curves(ax_c, results, f"{dof} DOF", optimum)
    draw_curves(ax_l, results, f"{dof} DOF (log cost)", optimum, "log")
    labelled = {LABELS.get(k, k): v for k, v in described.items()}
    plots.planar_arm_paths(ax_p, labelled, strobe=LABELS["pi2"])
    for line, name in zip(ax_p.get_lines(), described, strict=False):
        line.set_linestyle(STYLES[name]["ls"])
        line.set_color(STYLES[name]["color"])
    ax_p.legend(fontsize=8)
    ax_p.set_title(f"{dof} DOF end-effector paths (run 0)")
    plots.save_figure(fig, path)


def speed_bars(path, table: dict[str, dict[str, float]], budget: dict) -> None:
    """Roll-outs to settle within 2x of the best final cost per task and algorithm;
    hatched bars never reached it (bar = the roll-out budget). Every
    algorithm appears once in the legend."""
    tasks = list(table)
    algos = [a for a in LABELS if any(a in table[t] for t in tasks)]
    fig, ax = plt.subplots(figsize=(max(6, 1.8 * len(tasks)), 4.2))
    width = 0.8 / len(algos)
    labelled = set()
    for j, t in enumerate(tasks):
        for i, a in enumerate(algos):
            if a not in table[t]:
                continue
            n = table[t][a]
            ax.bar(
                j + i * width,
                n if np.isfinite(n) else budget[t],
                width,
                color=STYLES[a]["color"],
                hatch=None if np.isfinite(n) else "//",
                label=None if a in labelled else LABELS[a],
            )
            labelled.add(a)
    ax.set_xticks(np.arange(len(tasks)) + 0.4 - width / 2, tasks, rotation=12)
    ax.set_yscale("log")
    ax.set_ylabel("roll-outs to settle within 2x of the best final")
    ax.set_title("hatched: never reached (bar = budget)")
    ax.legend(fontsize=8)
    plots.save_figure(fig, path)
