"""Reproduce thesis Figs 6.4b and 6.5: the robot dog learns to jump a gap.

Usage::

    python -m pijax.experiments.gap_jump          # PI2, PoWER, REINFORCE; 10 runs
    python -m pijax.experiments.gap_jump --algos pi2 --runs 2 --out /tmp/gj
    python -m pijax.experiments.gap_jump --tune  # the grid rule on seed 1: tuning.json
    python -m pijax.experiments.gap_jump --study   # PI2 over seeds 1, 2: study_100.json
    python -m pijax.experiments.gap_jump --agreement  # native vs MJX: agreement.json
    python -m pijax.experiments.gap_jump --diagnose   # diagnostics: diagnose.json

Each learner is built exactly as the runner builds it (Hydra config
``task=gap_jump algo=<name>``: ``configs/task/gap_jump.yaml`` and the
``configs/tuned/<algo>_gap_jump.yaml``) and run over ``--runs``
seeds by :func:`pijax.engine.run_batched`, for 100 roll-outs each (PI2: 10
for the first update, then 5 reused + 5 new, 19 updates; the others: their
``rollouts`` per update); PI2 also at each ``--pi2-noise`` std (default 0.3,
the noise grid's best on the earlier 2 ms task; the configured 0.1 is its best
on this one). Writes into
``--out`` (``results/gap_jump``):

* ``fig6_4b_learning_curve.png``: mean +- std noiseless cost against roll-outs
  (log x), every learner;
* ``fig6_5_strobe.png``: stroboscopic frames of the demonstration (top) and of
  PI2's learned jump (bottom, run 0, the configured PI2);
  ``gap_jump_before_after.gif``;
* ``metrics.json``: curves, jump distances before / after for every run, each
  cost term at the start and the end, issue 30's acceptance points of PI2
  (:func:`acceptance`); ``learned_theta.npz``: PI2's final weights (for
  ``--agreement`` and ``--diagnose``); ``README.md`` (written by hand)
  comparing them with the thesis.
"""

from __future__ import annotations

import argparse
import itertools
import os
import pathlib
import time

import jax
import jax.numpy as jnp
import numpy as np
from pijax.experiments.kit import configs
from pijax.runner import io, plots
from pijax.runner.plot_base import pyplot
from pijax.runner.plots_arms import write_animation
from pijax.runner.registry import get_algorithm

import pijax  # noqa: F401  (XLA flags before any JAX computation)
from pijax import engine, envs
from pijax.task import noiseless_cost

ALGOS = ("pi2", "power", "reinforce")
TOTAL_ROLLOUTS = 100  # thesis 6.4.4: 100 trials per run
# PoWER and REINFORCE draw 10 new roll-outs per update (10 updates = 100); their
# noise and step sizes are configs/tuned/<algo>_gap_jump.yaml.
OVERRIDES = {"power": ["algo.rollouts=10"], "reinforce": ["algo.rollouts=10"]}


# Issue 30's rules (the library's GapJumpSettings defaults), which this study
# measures; the runner's task=gap_jump keeps issue 14's constants
# (configs/task/gap_jump.yaml says why).
RULES = [
    "task.alpha_x=null",
    "task.time_constant=null",
    "task.goal_beyond=null",
    "task.a1_unit=1e-4",
]


def compose(algo: str, overrides=()) -> dict:
    """The runner's resolved config for ``task=gap_jump algo=<algo>`` under
    issue 30's rules (:data:`RULES`)."""

    return configs.composed(["task=gap_jump", f"algo={algo}", *RULES, *overrides])


def rollout_axis(learner, updates: int, reuse: int) -> np.ndarray:
    """Roll-outs drawn after ``0 .. U`` updates (the first update draws the
    reuse buffer's seed roll-outs too)."""
    k = learner.n_new_rollouts
    return np.concatenate([[0], reuse + k * np.arange(1, updates + 1)])


