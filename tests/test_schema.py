"""One source for the solvers', path-integral control's and MPPI's defaults.

The library states each default (``SolverConfig``, ``solver_params``,
``PIControlConfig``, ``pi_control_params``, ``ITERATIONS``, ``MPPIConfig``,
``mppi_params``); ``configs/algo/_<base>.yaml`` is generated from them
(:mod:`pijax.runner.schema`) and the algorithm files restate only deviations.
"""

from __future__ import annotations

import dataclasses

import pytest
from helpers import composed
from omegaconf import OmegaConf
from pijax.runner import schema
from pijax.runner import trajopt as trajopt_runner
from pijax.runner.run import CONFIGS

BASES = {"ilqr": "solver", "ilqg": "solver", "ddp": "solver", "sddp": "solver"}
BASES.update({"pi_control": "pi_control", "mppi": "mppi"})


def test_generated_base_files_are_current():
    assert schema.stale() == [], "run: python -m pijax.runner.schema"
    assert schema.main(["--check"]) == 0


def test_a_changed_library_default_makes_the_base_file_stale(monkeypatch):
    from pijax import pi_control

    monkeypatch.setattr(pi_control, "ITERATIONS", pi_control.ITERATIONS + 1)
    assert schema.stale() == ["pi_control"]


def _file_keys(algo: str) -> dict:
    cfg = OmegaConf.to_container(OmegaConf.load(CONFIGS / "algo" / f"{algo}.yaml"))
    assert cfg.pop("defaults") == [f"_{BASES[algo]}", "_self_"]
    cfg.pop("name")
    return cfg


@pytest.mark.parametrize("algo", sorted(BASES))
def test_algorithm_files_restate_only_deviations(algo):
    """Every key an algorithm file states is either one the library has no
    default for (lam, noise) or differs from the library's default; every other
    key of the composed node is the library's value."""
    lib = schema.library_defaults(BASES[algo])
    node = schema.node(BASES[algo])
    own = _file_keys(algo)
    for key, value in own.items():
        if key in node:
            assert value != node[key], f"{algo}.yaml restates {key}={value!r}"
    # composed on a task without a tuned file for this algorithm
    cfg = composed(["task=unicycle", f"algo={algo}"])["algo"]
    assert cfg["name"] == algo
    for key, default in node.items():
        assert cfg[key] == own.get(key, default), key
    assert set(cfg) == {"name"} | set(node) | set(own)
    assert set(lib) <= set(cfg)


def test_the_runner_forwards_the_solver_defaults_unchanged():
    from pijax.trajopt import SolverConfig, solver_params

    for algo in ("ilqr", "ilqg", "ddp", "sddp"):
        cfg = composed(["task=unicycle", f"algo={algo}"])["algo"]
        config, params = trajopt_runner.settings(cfg)
        assert config == SolverConfig(variant=algo)
        ref = solver_params()
        for a, b in zip(params, ref, strict=True):
            assert (a == b).all()


def test_the_runner_forwards_pi_control_and_mppi_deviations_only():
    from pijax.runner import pi_control as runner

    from pijax import mppi
    from pijax import pi_control as pc

    cfg = composed(["task=unicycle", "algo=pi_control"])["algo"]
    config, params, iterations = runner.settings(cfg)
    own = _file_keys("pi_control")
    assert config == dataclasses.replace(
        pc.PIControlConfig(),
        n_samples=own["samples"],
        knot_spacing=own["knot_spacing"],
    )
    ref = pc.pi_control_params(own["lam"], ess=own["ess"], decay=own["decay"])
    for a, b in zip(params, ref, strict=True):
        assert float(a) == float(b)
    assert iterations == own["iterations"]
    # a key left out takes the library's default, not a runner fallback
    bare = {"lam": 0.5}
    config, params, iterations = runner.settings(bare)
    assert config == pc.PIControlConfig() and iterations == pc.ITERATIONS
    for a, b in zip(params, pc.pi_control_params(0.5), strict=True):
        assert float(a) == float(b)

    cfg = composed(["task=unicycle", "algo=mppi"])["algo"]
    config, params, horizon, steps = runner.mppi_settings(cfg)
    own = _file_keys("mppi")
    assert config == mppi.MPPIConfig(knot_spacing=own["knot_spacing"])
    ref = mppi.mppi_params(own["noise"], ess=own["ess"])
    for a, b in zip(params, ref, strict=True):
        assert (a == b).all()
    assert horizon == schema.RUNNER_KEYS["mppi"]["horizon"] and steps is None
