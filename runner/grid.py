"""Vmapped sweeps: a grid over numeric algorithm settings in one compiled call.

Usage::

    python -m pijax.runner.run task=reach_1dof +grid.algo.noise=[0.01,0.03,0.1,0.3]
    python -m pijax.runner.run +grid.algo.noise=[0.01,0.1] +grid.algo.h=[5,10]  # 2 x 2

A Hydra multirun (``-m algo.noise=0.01,0.03,...``) compiles and runs every
point on its own. The settings that only change the learner's params pytree
(noise, h, decay, lr, lambda, ...) leave the compiled program unchanged, so
here all points run in one call of :func:`pijax.engine.run_batched` with
``grid=True`` (vmapped over the stacked params; every point sees the same
initial parameters and exploration keys). Each point's outputs are those of a
single run (``metrics.json``, ``result.npz``, plots, written by
:func:`pijax.runner.policy_search.write_results`), in a subfolder of the run
dir named as the equivalent multirun names that point's job (its
``override_dirname``, e.g. ``algo.noise=0.01,runs=4``), plus ``grid.json``
listing the points and their folders.

Refused, with a one-line message and exit code 2 before any compilation: a
key outside ``algo``, a non-numeric value, a value given twice (two points,
one folder), and a setting that does not only change the params
(``algo.rollouts`` fixes shapes: sweep it with ``-m``). The runner checks all
of it, and the run dir, before Hydra writes anything.
"""

from __future__ import annotations

import copy
import itertools
import logging
import pathlib
from typing import Any

import hydra
import jax
import numpy as np
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import DictConfig, OmegaConf
from pijax.runner import io, policy_search
from pijax.runner.job import _plain, build

from pijax import engine

log = logging.getLogger(__name__)


def grid_points(grid: dict) -> tuple[list[str], list[tuple]]:
    """``({"algo": {"noise": [a, b]}}) -> (["algo.noise"], [(a,), (b,)])``.

    Keys are sorted; points are the Cartesian product of the value lists.
    """
    flat: dict[str, list] = {}

    def walk(prefix: str, node) -> None:
        if isinstance(node, dict):
            for k, v in node.items():
                walk(f"{prefix}.{k}" if prefix else str(k), v)
        else:
            values = list(node) if isinstance(node, list | tuple) else [node]
            for v in values:
                if isinstance(v, bool) or not isinstance(v, int | float):
                    raise ValueError(
                        f"grid.{prefix}: values must be numbers, got {v!r}"
                    )
            if not values:
                raise ValueError(
                    f"grid.{prefix}: empty list of values; give at least one number"
                )
            flat[prefix] = values

    walk("", grid)
    for key in flat:
        if not key.startswith("algo."):
            raise ValueError(
                f"grid.{key}: only algorithm settings (grid.algo.*) can be "
                "vmapped; sweep other keys with a multirun (-m)"
            )
    for key, values in flat.items():  # one point twice: two runs, one folder
        if len(set(values)) != len(values):
            raise ValueError(
                f"grid.{key}: values must differ (each point has its own folder), "
                f"got {values}"
            )
    keys = sorted(flat)
    return keys, list(itertools.product(*(flat[k] for k in keys)))


def point_dirname(keys: list[str], values: tuple, overrides=(), exclude=()) -> str:
    """The subfolder of one point: Hydra's ``override_dirname`` of the job a
    multirun would start for it (the command line's other overrides less
    ``exclude``, plus ``key=value``, rendered as Hydra's sweeper renders them;
    sorted, joined by commas)."""
    items = [f"{k}={v}" for k, v in zip(keys, values, strict=True)]
    for o in OverridesParser.create().parse_overrides(list(overrides)):
        if o.key_or_group.startswith("grid.") or o.key_or_group in set(exclude):
            continue
        items.append(f"{o.get_key_element()}={o.get_value_element_as_str()}")
    return ",".join(sorted(items))


def _hydra_overrides() -> tuple[list[str], list[str]]:
    """``(task overrides, override_dirname exclude_keys)`` of the running app."""
    if not HydraConfig.initialized():
        return [], []
    hc = HydraConfig.get()
    exclude = list(hc.job.config.override_dirname.exclude_keys)
    return list(hc.overrides.task), exclude


def _same_structure(a, b) -> bool:
    la, ta = jax.tree_util.tree_flatten(a)
    lb, tb = jax.tree_util.tree_flatten(b)
    return ta == tb and all(
        np.shape(x) == np.shape(y) for x, y in zip(la, lb, strict=True)
    )


