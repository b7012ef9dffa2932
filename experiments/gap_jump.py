"""Reproduce thesis Figs 6.4b and 6.5: the robot dog learns to jump a gap.

Usage::

    python -m experiments.gap_jump                  # PI2, PoWER, REINFORCE; 10 runs
    python -m experiments.gap_jump --algos pi2 --runs 2 --out /tmp/gj
    python -m experiments.gap_jump --tune    # the grid rule on seed 1: tuning.json
    python -m experiments.gap_jump --study   # PI2 over seeds 1, 2: study_100.json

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
* ``metrics.json``: curves, jump distances before / after for every run, the
  acceptance numbers; ``README.md`` comparing them with the thesis.
"""

from __future__ import annotations

import argparse
import itertools
import os
import pathlib
import time

import jax.numpy as jnp
import numpy as np

import pijax  # noqa: F401  (XLA flags before any JAX computation)
from experiments import io, plots
from pijax import engine

ALGOS = ("pi2", "power", "reinforce")
TOTAL_ROLLOUTS = 100  # thesis 6.4.4: 100 trials per run
# PoWER and REINFORCE draw 10 new roll-outs per update (10 updates = 100); their
# noise and step sizes are configs/tuned/<algo>_gap_jump.yaml.
OVERRIDES = {"power": ["algo.rollouts=10"], "reinforce": ["algo.rollouts=10"]}


def compose(algo: str, overrides=()) -> dict:
    """The runner's resolved config for ``task=gap_jump algo=<algo>``."""
    from experiments.repro import configs

    return configs.composed(["task=gap_jump", f"algo={algo}", *overrides])


def rollout_axis(learner, updates: int, reuse: int) -> np.ndarray:
    """Roll-outs drawn after ``0 .. U`` updates (the first update draws the
    reuse buffer's seed roll-outs too)."""
    k = learner.n_new_rollouts
    return np.concatenate([[0], reuse + k * np.arange(1, updates + 1)])


def learn(algo: str, runs: int, seed: int, overrides=(), rollouts=None):
    """Build ``algo`` on ``gap_jump`` as the runner does and run it for
    ``rollouts`` roll-outs per run (default :data:`TOTAL_ROLLOUTS`)."""
    import envs
    from experiments.registry import get_algorithm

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
    import envs
    from experiments.registry import get_algorithm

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
    :func:`experiments.repro.configs.grid`) for ``runs[0]`` runs of 100
    roll-outs, then the :data:`TUNE_FINALISTS` best for ``runs[1]`` runs; the
    chosen point has the lowest mean final noiseless cost in the second stage
    (three runs alone pick 0.1 or 0.3 for PI2 depending on the seed).

    Returns ``{"seed", "runs", "grid": rows, "finalists": rows, "chosen"}``,
    rows ``{point, final_mean, finals}`` sorted best first (non-finite last).
    """
    from experiments.repro import configs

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
    import mujoco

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


def plot_strobe(path, rows: dict[str, list], times: np.ndarray) -> None:
    """Fig. 6.5: one row of frames per motion."""
    import matplotlib.pyplot as plt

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
    """Fig. 6.4b: mean +- std of the noiseless cost against roll-outs (log x),
    as the thesis draws it, and beside it median and quartiles (log y), which
    single runs that land badly after an update do not dominate.

    ``curves[label] = (rollouts [U + 1], costs [R, U + 1])``.
    """
    import matplotlib.pyplot as plt

    fig, (ax, ax_q) = plt.subplots(1, 2, figsize=(11, 4))
    for label, (x, c) in curves.items():
        x, c = np.maximum(np.asarray(x, float), 1.0), np.asarray(c)
        m, sd = c.mean(0), c.std(0)
        (line,) = ax.plot(x, m, label=f"{label} ({len(c)} runs)")
        ax.fill_between(x, m - sd, m + sd, alpha=0.15, color=line.get_color())
        q1, med, q3 = np.percentile(c, [25, 50, 75], axis=0)
        ax_q.plot(x, med, color=line.get_color(), label=label)
        ax_q.fill_between(x, q1, q3, alpha=0.2, color=line.get_color())
    ax.set(xscale="log", xlabel="Number of roll-outs", ylabel="Cost")
    ax.set_title("mean +- 1 std (as Fig. 6.4b)", fontsize=9)
    ax_q.set(xscale="log", yscale="log", xlabel="Number of roll-outs")
    ax_q.set_title("median and quartiles", fontsize=9)
    for a in (ax, ax_q):
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    plots.save_figure(fig, path)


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
    a = p.parse_args(argv)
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
        final = summary_of([task.metrics(th) for th in res.theta])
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
    if rendered:
        plot_strobe(
            out / "fig6_5_strobe.png",
            {"before\n(demonstration)": fb, f"after\n({best}, run 0)": fa},
            times,
        )
        from experiments.plots_arms import write_animation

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
