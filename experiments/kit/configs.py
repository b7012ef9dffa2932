"""Task and algorithm configs through Hydra's compose, and the tuning grids.

The settings are exactly those of ``pijax-run`` (``configs/config.yaml``, the
task and algorithm groups, the per-task tuned values of ``configs/tuned/``). The tuning
grids have one source, ``configs/sweep/tune_*.yaml``: Hydra's multirun reads
their ``hydra.sweeper.params``, and :func:`grid` reads the same entries.
"""

from __future__ import annotations

import itertools
import pathlib

import pijax.configs
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

# the config files, where pijax.configs is (a source tree or an installed wheel)
CONFIGS = pathlib.Path(pijax.configs.__file__).resolve().parent
# which sweep file holds the grid of an algorithm
SWEEPS = {
    "pi2": "tune_viapoint_pi2",
    "pi2_literal": "tune_viapoint_pi2",
    "power": "tune_viapoint_power",
    "reinforce": "tune_viapoint",
    "gpomdp": "tune_viapoint",
    "enac": "tune_viapoint",
    "fd": "tune_viapoint",
}


def composed(overrides=()) -> dict:
    """The whole resolved config of ``pijax-run <overrides>``, a plain dict."""
    with initialize_config_dir(str(CONFIGS), version_base=None):
        cfg = compose("config", list(overrides))
    return OmegaConf.to_container(cfg, resolve=True)


def load(task: str, algo: str, overrides=()) -> tuple[dict, dict]:
    """``(task_cfg, algo_cfg)`` as plain dicts, composed as ``pijax-run`` does.

    Args:
        task, algo: config names.
        overrides: further Hydra overrides, e.g. ``["task.dof=2",
            "algo.rollouts=2"]``.
    """
    plain = composed([f"task={task}", f"algo={algo}", *overrides])
    return plain["task"], plain["algo"]


def _values(spec: str) -> list[float]:
    return [float(v) for v in str(spec).split(",")]


def grid(algo: str) -> list[dict]:
    """The grid points (``{"noise": ..., "lr": ...}``) of ``algo``'s sweep file."""
    sweep = OmegaConf.load(CONFIGS / "sweep" / f"{SWEEPS[algo]}.yaml")
    params = sweep.hydra.sweeper.params
    axes = {
        k.removeprefix("algo."): _values(v)
        for k, v in params.items()
        if k.startswith("algo.")
    }
    names = list(axes)
    combos = itertools.product(*axes.values())
    return [dict(zip(names, vals, strict=True)) for vals in combos]
