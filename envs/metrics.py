"""``task_metrics`` of ``metrics.json``: a task's own numbers, per run and over runs.

The tasks' side of the runners' metrics (the runner writes what this returns),
here with the tasks so that the app imports it from the library.

Every task implements ``metrics(theta)`` (episodic tasks, of the noiseless
motion of final parameters ``theta: [D, B]``) or ``metrics(solution)`` (trajopt
tasks, of a solver result with ``X``, ``U``), returning a dict of floats,
lists or dicts of them in the task's units. The runners write, for every run
kind, the same shape::

    "task_metrics": {
        "per_run": [{...}, ...],   # task.metrics of each run's final parameters
        "mean": {...},             # leaf-wise mean over the runs that did not diverge
        "worst": {...},            # per_run[worst_run]
        "worst_run": r,            # the run with the highest final cost (NaN: highest)
    }

A trajopt solve is one run. ``worst`` is a whole run (the numbers of one
motion, consistent with each other), not a leaf-wise extreme: which extreme is
worse differs per number (a way-point error vs a door angle), the run's cost
does not. Non-numeric leaves (e.g. a model name) are kept in ``mean`` when
all runs agree, else listed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np


def _plain(value: Any) -> Any:
    """Arrays and NumPy scalars to Python floats / lists (JSON-ready)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if hasattr(value, "shape") or isinstance(value, np.generic):  # np / jax arrays
        return _plain(np.asarray(value).tolist())
    return value


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float | bool) and not isinstance(v, str)


def _mean(values: list) -> Any:
    """Leaf-wise mean of equally structured values (dicts, lists, numbers)."""
    first = values[0]
    if isinstance(first, dict) and all(isinstance(v, dict) for v in values):
        keys = [k for k in first if all(k in v for v in values)]
        return {k: _mean([v[k] for v in values]) for k in keys}
    if isinstance(first, list) and all(
        isinstance(v, list) and len(v) == len(first) for v in values
    ):
        return [_mean([v[i] for v in values]) for i in range(len(first))]
    if all(_is_number(v) for v in values):
        return float(np.mean(np.asarray(values, float)))
    return first if all(v == first for v in values) else list(values)


def summarise(per_run: Sequence[dict], costs: Sequence[float]) -> dict[str, Any]:
    """The ``task_metrics`` block of ``per_run`` metrics and each run's final cost.

    Args:
        per_run: ``R`` dicts, ``task.metrics`` of each run.
        costs: ``[R]`` final cost of each run (selects ``worst``; runs with a
            non-finite cost count as diverged: worst, and left out of ``mean``).

    Returns:
        ``{"per_run", "mean", "worst", "worst_run"}`` (see the module doc).
    """
    per_run = [_plain(m) for m in per_run]
    costs = np.asarray(costs, float).reshape(-1)
    if len(per_run) != costs.size or not per_run:
        raise ValueError(f"need one cost per run, got {costs.size} for {len(per_run)}")
    finite = np.isfinite(costs)
    worst = int(np.argmax(np.where(finite, costs, math.inf)))
    kept = [m for m, ok in zip(per_run, finite, strict=True) if ok] or per_run
    return {
        "per_run": per_run,
        "mean": _mean(kept),
        "worst": per_run[worst],
        "worst_run": worst,
    }


def for_runs(task, thetas, costs) -> dict[str, Any]:
    """``task_metrics`` of an episodic task's runs.

    Args:
        task: an :class:`pijax.task.EpisodicTask`.
        thetas: ``[R, D, B]`` final parameters of each run.
        costs: ``[R]`` final noiseless cost of each run.
    """
    return summarise([_metrics(task, np.asarray(th)) for th in thetas], costs)


def for_solution(task, solution, cost: float) -> dict[str, Any]:
    """``task_metrics`` of one trajopt solve (``solution`` has ``X``, ``U``)."""
    return summarise([_metrics(task, solution)], [cost])


def _metrics(task, arg) -> dict:
    # a task without ``metrics`` gets empty numbers rather than a failed run at
    # the end of its learning (tests/test_task_metrics.py flags it)
    return task.metrics(arg) if hasattr(task, "metrics") else {}
