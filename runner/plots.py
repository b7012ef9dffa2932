"""Plots for the runner and the reproductions (matplotlib).

Figures are written to files. The first figure drawn here selects matplotlib's
Agg (file) backend unless the user chose one (``MPLBACKEND``, a matplotlibrc,
or ``matplotlib.use`` before); importing this module changes nothing.
``from pijax.runner.plots import plt`` gives pyplot with that choice made.

Curves that may overlap (several algorithms converging to the same motion)
get distinct colours, dash patterns and widths (:func:`line_style`), drawn
widest first, so each stays visible and every one has its legend entry. An
algorithm keeps one colour and line style in every figure (:data:`ALGO_STYLES`).
"""

from __future__ import annotations

import numpy as np
from pijax.runner import plots_arms
from pijax.runner.plot_base import (  # noqa: F401  (re-exported: plots.plt & co.)
    ALGO_LABELS,
    ALGO_STYLES,
    BAND_QUANTILES,
    DASHES,
    __getattr__,  # noqa: F401  (plots.plt)
    band,
    line_style,
    pyplot,
    save_figure,
)


def learning_curves(
    ax,
    curves: dict[str, dict],
    title: str = "",
    yscale: str = "linear",
    ymax: float | None = None,
    ymin: float | None = None,
) -> None:
    """Mean noiseless cost against the number of rollouts, log x (Fig. 6.1c).

    ``curves[label] = {"rollouts": [U+1], "mean": [U+1], "std": [U+1]}``,
    optionally ``"runs": [R, U+1]`` (each run's curve; then the band is the
    10-90 % range over runs, see :func:`band`) and ``"algo"`` (a registry
    name: its colour and line style of :data:`ALGO_STYLES`). The initial cost
    (0 rollouts) is drawn at x = 1. ``yscale``: ``"linear"`` (from 0) or
    ``"log"``.

    The y range ends at ``ymax`` (default 1.05x the largest initial mean
    cost): a curve that rises above it (diverges) is cut there and marked
    with a triangle at the roll-out count where it leaves the axis, so it
    never rescales the plot. Bands never go below zero (nor below ``ymin``
    on a log axis, default a fifth of the lowest mean cost).
    """
    ax.set_yscale(yscale)
    means = [np.asarray(c["mean"], float) for c in curves.values()]
    if ymax is None:
        firsts = [m[0] for m in means if np.isfinite(m[0])]
        ymax = 1.05 * max(firsts) if firsts else 1.0
    if yscale == "log" and ymin is None:
        pos = np.concatenate([m[np.isfinite(m) & (m > 0)] for m in means] or [[]])
        ymin = 0.2 * float(pos.min()) if pos.size else ymax * 1e-6
    bottom = ymin if yscale == "log" else 0.0
    for k, (label, c) in enumerate(curves.items()):
        x = np.maximum(np.asarray(c["rollouts"], float), 1.0)
        style = line_style(k, len(curves), c.get("algo"))
        m = np.asarray(c["mean"], float)
        out = ~(m <= ymax)  # above the axis or not finite
        ax.plot(x, np.where(out, np.nan, m), label=label, **style)
        if out.any():  # cut at the axis, marked where it leaves it
            i = int(np.flatnonzero(out)[0])
            ax.plot(
                [x[i]],
                [ymax],
                marker="^",
                ms=8,
                color=style["color"],
                clip_on=False,
                zorder=10,
                ls="none",
            )
        lo, hi = band(c, log=yscale == "log")
        lo = np.clip(lo, bottom, ymax)
        hi = np.clip(np.nan_to_num(hi, nan=ymax, posinf=ymax), bottom, ymax)
        # no band where the curve left the axis (a diverged run's spread)
        ax.fill_between(x, lo, hi, where=~out, alpha=0.15, color=style["color"], lw=0)
    ax.set_ylim(bottom, ymax)
    ax.set_xscale("log")
    ax.set_xlabel("Number of roll-outs")
    ax.set_ylabel("Cost" + (" (log)" if yscale == "log" else ""))
    if title:
        ax.set_title(title)
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)


