"""The finger study's figures (thesis Figs 8.1-8.19): postures, tendon
excursions, tensions, joint torques, closed- vs open-loop terminal errors."""

from __future__ import annotations

import numpy as np
from pijax.envs.finger import EXTENSORS, FLEXORS, JOINTS, LENGTHS, TENDONS
from pijax.experiments.finger.study import MODEL_LABEL
from pijax.runner.plot_base import pyplot, save_figure


def _points(task, X) -> np.ndarray:
    """Joint and tip positions in the thesis's plane ``[T+1, 4, 2]`` (m).

    As in thesis Figs 8.1 / 8.12: the extended finger points along -x and
    flexion turns counter-clockwise, so the proximal link's absolute angle is
    ``pi + q_MCP`` (the tapping task's printed first angle).
    """
    phi = np.pi + np.cumsum(np.asarray(X)[:, :3], axis=1)
    seg = np.stack([np.cos(phi), np.sin(phi)], axis=-1) * np.asarray(LENGTHS)[:, None]
    pts = np.cumsum(seg, axis=1)
    return np.concatenate([np.zeros_like(pts[:, :1]), pts], axis=1)


def plot_postures(path, task, X, title) -> None:
    plt = pyplot()
    P = _points(task, X)
    fig, ax = plt.subplots(figsize=(5, 4))
    frames = np.linspace(0, len(P) - 1, 9).astype(int)
    cmap = plt.get_cmap("viridis")
    for i, f in enumerate(frames):
        c = cmap(i / (len(frames) - 1))
        ax.plot(P[f, :, 0], P[f, :, 1], "o-", color=c, lw=2, ms=3)
    goal = _points(task, task.goal[None])[0]
    ax.plot(goal[:, 0], goal[:, 1], "k--", lw=1, label="target")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"Postures: {title}\n(dark: start, yellow: {len(P) - 1} steps)")
    ax.legend(loc="best", fontsize=8)
    ax.grid(True, alpha=0.3)
    save_figure(fig, path)


def _time(task, n):
    return np.arange(n) * task.problem.dt


def plot_excursions(path, task, X, title) -> None:
    plt = pyplot()
    E = 1e3 * task.excursions(X)
    fig, ax = plt.subplots(figsize=(6, 4))
    for i, t in enumerate(TENDONS):
        ax.plot(_time(task, len(E)), E[:, i], label=t, ls="-" if i < 4 else "--")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tendon excursion [mm] (< 0: shortens)")
    ax.set_title(f"Tendon excursions: {title}")
    ax.legend(ncol=4, fontsize=8)
    ax.grid(True, alpha=0.3)
    save_figure(fig, path)


def plot_tensions(path, task, X, title) -> None:
    plt = pyplot()
    F = task.tensions(X)
    t = _time(task, len(F))
    fig, axes = plt.subplots(3, 1, figsize=(6, 8), sharex=True)
    groups = (("all seven tendons", TENDONS), ("extensors", EXTENSORS))
    groups += (("flexors", FLEXORS),)
    for ax, (label, names) in zip(axes, groups, strict=True):
        for name in names:
            i = TENDONS.index(name)
            ax.plot(t, F[:, i], label=name, color=f"C{i}")
        ax.set_ylabel("tension [N]")
        ax.set_title(f"{label}", fontsize=9)
        ax.legend(ncol=4, fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[0].set_title(f"Tension profiles: {title}\nall seven tendons", fontsize=9)
    axes[-1].set_xlabel("time [s]")
    save_figure(fig, path)


def plot_torques(path, task, X, title) -> None:
    plt = pyplot()
    T = 1e3 * task.torques(X)
    fig, ax = plt.subplots(figsize=(6, 4))
    for j, name in enumerate(JOINTS):
        ax.plot(_time(task, len(T)), T[:, j], label=name)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("joint torque M F [N mm] (> 0: flexion)")
    ax.set_title(f"Torques: {title}")
    ax.legend()
    ax.grid(True, alpha=0.3)
    save_figure(fig, path)


def plot_closed_loop(path, studies: dict, task_name: str) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, len(studies), figsize=(5 * len(studies), 3.6))
    axes = np.atleast_1d(axes)
    for ax, (model, st) in zip(axes, studies.items(), strict=True):
        hi = max(st["open_loop"]["errors"].max(), st["closed_loop"]["errors"].max())
        bins = np.geomspace(1e-5, max(hi, 1e-4) * 1.05, 30)
        for mode, c in (("open_loop", "C3"), ("closed_loop", "C0")):
            e = st[mode]["errors"]
            label = f"{mode.replace('_', ' ')} (mean {e.mean():.3g} rad)"
            ax.hist(e, bins=bins, alpha=0.6, color=c, label=label)
        ax.set_xscale("log")
        ax.set_xlabel("terminal posture error |q_T - q*| [rad]")
        ax.set_ylabel("rollouts")
        ax.set_title(f"{task_name}, {MODEL_LABEL[model]}", fontsize=9)
        ax.legend(fontsize=8)
    save_figure(fig, path)
