"""Runners for ``algo=pi_control`` (thesis chapter 4) and ``algo=mppi``
(Williams et al. 2017) on trajopt tasks.

Same outputs as :mod:`pijax.runner.trajopt` (``metrics.json``,
``trajectories.png``, ``cost.png``, ``result.npz``), plus the rollouts used and
the effective sample size per iteration (``effective_sample_size``).
"""

from __future__ import annotations

import dataclasses
import logging
import pathlib
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from pijax.envs import metrics as task_metrics
from pijax.runner.trajopt import _plain, timed, write_solution

import pijax  # noqa: F401  (XLA flags before any JAX computation)
from pijax import envs, mppi
from pijax import pi_control as pc
from pijax.trajopt.problem import rollout, trajectory_cost

log = logging.getLogger("pijax")


def _given(cfg: dict, keys, renames=None) -> dict:
    """``{library name: cfg[key]}`` for the keys present and not null: an absent
    key takes the library's own default (one source per default,
    :mod:`pijax.runner.schema`)."""
    renames = renames or {}
    return {renames.get(k, k): cfg[k] for k in keys if cfg.get(k) is not None}


_PC_CONFIG = ("mode", "state_dependent_G", "risk_sensitive", "plan_weights")
_PC_CONFIG += ("knot_spacing", "covariance")
_PC_PARAMS = ("gamma", "h", "ess", "decay", "cov_rate")


def settings(cfg: dict):
    """Validate an ``algo=pi_control`` config: ``(PIControlConfig, params, iters)``.

    Keys left out (or null) take the library's defaults; ``gamma: null`` is
    risk neutral (infinite gamma)."""
    config = pc.PIControlConfig(
        **_given(cfg, ("samples", *_PC_CONFIG), {"samples": "n_samples"})
    )
    params = pc.pi_control_params(float(cfg["lam"]), **_given(cfg, _PC_PARAMS))
    iterations = cfg.get("iterations")
    iterations = pc.ITERATIONS if iterations is None else iterations
    if (
        isinstance(iterations, bool)
        or not isinstance(iterations, int)
        or iterations < 1
    ):
        raise ValueError(f"algo.iterations must be an integer >= 1, got {iterations!r}")
    return config, params, iterations


def build(cfg: dict, task):
    """``(controller, params)``; checks the risk condition (eq. 4.58) before work."""
    problem = getattr(task, "problem", None)
    if problem is None:
        raise ValueError("pi_control needs a trajopt task (a Problem with dynamics)")
    config, params, _ = settings(cfg)
    ctl = pc.make_pi_control(config, problem, task.params, jnp.asarray(task.x0, float))
    ctl.check(params)
    return ctl, params


class _Result(NamedTuple):
    X: np.ndarray
    U: np.ndarray


def run(cfg, out_dir) -> dict:
    """Optimise the configured task with path-integral control; write results."""
    plain = _plain(cfg)
    out_dir = pathlib.Path(out_dir)
    task_cfg, algo_cfg = dict(plain["task"]), dict(plain["algo"])
    task = envs.make_task(task_cfg["name"], **task_cfg)
    ctl, params = build(algo_cfg, task)
    _, _, iterations = settings(algo_cfg)
    dtype = jnp.result_type(float)
    x0, U0 = jnp.asarray(task.x0, dtype), task.initial_controls(dtype)
    key = jax.random.PRNGKey(int(plain.get("seed", 0)))
    solve = jax.jit(ctl.solve, static_argnums=4)
    (state, info), compile_s, wall_s = timed(solve, key, x0, U0, params, iterations)
    X = np.asarray(rollout(task.problem, x0, state.U, task.params))
    solution = _Result(X, np.asarray(state.U))
    # the deterministic cost of the initial controls, then after each iteration
    initial = float(
        trajectory_cost(
            task.problem, rollout(task.problem, x0, U0, task.params), U0, task.params
        )
    )
    history = np.concatenate([[initial], np.asarray(info.cost)])
    metrics = {
        "task": task_cfg["name"],
        "algo": "pi_control",
        "final_cost": float(info.cost[-1]),
        "initial_cost": initial,
        "iterations": iterations,
        "rollouts": iterations * ctl.config.n_samples,
        "converged": None,
        "wall_time_s": wall_s,
        "compile_and_first_solve_s": compile_s,
        "time_per_iteration_s": wall_s / iterations,
        "nan_samples": int(np.sum(info.nan_samples)),
        "final_ess": float(info.ess[-1]),
        "effective_sample_size": np.asarray(info.ess).tolist(),
        "temperature": np.asarray(info.temperature).tolist(),
        "cost_history": np.asarray(info.cost).tolist(),
        "task_metrics": task_metrics.for_solution(task, solution, float(info.cost[-1])),
        "config": plain,
    }
    title = f"{task_cfg['name']} / pi_control"
    write_solution(out_dir, task, solution, metrics, history, title)
    log.info(
        "%s / pi_control: cost %.6g after %d iterations x %d samples (%.2f s)",
        metrics["task"],
        metrics["final_cost"],
        iterations,
        ctl.config.n_samples,
        wall_s,
    )
    return metrics


