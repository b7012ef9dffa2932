"""Reproduce thesis Figs 8.1-8.19: the tendon-driven index finger under iLQG.

Usage::

    python -m pijax.experiments.finger                      # both tasks, both models
    python -m pijax.experiments.finger --tasks finger_flex --models A --no-compare

Each case is built as the runner builds it (Hydra config ``task=<task>
algo=ilqg task.moment_arms=<A|B>``, float64) and solved by iLQG with the
box-QP on the non-negative tendon commands, with ``--derivatives`` (default
``native_fd``, the CPU path; ``--compare`` also solves with the other of
``native_fd`` / ``autodiff`` through ``mjx.step`` and reports both). Writes into
``--out``, per task and model: ``<task>_<model>_postures.png`` (Figs 8.1 / 8.6
/ 8.12 / 8.16), ``_excursions.png`` (8.2 / 8.7 / 8.13 / 8.17),
``_tensions.png`` (all seven, extensors and flexors: 8.3-8.4 / 8.8-8.10 /
8.14 / 8.18), ``_torques.png`` (8.5 / 8.11 / 8.15 / 8.19); per task
``<task>_closed_loop.png`` (terminal-error distributions of 100 noisy
rollouts, closed vs open loop); ``metrics.json`` and ``README.md`` (the
comparison of the two models).

``--starts N`` (or ``--start-ids``) first runs the multi-start study of
``--algos`` (iLQG by default; DDP and SDDP get their dynamics Hessians from
``native_fd2``) and merges it into ``multistart_<precision>.json``.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import pijax  # noqa: F401, E402  (XLA flags before any JAX computation)

TASK_NAMES = ("finger_flex", "finger_tap")
MODELS = ("A", "B")
# ``info["start"]`` of a figures' solve from the study's best controls (--init best)
BEST_START = "best of the multi-start study"
MODEL_LABEL = {"A": "model A (An et al. 1983)", "B": "model B (Valero-Cuevas 1998)"}


def compose(task_name: str, overrides=()) -> dict:
    """The runner's resolved config for ``task=<task_name> algo=ilqg``."""
    from pijax.experiments.repro import configs

    return configs.composed([f"task={task_name}", "algo=ilqg", *overrides])


def build_case(task_name: str, model: str, algo: str, derivatives: str):
    """``(task, solver, solver_params)`` of one task / moment-arm model /
    algorithm / derivative provider, built as the runner builds them."""
    from pijax.runner import trajopt

    from pijax import envs

    cfg = compose(
        task_name,
        [
            f"algo={algo}",
            f"task.moment_arms={model}",
            f"algo.derivatives={derivatives}",
        ],
    )
    task = envs.make_task(task_name, **cfg["task"])
    return (task, *trajopt.build(cfg["algo"], task))


def start_controls(task, start: int, dtype) -> jnp.ndarray:
    """Initial guess number ``start``: 0 is the task's (zero commands), ``i > 0``
    uniform commands in ``[0, 0.3]`` drawn with seed ``i`` (reproducible)."""
    if start == 0:
        return task.initial_controls(dtype)
    rng = np.random.default_rng(start)
    shape = (task.problem.horizon, task.problem.n_control)
    return jnp.asarray(rng.uniform(0.0, 0.3, shape), dtype)


def solve_case(
    task_name: str, model: str, derivatives: str, U0=None, algo: str = "ilqg"
):
    """Solve one case: ``(task, result, info)`` with timings from a second solve.

    ``U0`` (``[T, 7]``) is the initial guess (the task's zero commands if None).
    """
    from pijax.runner import trajopt

    task, solver, sp = build_case(task_name, model, algo, derivatives)
    dtype = jnp.result_type(float)
    x0 = jnp.asarray(task.x0, dtype)
    U0 = task.initial_controls(dtype) if U0 is None else jnp.asarray(U0, dtype)
    res, first, wall = trajopt.timed(solver, x0, U0, task.params, sp)
    from pijax.trajopt import STATUS_NAMES

    it = int(res.iterations)
    info = {
        "algo": algo,
        "derivatives": derivatives,
        "iterations": it,
        "status": STATUS_NAMES[int(res.status)],
        "cost": float(res.cost),
        "solve_s": wall,
        "compile_and_first_solve_s": first,
        "time_per_iteration_s": wall / max(it, 1),
        **task.metrics(res),
    }
    return task, res, info