def learn(algo: str, runs: int, seed: int, overrides=(), rollouts=None):
    """Build ``algo`` on ``gap_jump`` as the runner does and run it for
    ``rollouts`` roll-outs per run (default :data:`TOTAL_ROLLOUTS`)."""

    cfg = compose(algo, [*OVERRIDES.get(algo, []), *overrides])
    task = envs.make_task("gap_jump", **cfg["task"])
    learner, params = get_algorithm(algo).build(cfg["algo"], task)
    reuse = int(cfg["algo"].get("reuse", 0))
    total = TOTAL_ROLLOUTS if rollouts is None else rollouts
    updates = (total - reuse) // learner.n_new_rollouts
    t0 = time.perf_counter()
    res = engine.run_batched(
        learner, task, params, seed=seed, runs=runs, updates=updates
    )
    wall = time.perf_counter() - t0
    x = rollout_axis(learner, updates, reuse)
    return task, res, x, wall, cfg


TUNE_SEED = 1  # the grid rule's seed: not the reported runs' (--seed 0)
TUNE_RUNS = (3, 10)  # every grid point, then the finalists
TUNE_FINALISTS = 4


def _grid_finals(algo: str, points: list[dict], seed: int, runs: int) -> np.ndarray:
    """Final noiseless costs ``[G, R]`` of ``algo`` at every grid point, one
    vmapped call (every point sees the same keys), 100 roll-outs per run."""

    cfg = compose(algo, OVERRIDES.get(algo, []))
    task = envs.make_task("gap_jump", **cfg["task"])
    built = [get_algorithm(algo).build({**cfg["algo"], **p}, task) for p in points]
    learner = built[0][0]
    reuse = int(cfg["algo"].get("reuse", 0))
    updates = (TOTAL_ROLLOUTS - reuse) // learner.n_new_rollouts
    res = engine.run_batched(
        learner,
        task,
        engine.stack_params([prm for _, prm in built]),
        seed=seed,
        runs=runs,
        updates=updates,
        grid=True,
    )
    return np.asarray(res.curve)[..., -1]


def _ranked(points, finals) -> list[dict]:
    rows = [
        {
            "point": p,
            "final_mean": float(np.mean(f)) if np.all(np.isfinite(f)) else np.inf,
            "finals": f,
        }
        for p, f in zip(points, finals, strict=True)
    ]
    return sorted(rows, key=lambda r: r["final_mean"])


def tune(algo: str, seed: int = TUNE_SEED, runs=TUNE_RUNS) -> dict:
    """The fixed grid rule, on a seed other than the reported runs': every
    point of ``algo``'s tuning grid (``configs/sweep``,
    :func:`pijax.experiments.kit.configs.grid`) for ``runs[0]`` runs of 100
    roll-outs, then the :data:`TUNE_FINALISTS` best for ``runs[1]`` runs; the
    chosen point has the lowest mean final noiseless cost in the second stage
    (three runs alone pick 0.1 or 0.3 for PI2 depending on the seed).

    Returns ``{"seed", "runs", "grid": rows, "finalists": rows, "chosen"}``,
    rows ``{point, final_mean, finals}`` sorted best first (non-finite last).
    """

    points = configs.grid(algo)
    grid = _ranked(points, _grid_finals(algo, points, seed, runs[0]))
    top = [r["point"] for r in grid[:TUNE_FINALISTS]]
    finalists = _ranked(top, _grid_finals(algo, top, seed, runs[1]))
    return {
        "seed": seed,
        "runs": list(runs),
        "grid": grid,
        "finalists": finalists,
        "chosen": finalists[0]["point"],
    }


