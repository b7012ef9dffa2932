"""Vmapped tuning on the whole run, as the thesis reports it (issue 29).

The rule, fixed before any outcome was looked at:

* every grid point of an algorithm's sweep file runs the task's full run
  (1000 updates, the thesis's) in one :func:`pijax.engine.run_batched` call
  (``grid=True``: common random numbers, every point sees the same initial
  parameters and keys), ``TUNE_RUNS`` runs per point;
* score, lower is better: the **final cost**, the mean over runs of the mean
  noiseless cost over the last ``FINAL_FRACTION`` of the updates
  (:func:`metrics.final_cost`);
* ties: points whose score is within ``TIE`` (5 %) of the best are tied;
  among them the one whose mean curve settles first (stays within 2x of the
  best score, :func:`metrics.rollouts_to_settle`) wins;
* a point with a non-finite roll-out or a final cost above its initial one is
  unstable and ranks last;
* a chosen value on an edge of its grid axis widens that axis one step
  beyond the edge (the ratio of the axis's last two values) and runs the new
  points, until the chosen value is inside its axis (at most
  ``MAX_WIDEN`` steps; :func:`tune` reports an edge left).

The area under the log-cost curve over 200 updates that this replaces picked
large noise whose plateau is high (issue 29: PI2 at 5.7x the thesis's cost at
10 DOF).
"""

from __future__ import annotations

import time

import numpy as np
from pijax.experiments.kit import configs, metrics
from pijax.runner.registry import get_algorithm

from pijax import envs
from pijax.engine import run_batched, stack_params

TUNE_RUNS = 3
FINAL_FRACTION = 0.1
TIE = 1.05
SETTLE = 2.0
MAX_WIDEN = 4


def _score_rows(points, res) -> list[dict]:
    curves, nans = res.curve, res.final.nan_rollouts.sum(axis=(1, 2))
    rows = []
    for p, c, n in zip(points, curves, nans, strict=True):
        stable = bool(n == 0 and np.all(np.isfinite(c)) and np.all(c[:, -1] < c[:, 0]))
        rows.append(
            {
                **p,
                "score": metrics.final_cost(c, FINAL_FRACTION) if stable else np.inf,
                "final": float(np.mean(c[:, -1])),
                "nan": int(n),
                "stable": stable,
                "_mean": np.mean(c, axis=0),
            }
        )
    return rows


def rank(rows: list[dict], rollouts: np.ndarray) -> list[dict]:
    """``rows`` best first by the module's rule; sets ``settle`` (roll-outs
    until the mean curve ``_mean`` stays within 2x of the best score)."""
    best = min(r["score"] for r in rows)
    for r in rows:
        ok = r["stable"] and np.isfinite(best)
        r["settle"] = (
            metrics.rollouts_to_settle(r["_mean"][None], rollouts, SETTLE * best)
            if ok
            else float("inf")
        )

    def key(r):
        tied = r["stable"] and r["score"] <= TIE * best
        return (not tied, r["settle"] if tied else 0.0, r["score"])

    return sorted(rows, key=key)


def _widened(points: list[dict], best: dict) -> list[dict]:
    """New grid points one step beyond each edge ``best`` sits on."""
    axes = {k: sorted({p[k] for p in points}) for k in points[0]}
    new_axes = dict(axes)
    for k in on_edge(points, best):
        v = axes[k]
        if len(v) < 2:
            continue
        if best[k] == v[0]:
            new_axes[k] = [v[0] * v[0] / v[1], *v]
        if best[k] == v[-1]:
            new_axes[k] = [*new_axes[k], v[-1] * v[-1] / v[-2]]
    names = list(new_axes)
    grid = [{}]
    for k in names:
        grid = [{**g, k: float(val)} for g in grid for val in new_axes[k]]
    seen = {tuple(p[k] for k in names) for p in points}
    return [g for g in grid if tuple(g[k] for k in names) not in seen]


def _run_points(task, algo, algo_cfg, points, runs, updates, seed):
    builds = [get_algorithm(algo).build({**algo_cfg, **p}, task) for p in points]
    params = stack_params([b[1] for b in builds])
    return run_batched(
        builds[0][0], task, params, seed=seed, runs=runs, updates=updates, grid=True
    )


def tune(
    task_name, algo, runs=TUNE_RUNS, updates=None, seed=0, overrides=()
) -> list[dict]:
    """``(rows, points)``: rows ``{**grid point, score, settle, final, nan,
    stable}``, best first, and the grid points run (widened where needed).

    ``updates``: the run length (default: the task's, as ``pijax-run``).
    """
    over = list(overrides) + ([f"updates={updates}"] if updates else [])
    task_cfg, algo_cfg = configs.load(task_name, algo, over)
    updates = int(configs.composed([f"task={task_name}", *over])["updates"])
    task = envs.make_task(task_name, **task_cfg)
    points = configs.grid(algo)
    t0 = time.perf_counter()
    res = _run_points(task, algo, algo_cfg, points, runs, updates, seed)
    rows = _score_rows(points, res)
    rollouts = res.rollouts
    for _ in range(MAX_WIDEN):
        extra = _widened(points, rank(rows, rollouts)[0])
        if not extra:
            break
        points = points + extra
        res = _run_points(task, algo, algo_cfg, extra, runs, updates, seed)
        rows += _score_rows(extra, res)
    rows = [{k: v for k, v in r.items() if k != "_mean"} for r in rank(rows, rollouts)]
    wall = time.perf_counter() - t0
    edges = on_edge(points, rows[0])
    print(
        f"  tuned {algo} on {task_name} {' '.join(overrides)} ({len(points)} points, "
        f"{wall:.0f} s): {rows[0]}" + (f"  ON GRID EDGE: {edges}" if edges else ""),
        flush=True,
    )
    return rows, points


def on_edge(points: list[dict], best: dict) -> list[str]:
    """The keys of ``best`` whose value is the smallest or largest of the grid."""
    out = []
    for k in points[0]:
        vals = sorted({p[k] for p in points})
        if best[k] in (vals[0], vals[-1]):
            out.append(k)
    return out