def prepare(cfg: DictConfig):
    """Validate every point and build the task, learner and stacked params.

    Returns:
        ``(keys, points, plain_configs, task, learner, stacked_params)``.

    Raises:
        ValueError: bad grid (see module doc), before any compilation.
    """
    grid = OmegaConf.to_container(cfg.grid, resolve=True)
    if not isinstance(grid, dict) or not grid:
        raise ValueError("grid must map settings to lists, e.g. +grid.algo.noise=[..]")
    if cfg.get("resume"):
        raise ValueError("resume: not supported for grid sweeps (rerun the grid)")
    keys, points = grid_points(grid)
    plains, built = [], []
    for values in points:
        c = copy.deepcopy(cfg)
        for k, v in zip(keys, values, strict=True):
            OmegaConf.update(c, k, v, merge=False)
        plain = _plain(c)
        plain.pop("grid", None)
        plains.append(plain)
        built.append(build(plain))
    family, task, learner, params0 = built[0]
    if family != "policy_search":
        raise ValueError(
            f"grid: only episodic (policy-search) algorithms can be vmapped, "
            f"not {plains[0]['algo']['name']!r}"
        )
    all_params = [b[3] for b in built]
    for g, p in enumerate(all_params):
        if not _same_structure(p, params0):
            raise ValueError(
                f"grid point {point_dirname(keys, points[g])}: its params differ "
                "in shape from the first point's; sweep it with a multirun (-m)"
            )
    # every key must change the params: one that does not fixes shapes or
    # static settings (e.g. algo.rollouts), which one compiled call cannot vary
    for i, key in enumerate(keys):
        others = [g for g, v in enumerate(points) if v[i] != points[0][i]]
        if others and all(
            all(
                np.array_equal(x, y)
                for x, y in zip(
                    jax.tree_util.tree_leaves(all_params[g]),
                    jax.tree_util.tree_leaves(params0),
                    strict=True,
                )
            )
            for g in others
        ):
            raise ValueError(
                f"grid.{key}: not a sweepable number of {plains[0]['algo']['name']} "
                "(it does not change the params pytree); use a multirun (-m)"
            )
    return keys, points, plains, task, learner, engine.stack_params(all_params)


def point_result(res: engine.RunResult, g: int) -> engine.RunResult:
    """Grid point ``g`` of a grid :class:`pijax.engine.RunResult`."""
    f = res.final
    return res._replace(
        initial_cost=res.initial_cost[g],
        final=f._replace(
            state=jax.tree.map(lambda a: a[g], f.state),
            eval_costs=f.eval_costs[g],
            nan_rollouts=f.nan_rollouts[g],
        ),
    )


def run(cfg: DictConfig, out_dir: pathlib.Path, prepared=None) -> list[dict[str, Any]]:
    """Run the grid of ``cfg.grid`` in one vmapped call; write every point.

    Returns:
        The metrics of each point, in the order of :func:`grid_points`.
    """
    keys, points, plains, task, learner, stacked = prepared or prepare(cfg)
    base = plains[0]
    res = engine.run_batched(
        learner,
        task,
        stacked,
        seed=int(base["seed"]),
        runs=int(base["runs"]),
        updates=int(base["updates"]),
        grid=True,
    )
    overrides, exclude = _hydra_overrides()
    dirs = [point_dirname(keys, v, overrides, exclude) for v in points]
    metrics = []
    for g, name in enumerate(dirs):
        sub = out_dir / name
        sub.mkdir(parents=True, exist_ok=True)
        m = policy_search.write_results(
            plains[g], sub, task, learner, point_result(res, g)
        )
        metrics.append(m)
        log.info("%s: final cost %.6g", sub.name, m["final_cost_mean"])
    io.write_json(
        out_dir / "grid.json",
        io.with_provenance(
            {
                "keys": keys,
                "points": [list(v) for v in points],
                "dirs": dirs,
                "final_cost_mean": [m["final_cost_mean"] for m in metrics],
                "wall_time_s": res.final.wall_time_s,
            }
        ),
    )
    return metrics


def main(cfg: DictConfig) -> None:
    """The runner's entry for ``+grid.*`` overrides (called by pijax.runner.run,
    which holds the run dir's lock and turns a ``ValueError`` into exit 2)."""
    prepared = prepare(cfg)
    out = pathlib.Path(hydra.core.hydra_config.HydraConfig.get().runtime.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    run(cfg, out, prepared)