def seed_study(
    noises, seeds, runs: int = 10, decays=(1.0,), rollouts=TOTAL_ROLLOUTS
) -> list[dict]:
    """PI2 (configured schedule) at each exploration std and annealing factor
    (``sigma decay^n``) over ``runs`` runs per seed: the per-run nose gain over
    the demonstration, whole body beyond, final cost; the distribution behind
    the "+10 cm in 8 of 10 runs" point."""
    out = []
    for noise, decay, seed in itertools.product(noises, decays, seeds):
        over = (f"algo.noise={noise}", f"algo.decay={decay}")
        task, res, _, _, _ = learn("pi2", runs, seed, over, rollouts)
        demo = task.metrics(task.theta_demo)
        fin = summary_of([task.metrics(th) for th in res.theta])
        gain = np.asarray(fin["nose_progress"]) - demo["nose_progress"]
        rest = np.asarray(fin["nose_progress_at_rest"])
        out.append(
            {
                "noise": noise,
                "decay": decay,
                "rollouts": rollouts,
                "seed": seed,
                "nose_gain_m": gain,
                "nose_gain_at_rest_m": rest - demo["nose_progress_at_rest"],
                "whole_body_beyond": fin["whole_body_beyond"],
                "final_cost": res.curve[:, -1],
                "initial_cost": res.curve[:, 0],
            }
        )
        print(
            f"study noise {noise:g} decay {decay:g} seed {seed}, {rollouts} "
            "roll-outs: gain "
            f"{gain.mean() * 100:.1f} cm, "
            f"{int(np.sum(gain >= 0.10))}/{runs} at +10 cm, "
            f"{sum(fin['whole_body_beyond'])}/{runs} beyond",
            flush=True,
        )
    return out


def jump_frames(task, qpos: np.ndarray, n_frames: int, size=(360, 200)):
    """Side-view RGB frames of ``qpos: [T, nq]`` (``None`` without OpenGL)."""
    import mujoco  # lazy: MuJoCo reads MUJOCO_GL when first imported: main() sets it

    try:
        renderer = mujoco.Renderer(task.model, height=size[1], width=size[0])
    except Exception:  # noqa: BLE001 (no EGL / OSMesa context)
        return None
    data = mujoco.MjData(task.model)
    cam = mujoco.MjvCamera()
    mujoco.mjv_defaultFreeCamera(task.model, cam)
    cam.lookat[:] = [task.settings.gap / 2, 0.0, 0.05]
    cam.distance, cam.azimuth, cam.elevation = 0.95, 90.0, -8.0
    frames = []
    try:
        for i in np.linspace(0, len(qpos) - 1, n_frames).astype(int):
            data.qpos[:] = qpos[i]
            mujoco.mj_forward(task.model, data)
            renderer.update_scene(data, camera=cam)
            frames.append(renderer.render().copy())
    finally:
        renderer.close()
    return frames


def drawn_frames(task, qpos: np.ndarray, n_frames: int, size=(360, 200)):
    """Side-view frames of ``qpos: [T, nq]`` drawn with matplotlib from native
    MuJoCo's geom positions (``mj_kinematics``): the x-z outline of the
    platforms, the torso box, the leg capsules and the feet. For machines
    without an OpenGL context (:func:`jump_frames` returns ``None``)."""
    import mujoco  # lazy: MuJoCo reads MUJOCO_GL when first imported: main() sets it
    from matplotlib.patches import Circle, Polygon  # lazy: matplotlib only for figures

    plt = pyplot()

    m, d = task.model, mujoco.MjData(task.model)
    gap = task.settings.gap
    frames = []
    for i in np.linspace(0, len(qpos) - 1, n_frames).astype(int):
        d.qpos[:] = qpos[i]
        mujoco.mj_kinematics(m, d)
        fig = plt.figure(figsize=(size[0] / 100, size[1] / 100), dpi=100)
        ax = fig.add_axes((0, 0, 1, 1))
        for x0, x1 in ((-1.0, 0.0), (gap, gap + 1.5)):  # platform tops at z = 0
            ax.add_patch(
                Polygon([(x0, 0), (x1, 0), (x1, -0.2), (x0, -0.2)], color="0.6")
            )
        for g in range(m.ngeom):
            if m.geom_bodyid[g] == 0:
                continue
            pos, rot, size_g = (
                d.geom_xpos[g],
                d.geom_xmat[g].reshape(3, 3),
                m.geom_size[g],
            )
            kind = m.geom_type[g]
            if kind == mujoco.mjtGeom.mjGEOM_BOX:  # the x-z corners of the box
                corners = [
                    pos + rot @ (size_g * [sx, 0, sz])
                    for sx, sz in ((-1, -1), (1, -1), (1, 1), (-1, 1))
                ]
                ax.add_patch(
                    Polygon([(c[0], c[2]) for c in corners], color="tab:orange")
                )
            elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
                ends = [pos + rot @ [0, 0, s * size_g[1]] for s in (-1, 1)]
                ax.plot([e[0] for e in ends], [e[2] for e in ends], color="0.2", lw=2)
            elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
                ax.add_patch(Circle((pos[0], pos[2]), size_g[0], color="0.2"))
        ax.set(
            xlim=(gap / 2 - 0.45, gap / 2 + 0.45), ylim=(-0.12, 0.38), aspect="equal"
        )
        ax.axis("off")
        fig.canvas.draw()
        frames.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
        plt.close(fig)
    return frames