SECOND_ORDER = ("ddp", "sddp")
_KEY = ("task", "model", "dtype", "algo", "start")


def _provider(algo: str, derivatives: str) -> str:
    """The derivatives of ``algo``: ``native_fd`` becomes ``native_fd2`` (with the
    second-order terms) for DDP / SDDP."""
    if algo in SECOND_ORDER and derivatives == "native_fd":
        return "native_fd2"
    return derivatives


def _start_order(records, task_name, model, dtype, start_ids):
    """``start_ids`` with 0 first, then the best earlier iLQG start (so a study
    cut short has the two that matter), then the rest in the given order."""
    earlier = [
        r
        for r in records
        if (r["task"], r["model"], r["dtype"], r["algo"])
        == (task_name, model, dtype, "ilqg")
        and r["start"] in start_ids
    ]
    first = [0] if 0 in start_ids else []
    if earlier:
        best = min(earlier, key=lambda r: r["cost"])["start"]
        first += [best] if best not in first else []
    return first + [i for i in start_ids if i not in first]


def _merge_record(out, dtype: str, rec: dict, U) -> None:
    """Add ``rec`` to ``multistart_<dtype>.json`` (replacing a record with the same
    task / model / dtype / algo / start) and, when its deterministic cost ``J``
    is the lowest of its task / model / dtype, write its controls to
    ``best_<task>_<model>_<dtype>.npz``.

    Under an exclusive file lock, so studies of different tasks may run in
    parallel processes into the same folder.
    """
    import fcntl
    import json
    import os

    from pijax.runner.io import write_json, write_npz

    path = out / f"multistart_{dtype}.json"
    lock = os.open(out, os.O_RDONLY)  # a lock on the folder: no stray lock file
    try:
        fcntl.flock(lock, fcntl.LOCK_EX)
        old = json.loads(path.read_text()) if path.exists() else []
        same = lambda r: all(r[k] == rec[k] for k in _KEY)  # noqa: E731
        peers = [  # records from before J was recorded do not compete
            r["J"]
            for r in old
            if (r["task"], r["model"], r["dtype"])
            == (rec["task"], rec["model"], rec["dtype"])
            and not same(r)
            and "J" in r
        ]
        write_json(path, [r for r in old if not same(r)] + [rec])
        if np.isfinite(rec["J"]) and (not peers or rec["J"] < min(peers)):
            npz = out / f"best_{rec['task']}_{rec['model']}_{dtype}.npz"
            write_npz(npz, U=np.asarray(U, np.float64))
    finally:
        os.close(lock)  # releases the lock


