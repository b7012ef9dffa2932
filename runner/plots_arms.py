"""Plots of the arm tasks (thesis Figs 6.7-6.13) and a rendering of the motion.

``described[label]`` is an :class:`pijax.envs.arms.ArmTask`'s ``describe(theta)``:
``t [N+1]``, ``q [N+1, J]``, ``q_ref [N, J]``, ``kp [N, J]``, ``ee [N, 3]``,
``qpos [N+1, nq]``, ``joint_names``, ``k_min`` and the task's way-point info.
"""

from __future__ import annotations

import pathlib

import numpy as np
from pijax.runner.plot_base import band, line_style, pyplot, save_figure


def _mark_waypoints(axes_q, d):
    if "via_times" in d:  # joint-space way-points (6.6.1): one per joint
        for j, (t, v) in enumerate(zip(d["via_times"], d["via_angles"], strict=True)):
            axes_q[j].plot([t], [v], "o", ms=9, mfc="yellow", mec="k", zorder=5)


def plot_arm_gains(path, described: dict[str, dict], title: str = "") -> None:
    """Joint trajectories (left) and gain schedules (right) (Figs 6.8, 6.11, 6.13)."""
    first = next(iter(described.values()))
    names = first["joint_names"]
    J = len(names)
    fig, axes = pyplot().subplots(
        J, 2, figsize=(9, 1.7 * J + 0.6), sharex=True, squeeze=False
    )
    for k, (label, d) in enumerate(described.items()):
        style = line_style(k, len(described))
        t = d["t"]
        for j in range(J):
            axes[j, 0].plot(t, d["q"][:, j], label=label, **style)
            axes[j, 1].plot(t[:-1], d["kp"][:, j], label=label, **style)
    _mark_waypoints(axes[:, 0], first)
    if "via_time" in first:
        for ax in axes.ravel():
            ax.axvline(first["via_time"], color="y", lw=1, alpha=0.7)
    for j, name in enumerate(names):
        axes[j, 0].set_ylabel(f"{name} [rad]", fontsize=8)
        axes[j, 1].set_ylabel(f"{name} K_P [Nm/rad]", fontsize=8)
        axes[j, 1].axhline(first["k_min"][j], color="0.6", lw=0.8, ls=":")
    axes[-1, 0].set_xlabel("Time [s]")
    axes[-1, 1].set_xlabel("Time [s]")
    axes[0, 0].legend(fontsize=7)
    if title:
        fig.suptitle(title)
    save_figure(fig, path)
    return fig


def plot_ee_paths(path, described: dict[str, dict], title: str = "") -> None:
    """End-effector paths in 3-D with the task-space way-point (Fig. 6.10)."""
    fig = pyplot().figure(figsize=(5.5, 5))
    ax = fig.add_subplot(projection="3d")
    for k, (label, d) in enumerate(described.items()):
        ee = d["ee"]
        ax.plot(
            ee[:, 0], ee[:, 1], ee[:, 2], label=label, **line_style(k, len(described))
        )
        if "via_time" in d:
            i = int(round(d["via_time"] / (d["t"][1] - d["t"][0])))
            ax.plot([ee[i, 0]], [ee[i, 1]], [ee[i, 2]], "k.", ms=6)
    first = next(iter(described.values()))
    if "via_point" in first:
        g = first["via_point"]
        ax.plot([g[0]], [g[1]], [g[2]], "o", ms=10, mfc="yellow", mec="k", label="G")
    ax.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]")
    ax.legend(fontsize=7)
    if title:
        ax.set_title(title)
    save_figure(fig, path)
    return fig


def plot_arm_learning_curve(path, curves: dict[str, dict], title: str = "") -> None:
    """Noiseless cost per update on a log axis (Figs 6.7, 6.9, 6.12).

    ``curves[label] = {"mean": [U+1], "std": [U+1]}`` (update 0 = initial),
    optionally ``"runs": [R, U+1]``; the band is :func:`pijax.runner.plots.band`.
    """
    fig, ax = pyplot().subplots(figsize=(6, 4))
    ax.set_yscale("log")
    for k, (label, c) in enumerate(curves.items()):
        m = np.asarray(c["mean"])
        x = np.arange(len(m))
        style = line_style(k, len(curves))
        ax.plot(x, m, label=label, **style)
        lo, hi = band(c, log=True)
        ax.fill_between(x, lo, hi, alpha=0.15, color=style["color"], lw=0)
    ax.set(xlabel="Number of updates", ylabel="Cost")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    if title:
        ax.set_title(title)
    save_figure(fig, path)
    return fig


