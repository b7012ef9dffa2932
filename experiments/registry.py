"""Algorithm registry: config names -> how to build the library object.

Hydra stays in ``experiments/``; each entry turns the plain ``algo`` config
dict into the library's typed settings. ``kind`` names the family runner that
executes it (``experiments/policy_search.py`` for ``"policy_search"``,
``experiments/trajopt.py`` for ``"trajopt"``) and must match the task's kind
(``envs.TASKS[name].kind``: ``"episodic"`` tasks go with ``"policy_search"``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

TASK_KIND_FOR_FAMILY = {"policy_search": "episodic", "trajopt": "trajopt"}


@dataclasses.dataclass(frozen=True)
class AlgoEntry:
    """How to build one algorithm.

    Attributes:
        kind: family (``"policy_search"`` or ``"trajopt"``).
        build: ``(algo_cfg: dict, task) -> (learner_or_solver, params)``; must
            validate the settings and raise ``ValueError`` before any work.
        doc: one line for listings.
    """

    kind: str
    build: Callable[[dict, Any], tuple[Any, Any]]
    doc: str


def _build_pi2(cfg: dict, task):
    from pijax.pi2 import PI2Config, make_pi2, pi2_params

    config = PI2Config(
        n_rollouts=int(cfg["rollouts"]),
        n_reuse=int(cfg.get("reuse", 0)),
        noise_mode=str(cfg.get("noise_mode", "active_basis")),
    )
    params = pi2_params(cfg["noise"], cfg.get("h", 10.0), cfg.get("decay", 1.0))
    return make_pi2(config, task), params


ALGORITHMS: dict[str, AlgoEntry] = {
    "pi2": AlgoEntry("policy_search", _build_pi2, "PI2, thesis Table 6.1"),
}


def register_algorithm(name: str, entry: AlgoEntry) -> None:
    ALGORITHMS[name] = entry


def get_algorithm(name: str) -> AlgoEntry:
    if name not in ALGORITHMS:
        raise ValueError(
            f"unknown algorithm {name!r}; valid algorithms: {', '.join(sorted(ALGORITHMS))}"
        )
    return ALGORITHMS[name]