def multistart(
    tasks, models, starts: int, derivatives: str, out, algos=("ilqg",), start_ids=None
):
    """Solve every task / model / algorithm from several initial guesses in the
    current precision (one compilation per task / model / algorithm).

    Each result is merged into ``out/multistart_<dtype>.json`` (a record per
    task / model / dtype / algo / start; a rerun replaces its record), and the
    lowest-cost controls of each task / model / dtype over all algorithms go to
    ``best_<task>_<model>_<dtype>.npz``. DDP / SDDP with ``native_fd`` use
    ``native_fd2`` (the dynamics Hessians by differences of the Jacobians).

    Args:
        tasks, models: the cases.
        starts: the starts are ``0 .. starts - 1`` (see :func:`start_controls`)
            unless ``start_ids`` is given; they run in :func:`_start_order`.
        derivatives: ``native_fd`` or ``autodiff`` (first-order provider).
        out: output folder (``pathlib.Path``).
        algos: algorithms, each from every start.

    Returns:
        The records of this call.
    """
    import json

    from pijax.trajopt import STATUS_NAMES, trajectory_cost

    dt = jnp.result_type(float)
    dtype = jnp.dtype(dt).name
    start_ids = list(range(starts)) if start_ids is None else list(start_ids)
    path = out / f"multistart_{dtype}.json"
    records = []
    for task_name in tasks:
        for model in models:
            earlier = json.loads(path.read_text()) if path.exists() else []
            order = _start_order(earlier, task_name, model, dtype, start_ids)
            built = {}
            for start in order:
                for algo in algos:
                    deriv = _provider(algo, derivatives)
                    if algo not in built:
                        built[algo] = build_case(task_name, model, algo, deriv)
                    task, solver, sp = built[algo]
                    x0 = jnp.asarray(task.x0, dt)
                    t0 = time.perf_counter()
                    res = solver(x0, start_controls(task, start, dt), task.params, sp)
                    res = jax.block_until_ready(res)
                    wall, pr = time.perf_counter() - t0, task.params
                    info = task.metrics(res)
                    rec = {
                        "task": task_name,
                        "model": model,
                        "dtype": dtype,
                        "start": start,
                        "algo": algo,
                        "derivatives": deriv,
                        "iterations": int(res.iterations),
                        "status": STATUS_NAMES[int(res.status)],
                        "cost": float(res.cost),
                        "J": float(trajectory_cost(task.problem, res.X, res.U, pr)),
                        "wall_s": wall,
                        "peak_tension_N": info["peak_tension_N"],
                        "joint_errors_rad": info["joint_errors_rad"],
                        "limit_excess_deg": info["limit_excess_deg"],
                    }
                    records.append(rec)
                    print(
                        f"{task_name} / {model} / {dtype} / {algo} / start {start}: "
                        f"cost {rec['cost']:.6g}, J {rec['J']:.6g} ({rec['status']}, "
                        f"{rec['iterations']} it, {rec['wall_s']:.0f} s)",
                        flush=True,
                    )
                    _merge_record(out, dtype, rec, res.U)
    return records


def best_start(out, task_name: str, model: str):
    """The controls of the lowest cost over the precisions in ``out`` (J where
    recorded, else the algorithm's objective), or None."""
    import json

    best = None
    for path in sorted(pathlib.Path(out).glob("multistart_*.json")):
        for r in json.loads(path.read_text()):
            if r["task"] == task_name and r["model"] == model:
                score = r.get("J", r["cost"])
                if best is None or score < best.get("J", best["cost"]):
                    best = r
    if best is None:
        return None, None
    U = np.load(pathlib.Path(out) / f"best_{task_name}_{model}_{best['dtype']}.npz")
    return best, U["U"]


def _peaks(rec, names) -> np.ndarray:
    return np.array([rec["peak_tension_N"][t] for t in names])


def _cosine(a, b) -> float:
    return float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))


def _top(rec, k: int = 3) -> list:
    p = rec["peak_tension_N"]
    return sorted(p, key=p.get, reverse=True)[:k]


def _J(rec) -> str:
    return f"{rec['J']:.6g}" if "J" in rec else "-"


def _excess(rec) -> str:
    """The largest angle past a joint's range [deg] (``-``: not recorded)."""
    e = rec.get("limit_excess_deg")
    return "-" if e is None else f"{max(e.values()):.2g}"


