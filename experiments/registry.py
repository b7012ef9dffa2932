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


def _given(cfg: dict, names: dict[str, str]) -> dict:
    """``{field: cfg[key]}`` for the config keys present: an absent key takes
    the library's own default (one source per default)."""
    return {field: cfg[key] for key, field in names.items() if key in cfg}


def _pi2_settings(cfg: dict, task=None):
    from pijax.pi2 import PI2Config, pi2_params

    config = PI2Config(
        **_given(
            cfg,
            {
                "rollouts": "n_rollouts",
                "reuse": "n_reuse",
                "anneal": "anneal",
                "noise_mode": "noise_mode",
                "structured": "structured",
            },
        )
    )
    keys = ("h", "decay", "floor", "updates")
    params = pi2_params(cfg["noise"], **_given(cfg, {k: k for k in keys}), task=task)
    return config, params


def _build_pi2(cfg: dict, task):
    from pijax.pi2 import make_pi2

    config, params = _pi2_settings(cfg, task)
    return make_pi2(config, task), params


def _build_trajopt(cfg: dict, task):
    from experiments import trajopt

    return trajopt.build(cfg, task)


def _validate_trajopt(cfg: dict) -> None:
    from experiments import trajopt

    trajopt.settings(cfg)


def _trajopt_entry(doc: str) -> AlgoEntry:
    return AlgoEntry("trajopt", _build_trajopt, doc, validate=_validate_trajopt)


ALGORITHMS: dict[str, AlgoEntry] = {
    "pi2": AlgoEntry(
        "policy_search",
        _build_pi2,
        "PI2, thesis Table 6.1, as the lab runs it (reuse, linear annealing)",
        validate=_pi2_settings,
    ),
    "pi2_literal": AlgoEntry(
        "policy_search",
        _build_pi2,
        "PI2, thesis Table 6.1 read literally (constant noise, no reuse)",
        validate=_pi2_settings,
    ),
    "ilqr": _trajopt_entry("iLQR, thesis Table 2.1 (first-order dynamics)"),
    "ilqg": _trajopt_entry("iLQG, thesis Table 8.1 / eqs 8.6-8.7"),
    "ddp": _trajopt_entry("DDP, thesis eq. 2.92"),
    "sddp": _trajopt_entry("stochastic DDP, thesis eq. 2.89"),
    "fddp": _trajopt_entry("feasibility-driven DDP (Mastalli et al. 2020)"),
}


def _pi_control_module(attr: str):
    """``experiments.pi_control.<attr>``, imported only when called (JAX-free
    registry)."""

    def call(*args):
        from experiments import pi_control

        return getattr(pi_control, attr)(*args)

    return call


ALGORITHMS["pi_control"] = AlgoEntry(
    "trajopt",
    _pi_control_module("build"),
    "path-integral control, thesis Table 4.1 / 4.6 / 4.7",
    validate=_pi_control_module("settings"),
    run=_pi_control_module("run"),
)
ALGORITHMS["mppi"] = AlgoEntry(
    "trajopt",
    _pi_control_module("build_mppi"),
    "MPPI, information-theoretic MPC (Williams et al. 2017)",
    validate=_pi_control_module("mppi_settings"),
    run=_pi_control_module("run_mppi"),
)

# --- policy-gradient baselines (thesis chapter 5) and PoWER -----------------


def _pg_settings(cfg: dict, task=None):
    from pijax.policy_gradient import PGConfig, pg_params

    keys = ("noise_mode", "optimizer", "per_block", "score", "cost_to_go")
    config = PGConfig(
        n_rollouts=int(cfg["rollouts"]), **_given(cfg, {k: k for k in keys})
    )
    params = pg_params(
        cfg["noise"],
        cfg["lr"],
        **_given(cfg, {"decay": "decay"}),
        algo=cfg["name"],
        task=task,
    )
    return config, params


def _pg_builder(module_name: str, make_name: str):
    def build(cfg: dict, task):
        import importlib

        config, params = _pg_settings(cfg, task)
        make = getattr(importlib.import_module(f"pijax.{module_name}"), make_name)
        return make(config, task), params

    return build