def render_frames(model, qpos: np.ndarray, n_frames: int = 12, size=(320, 240)):
    """RGB frames of ``qpos: [T, nq]`` by MuJoCo's offscreen renderer.

    Returns ``None`` where no OpenGL context can be made. The OpenGL backend is
    the one MuJoCo took from ``MUJOCO_GL`` when first imported
    (``python -m pijax.experiments.arms`` sets ``egl`` unless the user set it).
    """
    import mujoco  # lazy: MuJoCo only when a motion is rendered

    idx = np.linspace(0, len(qpos) - 1, n_frames).astype(int)
    try:
        renderer = mujoco.Renderer(model, height=size[1], width=size[0])
    except Exception:  # noqa: BLE001 (no EGL / OSMesa / GLFW context)
        return None
    data = mujoco.MjData(model)
    cam = mujoco.MjvCamera()
    mujoco.mjv_defaultFreeCamera(model, cam)
    cam.azimuth, cam.elevation = 135.0, -20.0
    frames = []
    try:
        for i in idx:
            data.qpos[:] = qpos[i]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=cam)
            frames.append(renderer.render().copy())
    finally:
        renderer.close()
    return frames


def stick_frames(model, qpos: np.ndarray, n_frames: int = 12, waypoint=None):
    """Matplotlib fallback: 3-D stick figures of the arm (and door), as RGB arrays."""
    import mujoco  # lazy: MuJoCo only when a motion is rendered

    data = mujoco.MjData(model)
    idx = np.linspace(0, len(qpos) - 1, n_frames).astype(int)
    arm_bodies = [b for b in range(1, model.nbody) if model.body(b).name != "door"]
    has_door = len(arm_bodies) < model.nbody - 1
    arms, doors = [], []
    for i in idx:
        data.qpos[:] = qpos[i]
        mujoco.mj_kinematics(model, data)
        ee = data.site_xpos[model.site("ee").id]
        arms.append(np.vstack([data.xpos[arm_bodies], ee]))
        if has_door:
            edge = data.site_xpos[model.site("door_edge").id]
            doors.append(np.vstack([data.xpos[model.body("door").id], edge]))
    allp = np.concatenate(arms + doors)
    lo, hi = allp.min(0) - 0.1, allp.max(0) + 0.1
    frames = []
    for n, k in enumerate(idx):
        fig = pyplot().figure(figsize=(3.2, 2.6), dpi=80)
        ax = fig.add_subplot(projection="3d")
        p = arms[n]
        ax.plot(p[:, 0], p[:, 1], p[:, 2], "o-", color="tab:orange", lw=3, ms=3)
        if has_door:
            d = doors[n]
            ax.plot(d[:, 0], d[:, 1], d[:, 2], "-", color="saddlebrown", lw=5)
        if waypoint is not None:
            ax.plot(
                [waypoint[0]], [waypoint[1]], [waypoint[2]], "o", mfc="yellow", mec="k"
            )
        ax.set(xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]), zlim=(lo[2], hi[2]))
        ax.set_title(f"step {k}", fontsize=7)
        ax.tick_params(labelsize=5)
        fig.canvas.draw()
        frames.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
        pyplot().close(fig)
    return frames


def write_animation(path, frames, fps: int = 4) -> pathlib.Path:
    """Write frames as a GIF (Pillow) at ``path``."""
    from PIL import Image  # lazy: PIL only when an animation is written

    path = pathlib.Path(path)
    images = [Image.fromarray(f) for f in frames]
    images[0].save(
        path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0
    )
    return path


def render_motion(path, model, qpos, waypoint=None, n_frames: int = 12) -> str:
    """Render the motion (offscreen MuJoCo, else matplotlib) to a GIF; returns which."""
    frames = render_frames(model, qpos, n_frames)
    how = "mujoco"
    if frames is None:
        frames, how = stick_frames(model, qpos, n_frames, waypoint), "matplotlib"
    write_animation(path, frames)
    return how