def multistart_markdown(out) -> str:
    """Best and spread of the final costs per task / model / precision / algo,
    every float64 solve, and the recruitment at each model's best solution."""
    import json

    from pijax.envs.finger import TENDONS

    rows = []
    for path in sorted(pathlib.Path(out).glob("multistart_*.json")):
        rows += json.loads(path.read_text())
    if not rows:
        return ""
    lines = [
        "## Several starts",
        "",
        "Start 0: zero commands; start i > 0: uniform commands in [0, 0.3] "
        "(seed i). iLQG uses `native_fd`; DDP and SDDP `native_fd2` (the "
        "dynamics Hessians by differences of `mjd_transitionFD`'s Jacobians, "
        "one-sided where a perturbation crosses a joint limit; on this model "
        "f_ux = f_uu = 0: an Euler step is linear in the commands). `objective` "
        "is what each algorithm minimises: the deterministic cost J for DDP, J "
        "plus the motor-noise term 1/2 sum c' S c (eq. 8.7) for iLQG and SDDP, "
        "so only J compares across algorithms. Each precision's own numbers "
        "(float32 solves end where float32 can no longer resolve a decrease, "
        "status `stalled`); `-`: a record from before J was recorded. "
        "`past range`: the largest angle by which any joint leaves its range "
        "over the movement [deg] (the cost's joint-range barrier, "
        "`task.limit_weight`).",
        "",
        "| task | model | precision | algo | starts | best objective (start) | "
        "J there | worst objective | spread (worst/best - 1) | statuses | "
        "past range at best [deg] | FDS peak at best [N] | top three tendons "
        "at best |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    order = {"ilqr": 0, "ilqg": 1, "ddp": 2, "sddp": 3}
    keys = sorted(
        {(r["task"], r["model"], r["dtype"], r["algo"]) for r in rows},
        key=lambda k: (k[:3], order.get(k[3], 9)),
    )
    for key in keys:
        group = [
            r for r in rows if (r["task"], r["model"], r["dtype"], r["algo"]) == key
        ]
        costs = np.array([r["cost"] for r in group])
        b = group[int(np.argmin(costs))]
        statuses = ", ".join(
            f"{s} {sum(r['status'] == s for r in group)}"
            for s in sorted({r["status"] for r in group})
        )
        lines.append(
            f"| {key[0]} | {key[1]} | {key[2]} | {key[3]} | {len(group)} | "
            f"{costs.min():.6g} ({b['start']}) | {_J(b)} | {costs.max():.6g} | "
            f"{costs.max() / costs.min() - 1:.3g} | {statuses} | {_excess(b)} | "
            f"{b['peak_tension_N']['FDS']:.3g} | {' > '.join(_top(b))} |"
        )
    f64 = sorted(
        (r for r in rows if r["dtype"] == "float64"),
        key=lambda r: (r["task"], r["model"], r["start"], order.get(r["algo"], 9)),
    )
    lines += [
        "",
        "Every float64 solve (200 iterations at most; wall time on a shared "
        "2-core machine, as loaded as it was when the record was written, and "
        "the first solve of each task / model / algorithm includes its "
        "compilation):",
        "",
        "| task | model | start | algo | objective | J | iterations | status | "
        "past range [deg] | wall [s] | top three tendons |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in f64:
        lines.append(
            f"| {r['task']} | {r['model']} | {r['start']} | {r['algo']} | "
            f"{r['cost']:.6g} | {_J(r)} | {r['iterations']} | {r['status']} | "
            f"{_excess(r)} | {r['wall_s']:.0f} | {' > '.join(_top(r))} |"
        )
    lines += [
        "",
        "Recruitment at each model's lowest J over all starts and algorithms "
        "(float64):",
        "",
    ]
    scored = [r for r in f64 if "J" in r]
    for task_name in sorted({r["task"] for r in scored}):
        best, pool = {}, {}
        for model in sorted({r["model"] for r in scored if r["task"] == task_name}):
            pool[model] = [
                r for r in scored if (r["task"], r["model"]) == (task_name, model)
            ]
            best[model] = min(pool[model], key=lambda r: r["J"])
        desc = "; ".join(
            f"{m}: {b['algo']} start {b['start']}, J {b['J']:.6g}, "
            f"{' > '.join(_top(b, 4))}"
            for m, b in best.items()
        )
        line = f"- {task_name}: {desc}"
        if len(best) == 2:
            (a, b), peaks = best.values(), lambda r: _peaks(r, TENDONS)
            same = set(_top(a)) == set(_top(b))
            line += (
                f"; cosine similarity of the peak-tension vectors "
                f"{_cosine(peaks(a), peaks(b)):.2f}; the models recruit "
                f"differently: **{_top(a) != _top(b)}** (criterion: the ordered "
                f"top three differ; as sets they are "
                f"{'the same' if same else 'different'})"
            )
            for m, r in best.items():  # other near-best solutions of one model
                near = [q for q in pool[m] if q is not r and q["J"] <= 1.25 * r["J"]]
                if near:
                    cos = [_cosine(peaks(r), peaks(q)) for q in near]
                    line += (
                        f"; {m}'s {len(near)} other solutions within 25 % of its "
                        f"best J: cosine to it {min(cos):.2f}-{max(cos):.2f}"
                    )
            line += "."
        lines.append(line)
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------
# Figures


def _points(task, X) -> np.ndarray:
    """Joint and tip positions in the thesis's plane ``[T+1, 4, 2]`` (m).

    As in thesis Figs 8.1 / 8.12: the extended finger points along -x and
    flexion turns counter-clockwise, so the proximal link's absolute angle is
    ``pi + q_MCP`` (the tapping task's printed first angle).
    """
    from pijax.envs.finger import LENGTHS

    phi = np.pi + np.cumsum(np.asarray(X)[:, :3], axis=1)
    seg = np.stack([np.cos(phi), np.sin(phi)], axis=-1) * np.asarray(LENGTHS)[:, None]
    pts = np.cumsum(seg, axis=1)
    return np.concatenate([np.zeros_like(pts[:, :1]), pts], axis=1)


def plot_postures(path, task, X, title) -> None:
    from pijax.runner.plots import plt, save_figure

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
    from pijax.envs.finger import TENDONS
    from pijax.runner.plots import plt, save_figure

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
    from pijax.envs.finger import EXTENSORS, FLEXORS, TENDONS
    from pijax.runner.plots import plt, save_figure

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
    from pijax.envs.finger import JOINTS
    from pijax.runner.plots import plt, save_figure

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
    from pijax.runner.plots import plt, save_figure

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


# ----------------------------------------------------------------------------
# Comparison


def _direction(mm: float, tol: float = 0.05) -> str:
    if mm < -tol:
        return "shortens"
    if mm > tol:
        return "lengthens"
    return "~0"


def comparison_markdown(
    cases: dict, studies: dict, compare: dict, wall: float, rollouts: int = 100
) -> str:
    """The Markdown report of every case (see the module docstring)."""
    from pijax.envs.finger import JOINTS, TENDONS

    starts = {info["start"] for case in cases.values() for _, _, info in case.values()}
    w_L = {
        float(t.params["w_L"]) for case in cases.values() for t, _, _ in case.values()
    }
    best = starts == {BEST_START}
    lines = [
        "# Index finger (thesis ch. 8): iLQG on two moment-arm models",
        "",
        "Generated by `python -m pijax.experiments.finger"
        + (" --init best" if best else "")
        + "` "
        + (
            "(each iLQG solve starts from its case's lowest-J controls in the "
            "multi-start study below) "
            if best
            else "(each iLQG solve starts from zero commands) "
        )
        + f"(wall time {wall:.0f} s, CPU, float64). Model: `envs/finger.py` "
        "(MJX, 3 hinges with joint limits, 7 fixed tendons, eq. 8.10 tension "
        "dynamics, tau = 0.04 s, dt = 5 ms, joint damping 0.005 N m s/rad, no "
        "gravity). Cost: terminal posture (w_T = 1000) and velocity (w_v = 1) plus "
        "1/2 |u|^2 on the normalised commands u = F / F_max in [0, 1] and the "
        "joint-range barrier 1/2 w_L |e(q)|^2 at every state (e: the angles past "
        f"the ranges, w_L = {', '.join(f'{w:g}' for w in sorted(w_L))}; MuJoCo's "
        "soft limits alone let a joint through at dt = 5 ms); iLQG with box-QP, "
        "multiplicative motor noise s = 0.1.",
        "",
    ]
    for task_name in cases:
        lines += [f"## {task_name}", ""]
        lines += [
            "| model | derivatives | iterations | status | time / iteration [ms] | "
            "MCP err [rad] | PIP err [rad] | DIP err [rad] | min control | "
            "past range [deg] |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for model, (_, _, info) in cases[task_name].items():
            rows = [info] + ([compare[task_name][model]] if compare else [])
            for r in rows:
                e = r["joint_errors_rad"]
                lines.append(
                    f"| {model} | {r['derivatives']} | {r['iterations']} | "
                    f"{r['status']} | {1e3 * r['time_per_iteration_s']:.1f} | "
                    + " | ".join(f"{e[j]:+.2e}" for j in JOINTS)
                    + f" | {r['min_control']:.3g} | {_excess(r)} |"
                )
        lines += ["", "Peak tension [N] (time [ms]) and excursion at the end [mm]:", ""]
        lines += [
            "| tendon | "
            + " | ".join(
                f"{m}: peak [N] @ ms | {m}: excursion [mm]" for m in cases[task_name]
            )
            + " |",
            "|---|" + "---|---|" * len(cases[task_name]),
        ]
        for t in TENDONS:
            cells = []
            for _, _, info in cases[task_name].values():
                p, pt = info["peak_tension_N"][t], info["peak_tension_time_s"][t]
                x = info["final_excursion_mm"][t]
                cells += [f"{p:.3g} @ {1e3 * pt:.0f}", f"{x:+.2f} ({_direction(x)})"]
            lines.append(f"| {t} | " + " | ".join(cells) + " |")
        lines += ["", "Observations checked:", ""]
        for model, (_, _, info) in cases[task_name].items():
            x = info["final_excursion_mm"]
            flex_short = x["FDP"] < 0 and x["FDS"] < 0
            ext_long = x["EI"] > 0 and x["EC"] > 0
            lines.append(
                f"- {MODEL_LABEL[model]}: FDP and FDS shorten: **{flex_short}**; "
                f"EI and EC lengthen: **{ext_long}**; LUM / RI / UI: "
                + ", ".join(_direction(x[t]) for t in ("LUM", "RI", "UI"))
                + "."
            )
        if len(cases[task_name]) == 2:
            (_, _, a), (_, _, b) = cases[task_name].values()
            pa = np.array([a["peak_tension_N"][t] for t in TENDONS])
            pb = np.array([b["peak_tension_N"][t] for t in TENDONS])
            rank_a = [TENDONS[i] for i in np.argsort(-pa)]
            rank_b = [TENDONS[i] for i in np.argsort(-pb)]
            cos = float(pa @ pb / (np.linalg.norm(pa) * np.linalg.norm(pb)))
            lines.append(
                "- Recruitment (tendons by peak tension): A "
                + " > ".join(rank_a[:4])
                + "; B "
                + " > ".join(rank_b[:4])
                + f"; cosine similarity of the peak-tension vectors {cos:.2f}; "
                f"the models recruit differently: **{rank_a[:3] != rank_b[:3]}** "
                "(top three differ)."
            )
        lines += [
            "",
            f"Closed loop (u* + K (x - x*)) vs open loop (u*), {rollouts} noisy ",
        ]
        lines[-1] += "rollouts, terminal posture error [rad]:"
        lines += [
            "",
            "| model | mode | mean | std | median | p95 | max | "
            "MCP / PIP / DIP rms | min control |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for model, st in studies[task_name].items():
            for mode in ("closed_loop", "open_loop"):
                s = st[mode]
                rms = " / ".join(f"{v:.2e}" for v in s["joint_rms"])
                lines.append(
                    f"| {model} | {mode.replace('_', ' ')} | {s['mean']:.2e} | "
                    f"{s['std']:.2e} | {s['median']:.2e} | {s['p95']:.2e} | "
                    f"{s['max']:.2e} | {rms} | {s['min_control']:.3g} |"
                )
        lines.append("")
    return "\n".join(lines)


def _write_text(path, text: str) -> None:
    from pijax.runner.io import _atomic_write

    _atomic_write(path, lambda fh: fh.write(text.encode()))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="results/finger")
    ap.add_argument("--tasks", nargs="+", default=list(TASK_NAMES))
    ap.add_argument("--models", nargs="+", default=list(MODELS))
    ap.add_argument(
        "--derivatives", default="native_fd", choices=("native_fd", "autodiff")
    )
    ap.add_argument("--compare", action=argparse.BooleanOptionalAction, default=True)
    ap.add_argument("--rollouts", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--starts", type=int, default=0, help="multi-start study first")
    ap.add_argument("--algos", nargs="+", default=["ilqg"], help="of the study")
    ap.add_argument(
        "--start-ids", nargs="+", type=int, default=None, help="instead of --starts"
    )
    ap.add_argument("--precision", default="float64", choices=("float64", "float32"))
    ap.add_argument("--figures", action=argparse.BooleanOptionalAction, default=True)
    ap.add_argument(
        "--init", default="zero", choices=("zero", "best"), help="figures' start"
    )
    args = ap.parse_args(argv)

    from pijax.envs.finger import closed_loop_study
    from pijax.runner.io import with_provenance, write_json

    jax.config.update("jax_enable_x64", args.precision == "float64")
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.starts > 0 or args.start_ids:
        multistart(
            args.tasks,
            args.models,
            args.starts,
            args.derivatives,
            out,
            args.algos,
            args.start_ids,
        )
    if not args.figures:
        readme = out / "README.md"
        if readme.exists():  # refresh the study's section, keep the figures' part
            head = readme.read_text().split("## Several starts")[0].rstrip("\n")
            _write_text(readme, head + "\n\n" + multistart_markdown(out))
        return 0
    if args.precision != "float64":
        raise SystemExit("the figures are float64 (--precision float64)")
    other = "autodiff" if args.derivatives == "native_fd" else "native_fd"
    t_start = time.perf_counter()
    cases, studies, compare = {}, {}, {}
    for task_name in args.tasks:
        cases[task_name], studies[task_name], compare[task_name] = {}, {}, {}
        for model in args.models:
            U0 = best_start(out, task_name, model)[1] if args.init == "best" else None
            task, res, info = solve_case(task_name, model, args.derivatives, U0)
            info["start"] = BEST_START if U0 is not None else 0
            print(
                f"{task_name} / {model} / {args.derivatives}: {info['iterations']} it "
                f"({info['status']}), {1e3 * info['time_per_iteration_s']:.1f} ms/it, "
                f"errors {info['joint_errors_rad']}",
                flush=True,
            )
            cases[task_name][model] = (task, res, info)
            title = f"{task_name}, {MODEL_LABEL[model]}"
            stem = out / f"{task_name}_{model}"
            plot_postures(f"{stem}_postures.png", task, res.X, title)
            plot_excursions(f"{stem}_excursions.png", task, res.X, title)
            plot_tensions(f"{stem}_tensions.png", task, res.X, title)
            plot_torques(f"{stem}_torques.png", task, res.X, title)
            key = jax.random.PRNGKey(args.seed)
            studies[task_name][model] = closed_loop_study(task, res, key, args.rollouts)
            if args.compare:
                _, _, info2 = solve_case(task_name, model, other, U0)
                compare[task_name][model] = info2
                print(
                    f"  {other}: {info2['iterations']} it ({info2['status']}), "
                    f"{1e3 * info2['time_per_iteration_s']:.1f} ms/it, "
                    f"errors {info2['joint_errors_rad']}",
                    flush=True,
                )
        plot_closed_loop(
            out / f"{task_name}_closed_loop.png", studies[task_name], task_name
        )
    wall = time.perf_counter() - t_start
    metrics = {
        task_name: {
            model: {
                **info,
                "second_provider": compare[task_name].get(model),
                "closed_loop": {
                    mode: {k: v for k, v in s.items() if k != "errors"}
                    | {"joint_rms": np.asarray(s["joint_rms"]).tolist()}
                    for mode, s in studies[task_name][model].items()
                },
            }
            for model, (_, _, info) in cases[task_name].items()
        }
        for task_name in cases
    }
    metrics["wall_time_s"] = wall
    write_json(out / "metrics.json", with_provenance(metrics))
    md = comparison_markdown(
        cases, studies, compare if args.compare else {}, wall, args.rollouts
    )
    md = md + "\n" + multistart_markdown(out)
    _write_text(out / "README.md", md)
    print(f"wrote {out} in {wall:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