def plot_strobe(path, rows: dict[str, list], times: np.ndarray) -> None:
    """Fig. 6.5: one row of frames per motion."""
    plt = pyplot()

    n_rows, n_cols = len(rows), len(times)
    fig, axes = plt.subplots(
        n_rows, n_cols, figsize=(1.9 * n_cols, 1.3 * n_rows + 0.4), squeeze=False
    )
    for r, (label, frames) in enumerate(rows.items()):
        for c, frame in enumerate(frames):
            ax = axes[r, c]
            ax.imshow(frame)
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(f"{times[c]:.2f} s", fontsize=8)
        axes[r, 0].set_ylabel(label, fontsize=8)
    fig.tight_layout()
    plots.save_figure(fig, path)


def plot_fig6_4b(path, curves: dict[str, tuple], title: str = "") -> None:
    """Fig. 6.4b: the mean noiseless cost against roll-outs (log x) with the
    band of the runs' range (lowest to highest run: a cost is >= 0, so the band
    never goes below zero, where mean - std would), and beside it median and
    quartiles (log y), which single runs that land badly do not dominate.

    ``curves[label] = (rollouts [U + 1], costs [R, U + 1])``.
    """
    plt = pyplot()

    fig, (ax, ax_q) = plt.subplots(1, 2, figsize=(11, 4))
    for label, (x, c) in curves.items():
        x, c = np.maximum(np.asarray(x, float), 1.0), np.asarray(c)
        (line,) = ax.plot(x, c.mean(0), label=f"{label} ({len(c)} runs)")
        ax.fill_between(x, c.min(0), c.max(0), alpha=0.15, color=line.get_color())
        q1, med, q3 = np.percentile(c, [25, 50, 75], axis=0)
        ax_q.plot(x, med, color=line.get_color(), label=label)
        ax_q.fill_between(x, q1, q3, alpha=0.2, color=line.get_color())
    ax.set(xscale="log", yscale="log", xlabel="Number of roll-outs", ylabel="Cost")
    ax.set_title("mean, band: lowest to highest run (cf. Fig. 6.4b)", fontsize=9)
    ax_q.set(xscale="log", yscale="log", xlabel="Number of roll-outs")
    ax_q.set_title("median and quartiles", fontsize=9)
    for a in (ax, ax_q):
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    plots.save_figure(fig, path)


# Issue 30's acceptance (the thesis's own criteria), stated before the runs
ACCEPT_DROP = 0.60  # mean cost falls by >= 60 % within the 100 roll-outs
ACCEPT_EARLY_UPDATES = 5  # the mean after 5 updates is within 1.5x of the final
ACCEPT_EARLY_RATIO = 1.5
ACCEPT_RUNS_AT_REST = 9  # whole body at rest beyond the gap in >= 9 of 10 runs
THESIS_NOSE_GAIN = 0.15  # "about 15 cm" further: reported, no pass mark


