"""Algorithm registry: config names -> how to build the library object.

Hydra stays in the entry (:mod:`pijax.runner.run`); each entry turns the
plain ``algo`` config dict into the library's typed settings. ``kind`` names
the family runner that executes it (``runner/policy_search.py`` for ``"policy_search"``,
``runner/trajopt.py`` for ``"trajopt"``) and must match the task's kind
(``envs.TASKS[name].kind``: ``"episodic"`` tasks go with ``"policy_search"``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from pijax.runner import pi_control, trajopt

from pijax.cmaes import check_noise
from pijax.learners import (
    LEARNERS,
    default_params,
    learner_config,
    learner_entry,
    make_learner,
)

TASK_KIND_FOR_FAMILY = {"policy_search": "episodic", "trajopt": "trajopt"}


@dataclasses.dataclass(frozen=True)
class AlgoEntry:
    """How to build one algorithm.

    Attributes:
        kind: family (``"policy_search"`` or ``"trajopt"``).
        build: ``(algo_cfg: dict, task) -> (learner_or_solver, params)``; must
            validate the settings and raise ``ValueError`` before any work.
        doc: one line for listings.
        validate: optional ``(algo_cfg: dict) -> None`` run before the task is
            built, raising ``ValueError`` for impossible settings (so bad input
            fails before any JAX work at all).
        run: optional ``(cfg, out_dir) -> metrics`` replacing the family's
            default runner (e.g. ``pi_control`` on trajopt tasks).
    """

    kind: str
    build: Callable[[dict, Any], tuple[Any, Any]]
    doc: str
    validate: Callable[[dict], None] | None = None
    run: Callable[[Any, Any], dict] | None = None


# --- the episodic learners: pijax.LEARNERS, built by pijax.make_learner --------

# CLI key -> library name (the library's settings and params overrides keep
# their own names otherwise)
LEARNER_RENAMES = {"rollouts": "n_rollouts", "reuse": "n_reuse"}
# the config's own keys: the name, and the tuned files' per-DOF tables that
# their noise / lr / lam interpolate from
CLI_ONLY_KEYS = ("name", "per_dof")


def learner_settings(cfg: dict) -> tuple[str, dict, dict]:
    """``(name, settings, overrides)`` of an ``algo`` config of a learner:
    the fields of its config dataclass (``pijax.make_learner``) and the
    arguments of its params builder (``pijax.default_params``). An absent key
    takes the library's own default (one source per default); ``null`` for
    ``upper_absolute`` means no bound."""
    name = cfg["name"]
    entry = learner_entry(name)
    fields, args = entry.settings(), entry.overrides()
    settings, overrides = {}, {}
    for key, value in cfg.items():
        if key in CLI_ONLY_KEYS:
            continue
        lib = LEARNER_RENAMES.get(key, key)
        if lib == "upper_absolute" and value is None:
            value = float("inf")
        if lib not in fields and lib not in args:
            raise ValueError(
                f"unknown algo.{key} for {name}; valid: "
                f"{', '.join(sorted(set(fields) | set(args)))}"
            )
        if lib in fields:
            settings[lib] = value
        if lib in args:
            overrides[lib] = value
    return name, settings, overrides


def _validate_learner(cfg: dict) -> None:
    """Check a learner's settings before the task exists (no JAX work)."""
    name, settings, overrides = learner_settings(cfg)
    learner_config(name, **settings)
    entry = learner_entry(name)
    if entry.params_config:  # CMA-ES: its params need the task's dimension
        if "noise" in overrides:
            check_noise(overrides["noise"])
        return
    entry.params(task=None, **overrides)


def _build_learner(cfg: dict, task):
    name, settings, overrides = learner_settings(cfg)
    return make_learner(name, task, **settings), default_params(name, task, **overrides)


def _learner_entry(name: str) -> AlgoEntry:
    return AlgoEntry(
        "policy_search", _build_learner, LEARNERS[name].doc, _validate_learner
    )


def _trajopt_entry(doc: str) -> AlgoEntry:
    return AlgoEntry("trajopt", trajopt.build, doc, validate=trajopt.settings)


ALGORITHMS: dict[str, AlgoEntry] = {
    "ilqr": _trajopt_entry("iLQR, thesis Table 2.1 (first-order dynamics)"),
    "ilqg": _trajopt_entry("iLQG, thesis Table 8.1 / eqs 8.6-8.7"),
    "ddp": _trajopt_entry("DDP, thesis eq. 2.92"),
    "sddp": _trajopt_entry("stochastic DDP, thesis eq. 2.89"),
    "fddp": _trajopt_entry("feasibility-driven DDP (Mastalli et al. 2020)"),
}
ALGORITHMS["pi_control"] = AlgoEntry(
    "trajopt",
    pi_control.build,
    "path-integral control, thesis Table 4.1 / 4.6 / 4.7",
    validate=pi_control.settings,
    run=pi_control.run,
)
ALGORITHMS["mppi"] = AlgoEntry(
    "trajopt",
    pi_control.build_mppi,
    "MPPI, information-theoretic MPC (Williams et al. 2017)",
    validate=pi_control.mppi_settings,
    run=pi_control.run_mppi,
)


def register_algorithm(name: str, entry: AlgoEntry) -> None:
    ALGORITHMS[name] = entry


def get_algorithm(name: str) -> AlgoEntry:
    if name not in ALGORITHMS:
        raise ValueError(
            f"unknown algorithm {name!r}; "
            f"valid algorithms: {', '.join(sorted(ALGORITHMS))}"
        )
    return ALGORITHMS[name]


# Every learner of the library (pijax.LEARNERS) under the same name.
LEARNER_NAMES = (
    "pi2",
    "pi2_literal",
    "pi2_cma",
    "pibb",
    "cmaes",
    "power",
    "fd",
    "reinforce",
    "gpomdp",
    "enac",
)
ALGORITHMS.update({name: _learner_entry(name) for name in LEARNER_NAMES})
