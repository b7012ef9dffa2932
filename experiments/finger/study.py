"""The finger study (thesis ch. 8): each case built as the runner builds it,
solved by iLQG (or DDP / SDDP), and the multi-start study.

The multi-start study stays here, not in the library: its records are the
finger's own numbers (peak tensions, joint errors, range excess) merged under
a file lock into the study's ``multistart_<precision>.json``, study
bookkeeping rather than a solver feature.
"""

from __future__ import annotations

import fcntl
import json
import os
import pathlib
import time

import jax
import jax.numpy as jnp
import numpy as np
from pijax.experiments.kit import configs
from pijax.runner import trajopt
from pijax.runner.io import write_json, write_npz

import pijax  # noqa: F401  (XLA flags before any JAX computation)
from pijax import envs
from pijax.trajopt import STATUS_NAMES, trajectory_cost

TASK_NAMES = ("finger_flex", "finger_tap")
MODELS = ("A", "B")
# ``info["start"]`` of a figures' solve from the study's best controls (--init best)
BEST_START = "best of the multi-start study"
MODEL_LABEL = {"A": "model A (An et al. 1983)", "B": "model B (Valero-Cuevas 1998)"}


def compose(task_name: str, overrides=()) -> dict:
    """The runner's resolved config for ``task=<task_name> algo=ilqg``."""
    return configs.composed([f"task={task_name}", "algo=ilqg", *overrides])


def build_case(task_name: str, model: str, algo: str, derivatives: str):
    """``(task, solver, solver_params)`` of one task / moment-arm model /
    algorithm / derivative provider, built as the runner builds them."""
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
    task, solver, sp = build_case(task_name, model, algo, derivatives)
    dtype = jnp.result_type(float)
    x0 = jnp.asarray(task.x0, dtype)
    U0 = task.initial_controls(dtype) if U0 is None else jnp.asarray(U0, dtype)
    res, first, wall = trajopt.timed(solver, x0, U0, task.params, sp)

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