def acceptance(curves: np.ndarray, per_run: list[dict], demo: dict) -> dict:
    """Issue 30's acceptance points of PI2's runs.

    Args:
        curves: ``[R, U + 1]`` noiseless cost after 0 .. U updates.
        per_run: ``R`` dicts of :meth:`GapJumpTask.metrics` of the final theta.
        demo: the demonstration's metrics.

    Returns:
        each point's number and ``pass``; "within 1.5x" is two-sided: the mean
        after 5 updates lies in ``[final / 1.5, 1.5 final]``.
    """
    mean = np.asarray(curves, float).mean(0)
    drop = float(1 - mean[-1] / mean[0])
    early = float(mean[ACCEPT_EARLY_UPDATES] / mean[-1])
    at_rest = int(sum(bool(m["whole_body_beyond_at_rest"]) for m in per_run))
    gain = np.asarray([m["nose_progress"] for m in per_run]) - demo["nose_progress"]
    return {
        "runs": len(per_run),
        "mean_cost_start": float(mean[0]),
        "mean_cost_after_5": float(mean[ACCEPT_EARLY_UPDATES]),
        "mean_cost_final": float(mean[-1]),
        "median_cost_final": float(np.median(np.asarray(curves)[:, -1])),
        "mean_cost_drop": drop,
        "drop_pass": bool(drop >= ACCEPT_DROP),
        "after_5_over_final": early,
        "after_5_pass": bool(1 / ACCEPT_EARLY_RATIO <= early <= ACCEPT_EARLY_RATIO),
        "runs_whole_body_beyond_at_rest": at_rest,
        "runs_whole_body_beyond": int(
            sum(bool(m["whole_body_beyond"]) for m in per_run)
        ),
        "at_rest_pass": bool(at_rest >= ACCEPT_RUNS_AT_REST),
        "nose_gain_m": gain.tolist(),
        "nose_gain_mean_m": float(gain.mean()),
        "thesis_nose_gain_m": THESIS_NOSE_GAIN,
        "runs_fell": int(sum(bool(m["fell"]) for m in per_run)),
    }


AGREE_LEVELS = (1e-9, 1e-6, 1e-3)  # m / rad: where native and MJX part


def agreement(thetas: dict[str, np.ndarray], noisy: int = 3, seed: int = 0) -> list:
    """Native against MJX over the whole jump, float64, same controls.

    For each ``thetas[label]: [R, D, B]`` (plus the demonstration and
    ``noisy`` demonstrations with N(0, 0.3^2) added to every weight): the
    largest qpos difference over the first 0.3 s and over the whole jump, the
    first time it exceeds each of :data:`AGREE_LEVELS`, the geoms in contact
    (native) at the first of those times, and the final nose difference.
    """
    import mujoco  # lazy: MuJoCo reads MUJOCO_GL when first imported: main() sets it
    from pijax.envs import gap_jump  # lazy: imports MuJoCo (see above)

    jax.config.update("jax_enable_x64", True)
    cfg = compose("pi2")["task"]
    tasks = {
        b: envs.make_task("gap_jump", **{**cfg, "physics": b})
        for b in ("native", "mjx")
    }
    nat = tasks["native"]
    sims = {b: jax.jit(lambda th, t=t: t.simulate(th).qpos) for b, t in tasks.items()}
    demo = np.asarray(nat.theta_demo)
    rng = np.random.default_rng(seed)
    cases = [("demonstration", demo)]
    cases += [
        (f"demo + N(0, 0.3^2) #{i}", demo + 0.3 * rng.normal(size=demo.shape))
        for i in range(noisy)
    ]
    for label, th in thetas.items():
        cases += [(f"{label} run {r}", np.asarray(t, float)) for r, t in enumerate(th)]
    dt, half = nat.settings.dt, nat.geometry.body_size[0]
    data = mujoco.MjData(nat.model)
    rows = []
    for label, th in cases:
        q = {b: np.asarray(f(jnp.asarray(th, jnp.float64))) for b, f in sims.items()}
        diff = np.max(np.abs(q["native"] - q["mjx"]), axis=1)  # [T]
        first = {}
        for level in AGREE_LEVELS:
            hit = np.flatnonzero(diff > level)
            first[f"{level:g}"] = float(hit[0] * dt) if hit.size else None
        hit = np.flatnonzero(diff > AGREE_LEVELS[0])
        contacts = contact_names(nat, data, q["native"][hit[0]]) if hit.size else []
        nose = [float(gap_jump.nose_x(q[b][-1], half)) for b in ("native", "mjx")]
        rows.append(
            {
                "case": label,
                "max_diff_first_0.3s": float(diff[: int(round(0.3 / dt)) + 1].max()),
                "max_diff": float(diff.max()),
                "first_time_above": first,
                "contacts_at_departure": contacts,
                "final_nose_diff_m": abs(nose[0] - nose[1]),
                "final_nose_native_m": nose[0],
            }
        )
        print(f"agreement {label}: {rows[-1]}", flush=True)
    return rows