def mppi_settings(cfg: dict):
    """Validate an ``algo=mppi`` config: ``(MPPIConfig, MPPIParams, horizon,
    steps)`` (``steps``: closed-loop steps, None for the task's horizon)."""
    keys = ("samples", "iterations", "smoothing", "knot_spacing")
    config = mppi.MPPIConfig(**_given(cfg, keys, {"samples": "n_samples"}))
    params = mppi.mppi_params(cfg["noise"], **_given(cfg, ("lam", "ess", "h")))
    horizon = int(cfg["horizon"])
    steps = cfg.get("steps")
    if horizon < 1 or (steps is not None and int(steps) < 1):
        raise ValueError(f"horizon and steps must be >= 1, got {horizon}, {steps}")
    return config, params, horizon, None if steps is None else int(steps)


def build_mppi(cfg: dict, task):
    """``(MPPI, params)`` planning over ``algo.horizon`` steps of ``task``."""
    problem = getattr(task, "problem", None)
    if problem is None:
        raise ValueError("mppi needs a trajopt task (a Problem with dynamics)")
    config, params, horizon, _ = mppi_settings(cfg)
    if params.noise.shape not in ((1,), (problem.n_control,)):
        raise ValueError(
            f"algo.noise needs 1 or {problem.n_control} entries, got "
            f"{params.noise.shape[0]}"
        )
    planner = dataclasses.replace(problem, horizon=horizon)
    return mppi.make_mppi(config, planner), params


def run_mppi(cfg, out_dir) -> dict:
    """Closed-loop MPPI on the configured task (the task's horizon of control
    steps unless ``algo.steps``); the cost is the task's cost of the executed
    trajectory."""
    plain = _plain(cfg)
    out_dir = pathlib.Path(out_dir)
    task_cfg, algo_cfg = dict(plain["task"]), dict(plain["algo"])
    task = envs.make_task(task_cfg["name"], **task_cfg)
    ctl, params = build_mppi(algo_cfg, task)
    _, _, horizon, steps = mppi_settings(algo_cfg)
    n_steps = task.problem.horizon if steps is None else steps
    dtype = jnp.result_type(float)
    x0 = jnp.asarray(task.x0, dtype)
    U0 = jnp.zeros((horizon, task.problem.n_control), dtype)
    key = jax.random.PRNGKey(int(plain.get("seed", 0)))
    mpc = jax.jit(ctl.mpc, static_argnums=5)
    res, compile_s, wall_s = timed(mpc, key, x0, U0, params, task.params, n_steps)
    X, U = np.asarray(res.X), np.asarray(res.U)
    full = task.problem
    if n_steps != full.horizon:
        full = dataclasses.replace(full, horizon=n_steps)
    cost = float(trajectory_cost(full, res.X, res.U, task.params))
    idle = jnp.zeros((n_steps, full.n_control), dtype)  # doing nothing, for comparison
    initial = float(
        trajectory_cost(full, rollout(full, x0, idle, task.params), idle, task.params)
    )
    rollout_steps = n_steps * ctl.config.iterations * ctl.config.n_samples * horizon
    metrics = {
        "task": task_cfg["name"],
        "algo": "mppi",
        "final_cost": cost,
        "initial_cost": initial,
        "closed_loop_steps": n_steps,
        "planning_horizon": horizon,
        "rollouts": n_steps * ctl.config.iterations * ctl.config.n_samples,
        "wall_time_s": wall_s,
        "compile_and_first_solve_s": compile_s,
        "time_per_step_s": wall_s / n_steps,
        "rollout_steps_per_s": rollout_steps / wall_s,
        "final_ess": float(res.ess[-1]),
        "effective_sample_size": np.asarray(res.ess).tolist(),
        "temperature": np.asarray(res.temperature).tolist(),
        "task_metrics": {
            "terminal_state_error": task.terminal_error(X),
            "terminal_state": X[-1].tolist(),
            "goal": task.goal.tolist(),
            "max_abs_control": float(np.max(np.abs(U))),
        },
        "config": plain,
    }
    write_solution(out_dir, task, _Result(X, U), metrics)
    log.info(
        "%s / mppi: closed-loop cost %.6g over %d steps x %d samples (%.2f s)",
        metrics["task"],
        cost,
        n_steps,
        ctl.config.n_samples,
        wall_s,
    )
    return metrics