def _power_settings(cfg: dict, task=None):
    from pijax.power import PoWERConfig, power_params

    config = PoWERConfig(
        n_rollouts=int(cfg["rollouts"]),
        **_given(cfg, {"n_best": "n_best", "noise_mode": "noise_mode"}),
    )
    decay = _given(cfg, {"decay": "decay"})
    return config, power_params(cfg["noise"], cfg["lam"], **decay, task=task)


def _build_power(cfg: dict, task):
    from pijax.power import make_power

    config, params = _power_settings(cfg, task)
    return make_power(config, task), params


def _pg_entry(module: str, doc: str) -> AlgoEntry:
    return AlgoEntry(
        "policy_search", _pg_builder(module, f"make_{module}"), doc, _pg_settings
    )


ALGORITHMS.update(
    {
        "fd": _pg_entry("fd", "finite-difference gradient by regression, 5.1"),
        "reinforce": _pg_entry("reinforce", "episodic REINFORCE, opt. baseline, 5.2"),
        "gpomdp": _pg_entry("gpomdp", "GPOMDP, time-dependent optimal baseline, 5.3"),
        "enac": _pg_entry("enac", "episodic Natural Actor-Critic, eq. 5.16"),
        "power": AlgoEntry(
            "policy_search",
            _build_power,
            "PoWER (Kober & Peters), reward exp(-R / lambda)",
            _power_settings,
        ),
    }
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


# --- beyond the thesis: PI2-CMA, PI^BB (Stulp & Sigaud), CMA-ES (evosax) ----


def _covar_params(cfg: dict, task=None):
    from pijax.pi2_cma import covar_params

    return covar_params(
        cfg["noise"],
        cfg["h"],
        cfg["covar_lr"],
        cfg["lower_relative"],
        cfg["lower_absolute"],
        float("inf") if cfg["upper_absolute"] is None else cfg["upper_absolute"],
        task=task,
    )


def _pi2_cma_settings(cfg: dict, task=None):
    from pijax.pi2_cma import PI2CMAConfig

    config = PI2CMAConfig(
        n_rollouts=int(cfg["rollouts"]),
        covar_update=str(cfg["covar_update"]),
        covar_weights=str(cfg["covar_weights"]),
    )
    return config, _covar_params(cfg, task)


def _build_pi2_cma(cfg: dict, task):
    from pijax.pi2_cma import make_pi2_cma

    config, params = _pi2_cma_settings(cfg, task)
    return make_pi2_cma(config, task), params


def _pibb_settings(cfg: dict, task=None):
    from pijax.pibb import PIBBConfig

    config = PIBBConfig(
        n_rollouts=int(cfg["rollouts"]),
        covar_update=str(cfg["covar_update"]),
    )
    return config, _covar_params(cfg, task)


def _build_pibb(cfg: dict, task):
    from pijax.pibb import make_pibb

    config, params = _pibb_settings(cfg, task)
    return make_pibb(config, task), params


def _cmaes_settings(cfg: dict):
    from pijax.cmaes import CMAESConfig, check_noise

    check_noise(cfg["noise"])
    return CMAESConfig(n_rollouts=int(cfg["rollouts"]))


def _build_cmaes(cfg: dict, task):
    from pijax.cmaes import cmaes_params, make_cmaes

    config = _cmaes_settings(cfg)
    params = cmaes_params(config, task, cfg["noise"], cfg["std_min"])
    return make_cmaes(config, task), params


ALGORITHMS.update(
    {
        "pi2_cma": AlgoEntry(
            "policy_search",
            _build_pi2_cma,
            "PI2-CMA, PI2 with covariance adaptation (Stulp & Sigaud 2012)",
            _pi2_cma_settings,
        ),
        "pibb": AlgoEntry(
            "policy_search",
            _build_pibb,
            "PI^BB, black-box PI2 (Stulp & Sigaud 2012/2013)",
            _pibb_settings,
        ),
        "cmaes": AlgoEntry(
            "policy_search",
            _build_cmaes,
            "CMA-ES (Hansen), from evosax",
            _cmaes_settings,
        ),
    }
)