def diagnose(finals: np.ndarray, batches: int = 20, seed: int = 0, points: int = 41):
    """Measurements behind the acceptance (diagnostics, nothing configured).

    * ``first_batch``: ``batches`` x the configured PI2's first batch of
      roll-outs around the demonstration (its ``ask`` on fresh keys): each
      roll-out's cost and final nose position, the share cheaper than the
      demonstration, and the effective sample size ``1 / sum P^2`` of eq.
      6.27's weights of each batch's total costs (``h`` as configured).
    * ``segments``: the final nose position and the cost along the straight
      line from the demonstration's weights to each run's final ``finals[r]``
      (``points`` steps): whether the landing moves smoothly or jumps.
    """

    cfg = compose("pi2")
    task = envs.make_task("gap_jump", **cfg["task"])
    learner, params = get_algorithm("pi2").build(cfg["algo"], task)
    demo = jnp.asarray(task.theta_demo)
    half = task.geometry.body_size[0]
    demo_cost = float(noiseless_cost(task, demo))

    def one(theta_t):  # [N, D, B] -> (total cost, final nose)
        sim = task.simulate(theta_t)
        q, phi = task.cost_terms(sim)
        control = 0.5 * jnp.sum(task.control_weight * jnp.sum(theta_t**2, -1))
        return jnp.sum(q) + phi + control, envs.gap_jump.nose_x(sim.qpos[-1], half)

    batch_fn = jax.jit(jax.vmap(one))
    costs, noses, ess = [], [], []
    h = float(params.h)
    for b in range(batches):
        key = jax.random.PRNGKey(seed * 1000 + b)
        state = learner.init(key, demo, params)
        _, smp = learner.ask(state, params)
        th = smp.theta_t if smp.theta_t is not None else smp.held.expand(smp.pattern)
        c, x = (np.asarray(v, float) for v in batch_fn(th))
        costs.append(c)
        noses.append(x)
        e = np.exp(-h * (c - c.min()) / max(c.max() - c.min(), 1e-300))
        p = e / e.sum()
        ess.append(float(1 / np.sum(p**2)))
    costs, noses = np.concatenate(costs), np.concatenate(noses)
    first = {
        "rollouts": int(costs.size),
        "demo_cost": demo_cost,
        "cost_percentiles_10_50_90": np.percentile(costs, [10, 50, 90]).tolist(),
        "cost_max": float(costs.max()),
        "share_cheaper_than_demo": float(np.mean(costs < demo_cost)),
        "nose_mean_m": float(noses.mean()),
        "nose_std_m": float(noses.std()),
        "goal_m": float(task.goal),
        "ess_median": float(np.median(ess)),
        "ess_of": len(costs) // batches,
    }
    print(f"diagnose first batch: {first}", flush=True)
    seg_fn = jax.jit(
        jax.vmap(lambda th: one(jnp.broadcast_to(th, (task.spec.n_steps,) + th.shape)))
    )
    alphas = np.linspace(0.0, 1.0, points)
    segments = []
    for r, fin in enumerate(np.asarray(finals)):
        ths = (
            demo[None]
            + jnp.asarray(alphas)[:, None, None] * (jnp.asarray(fin) - demo)[None]
        )
        c, x = (np.asarray(v, float) for v in seg_fn(ths))
        jumps = np.abs(np.diff(x))
        segments.append(
            {
                "run": r,
                "nose_m": x.tolist(),
                "cost": c.tolist(),
                "largest_nose_step_m": float(jumps.max()),
                "at_alpha": float(alphas[int(np.argmax(jumps)) + 1]),
            }
        )
        print(
            f"diagnose segment run {r}: nose {x[0]:.4f} -> {x[-1]:.4f} m, "
            f"largest step {jumps.max() * 100:.2f} cm at alpha "
            f"{segments[-1]['at_alpha']:.3f}",
            flush=True,
        )
    return {"first_batch": first, "alphas": alphas.tolist(), "segments": segments}