def plot_learning_curve(
    path, curves: dict[str, dict], title: str = "", yscale: str = "both"
):
    """:func:`learning_curves` in a figure of its own; returns the figure.

    ``yscale="both"`` (default): the thesis's linear cost axis beside a
    log-cost panel (same data); ``"linear"`` or ``"log"``: that panel alone.
    """
    scales = ("linear", "log") if yscale == "both" else (yscale,)
    fig, axes = pyplot().subplots(1, len(scales), figsize=(6 * len(scales), 4))
    for ax, scale in zip(np.atleast_1d(axes), scales, strict=True):
        learning_curves(ax, curves, title, scale)
    save_figure(fig, path)
    return fig


def _mark_via(ax, info):
    if "via_time" in info and np.ndim(info.get("via")) == 0:
        ax.plot([info["via_time"]], [info["via"]], "kx", ms=10, mew=2, label="G")


def plot_dmp_trajectories(path, described: dict[str, dict], title: str = "") -> None:
    """Position and velocity of 1-DOF movements (Fig. 6.1a,b / 6.2a).

    ``described[label]`` is a task's ``describe(theta)`` output.
    """
    fig, (ax_p, ax_v) = pyplot().subplots(1, 2, figsize=(10, 4))
    for k, (label, d) in enumerate(described.items()):
        style = line_style(k, len(described))
        ax_p.plot(d["t"], d["y"][:, 0], label=label, **style)
        ax_v.plot(d["t"], d["yd"][:, 0], label=label, **style)
    _mark_via(ax_p, next(iter(described.values())))
    ax_p.set(xlabel="Time [s]", ylabel="Position [rad]")
    ax_v.set(xlabel="Time [s]", ylabel="Velocity [rad/s]")
    ax_p.legend()
    if title:
        fig.suptitle(title)
    save_figure(fig, path)
    return fig


def planar_arm_paths(
    ax, described: dict[str, dict], strobe: str | None, n_strobe: int = 8
):
    """End-effector paths, stroboscopic arm for ``described[strobe]`` (Fig. 6.3b).

    Each ``described[label]["points"]`` holds joint positions ``[T, d + 1, 2]``.
    """
    for k, (label, d) in enumerate(described.items()):
        pts = d["points"]
        ax.plot(
            pts[:, -1, 0], pts[:, -1, 1], label=label, **line_style(k, len(described))
        )
    if strobe is not None:
        pts = described[strobe]["points"]
        for k in np.linspace(0, len(pts) - 1, n_strobe).astype(int):
            ax.plot(pts[k, :, 0], pts[k, :, 1], color="0.5", lw=0.8, alpha=0.7)
    info = next(iter(described.values()))
    if "via" in info:
        ax.plot([info["via"][0]], [info["via"][1]], "kx", ms=10, mew=2, label="G")
        ax.annotate("G", info["via"], textcoords="offset points", xytext=(5, 5))
    ax.set(xlabel="x [m]", ylabel="y [m]")
    ax.set_aspect("equal")
    ax.legend(fontsize=8)


def _plot_planar_arm(path, described, title):
    fig, ax = pyplot().subplots(figsize=(6, 5))
    planar_arm_paths(ax, described, strobe=list(described)[-1])
    if title:
        ax.set_title(title)
    save_figure(fig, path)
    return fig


# plot_kind (declared by each task) -> trajectory plotter; later tasks add theirs.
TRAJECTORY_PLOTTERS = {"dmp": plot_dmp_trajectories, "planar_arm": _plot_planar_arm}
TRAJECTORY_PLOTTERS["arm_gains"] = plots_arms.plot_arm_gains  # joints and gains


def plot_trajectory(
    path, plot_kind: str, described: dict[str, dict], title: str = ""
) -> None:
    """The runner's ``trajectory.png``, drawn by the task's ``plot_kind`` plotter;
    returns the figure."""
    if plot_kind not in TRAJECTORY_PLOTTERS:
        raise ValueError(
            f"no trajectory plot for plot_kind {plot_kind!r}; "
            f"known: {sorted(TRAJECTORY_PLOTTERS)}"
        )
    return TRAJECTORY_PLOTTERS[plot_kind](path, described, title)