def contact_names(task, data, qpos) -> list[str]:
    """Geom pairs in contact (native MuJoCo) at ``qpos``."""
    import mujoco  # lazy: MuJoCo reads MUJOCO_GL when first imported: main() sets it

    data.qpos[:] = qpos
    mujoco.mj_forward(task.model, data)
    n, m = data.ncon, task.model
    pairs = zip(data.contact.geom1[:n], data.contact.geom2[:n], strict=True)
    return sorted({f"{m.geom(a).name}-{m.geom(b).name}" for a, b in pairs})


def summary_of(metrics_list: list[dict]) -> dict:
    keys = (
        "nose_progress",
        "body_progress",
        "x_nose",
        "max_roll",
        "max_yaw",
        "nose_progress_at_rest",
        "nose_settle",
    )
    out = {k: [m[k] for m in metrics_list] for k in keys}
    for k in ("whole_body_beyond", "whole_body_beyond_at_rest"):
        out[k] = [bool(m[k]) for m in metrics_list]
    out["fell"] = [bool(m["fell"]) for m in metrics_list]
    return out


def main(argv=None) -> None:
    # offscreen MuJoCo rendering; MuJoCo reads MUJOCO_GL when it is first
    # imported (with the task, below), and a user's choice stands
    os.environ.setdefault("MUJOCO_GL", "egl")
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algos", nargs="+", default=list(ALGOS), choices=ALGOS)
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--frames", type=int, default=8)
    p.add_argument("--out", default="results/gap_jump")
    p.add_argument(
        "--pi2-noise",
        type=float,
        nargs="*",
        default=[0.3],
        help="extra PI2 runs at these exploration stds, beside the configured one",
    )
    p.add_argument(
        "--tune",
        action="store_true",
        help="only the grid rule (seed 1) of every learner: tuning.json",
    )
    p.add_argument(
        "--study",
        action="store_true",
        help="only PI2's per-run distribution over --study-seeds, --study-noise "
        "and --study-decay: study_<rollouts>.json",
    )
    p.add_argument("--study-seeds", type=int, nargs="+", default=[1, 2])
    p.add_argument(
        "--study-noise", type=float, nargs="+", default=[0.05, 0.1, 0.2, 0.3]
    )
    p.add_argument("--study-decay", type=float, nargs="+", default=[1.0, 0.9])
    p.add_argument("--study-rollouts", type=int, default=TOTAL_ROLLOUTS)
    p.add_argument(
        "--agreement",
        action="store_true",
        help="only native against MJX over the whole jump (float64) for the "
        "demonstration, noisy ones and the learned_theta.npz of --out: "
        "agreement.json",
    )
    p.add_argument(
        "--diagnose",
        action="store_true",
        help="only the diagnostics of PI2's first batch and of the line from the "
        "demonstration to learned_theta.npz's runs: diagnose.json",
    )
    a = p.parse_args(argv)
    if a.diagnose:
        out = pathlib.Path(a.out)
        finals = np.load(out / "learned_theta.npz")["pi2"]
        io.write_json(out / "diagnose.json", diagnose(finals))
        return
    if a.agreement:
        out = pathlib.Path(a.out)
        saved = np.load(out / "learned_theta.npz")
        rows = agreement({k: saved[k] for k in saved.files})
        io.write_json(out / "agreement.json", {"rows": rows})
        return
    if a.runs < 1:
        raise SystemExit("gap_jump: error: --runs must be >= 1")
    if a.tune or a.study:
        out = pathlib.Path(a.out)
        out.mkdir(parents=True, exist_ok=True)
        if a.tune:
            tuned = {}
            for algo in a.algos:
                tuned[algo] = tune(algo)
                for stage in ("grid", "finalists"):
                    for r in tuned[algo][stage][:TUNE_FINALISTS]:
                        print(
                            f"tune {algo} {stage}: {r['point']} final mean "
                            f"{r['final_mean']:.0f}",
                            flush=True,
                        )
            io.write_json(out / "tuning.json", tuned)
        if a.study:
            rows = seed_study(
                a.study_noise, a.study_seeds, a.runs, a.study_decay, a.study_rollouts
            )
            io.write_json(
                out / f"study_{a.study_rollouts}.json", {"runs": a.runs, "rows": rows}
            )
        return
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)

    report = {}
    learned = {}
    task = None
    jobs = [(algo, algo, ()) for algo in a.algos]
    if "pi2" in a.algos:
        jobs += [(f"pi2 noise {n:g}", "pi2", (f"algo.noise={n}",)) for n in a.pi2_noise]
    for label, algo, overrides in jobs:
        task, res, x, wall, cfg = learn(algo, a.runs, a.seed, overrides)
        curve = res.curve
        per_run = [task.metrics(th) for th in res.theta]
        final = summary_of(per_run)
        learned[label] = res.theta
        report[label] = {
            "config": cfg["algo"],
            "rollouts": x,
            "learning_curve": curve.mean(0),
            "learning_curve_std": curve.std(0),
            "curves": curve,
            "nan_rollouts": int(res.final.nan_rollouts.sum()),
            "wall_time_s": wall,
            "final": final,
            "per_run_metrics": per_run,
        }
        print(
            f"{label}: cost {curve[:, 0].mean():.0f} -> {curve[:, -1].mean():.0f} "
            f"(+- {curve[:, -1].std():.0f}), nose progress "
            f"{np.mean(final['nose_progress']):.3f} m, whole body beyond in "
            f"{sum(final['whole_body_beyond'])}/{a.runs}, {wall:.0f} s"
        )

    demo = task.metrics(task.theta_demo)
    for r in report.values():
        gain = np.asarray(r["final"]["nose_progress"]) - demo["nose_progress"]
        r["nose_gain_m"] = gain
        r["runs_gain_ge_10cm"] = int(np.sum(gain >= 0.10))
        r["runs_whole_body_beyond"] = int(sum(r["final"]["whole_body_beyond"]))
        rest = np.asarray(r["final"]["nose_progress_at_rest"])
        r["nose_gain_at_rest_m"] = rest - demo["nose_progress_at_rest"]
        r["runs_gain_ge_10cm_at_rest"] = int(np.sum(r["nose_gain_at_rest_m"] >= 0.10))
        r["runs_whole_body_beyond_at_rest"] = int(
            sum(r["final"]["whole_body_beyond_at_rest"])
        )
        c = r["learning_curve"]
        r["mean_cost_drop"] = float(1 - c[-1] / c[0])
    if "pi2" in report:
        r = report["pi2"]
        r["acceptance"] = acceptance(r["curves"], r["per_run_metrics"], demo)
        print(f"acceptance (issue 30), pi2: {r['acceptance']}")
        np.savez(out / "learned_theta.npz", **{"pi2": learned["pi2"]})

    plot_fig6_4b(
        out / "fig6_4b_learning_curve.png",
        {k: (r["rollouts"], r["curves"]) for k, r in report.items()},
        title=f"Gap jump, {task.settings.gap * 100:.0f} cm (cf. thesis Fig. 6.4b)",
    )
    before = np.asarray(task.describe(jnp.asarray(task.theta_demo))["qpos"])
    # Fig. 6.5's "after": run 0 of the configured PI2 (the noise grid's best),
    # else of the first learner
    best = "pi2" if "pi2" in learned else a.algos[0]
    after = np.asarray(task.describe(jnp.asarray(learned[best][0]))["qpos"])
    times = np.linspace(0, task.settings.duration, a.frames)
    fb, fa = (jump_frames(task, q, a.frames) for q in (before, after))
    rendered = fb is not None
    if not rendered:  # no OpenGL: the geometry drawn from native MuJoCo
        fb, fa = (drawn_frames(task, q, a.frames) for q in (before, after))
    plot_strobe(
        out / "fig6_5_strobe.png",
        {"before\n(demonstration)": fb, f"after\n({best}, run 0)": fa},
        times,
    )

    gif = [np.concatenate([b, f], axis=0) for b, f in zip(fb, fa, strict=True)]
    write_animation(out / "gap_jump_before_after.gif", gif, fps=3)
    io.write_json(
        out / "metrics.json",
        io.with_provenance(
            {
                "runs": a.runs,
                "seed": a.seed,
                "demonstration": demo,
                "algorithms": report,
                "rendered": rendered,
            }
        ),
    )
    print(f"demonstration: {demo}")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
