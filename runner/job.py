"""One job of ``pijax-run``, checked and built (no Hydra entry here).

:func:`build` turns a resolved config (a plain dict, Hydra's node removed by
:func:`_plain`) into the library's objects, checking everything before any
compilation: config keys and types against the library's annotations
(:func:`check_config`, :mod:`pijax.runner.check`), the library's own settings
(by building the task and the algorithm, which compiles nothing) and the
memory estimate (the library's: :mod:`pijax.trajopt.memory`,
:func:`pijax.runner.policy_search.check_memory`).
:func:`validate_job` adds the run dir's checks. The exit codes of a command
live here too, so that the Hydra entry (:mod:`pijax.runner.run`) and the
vmapped grid (:mod:`pijax.runner.grid`) both import this module and neither
imports the other's caller.
"""

from __future__ import annotations

import os
import pathlib

import jax
from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException
from pijax.runner import check, policy_search, rundir, schema
from pijax.runner.registry import TASK_KIND_FOR_FAMILY, get_algorithm
from pijax.runner.trajopt import float64

import pijax  # first: sets XLA_FLAGS before any JAX computation
from pijax import envs
from pijax.trajopt import memory

EXIT_BAD_INPUT = 2  # bad setting, run dir or checkpoint; nothing was written
EXIT_INTERRUPTED = 3  # stopped (Ctrl-C, debug.stop_after); resume=true continues
EXIT_DIVERGED = 4  # some run's final cost is NaN / inf or > divergence_ratio x initial
EXIT_ALL_NAN = 5  # some run never had one valid (finite-cost) roll-out

CONFIGS = pathlib.Path(__file__).resolve().parents[1] / "configs"


def _plain(cfg: DictConfig) -> dict:
    """The resolved config without Hydra's own node (which is not resolved)."""
    keys = [k for k in cfg if k != "hydra"]
    return OmegaConf.to_container(OmegaConf.masked_copy(cfg, keys), resolve=True)


def check_config(cfg: dict, choices: dict | None = None) -> dict:
    """Refuse unknown keys and values of the wrong type before anything is built.

    Each key is checked against the type its library object states
    (:mod:`pijax.runner.check`): the ``algo`` node against the algorithm's
    config dataclass and params builder, the ``task`` node against the task's
    constructor and settings dataclass (the objects
    :mod:`pijax.runner.schema` generates their base files from), the root keys
    against :class:`pijax.runner.check.RootConfig`. Booleans are
    ``true``/``false``, integers are integers below ``2**31``, numbers are
    finite; unknown keys are refused (a task's by its registry,
    :func:`pijax.envs.check_task_keys`, or its constructor) and needed ones
    cannot be removed. Ranges
    are the library's (checked when :func:`build` constructs its objects) and
    :class:`~pijax.runner.check.RootConfig`'s.

    Args:
        cfg: the resolved config (no ``hydra`` node).
        choices: Hydra's group choices (``hydra.runtime.choices``), if any.

    Returns:
        ``cfg`` with integers given for float settings as floats.

    Raises:
        ValueError: one line naming the key and what it must be.
    """
    for group in ("task", "algo"):
        if not isinstance(cfg.get(group), dict) or "name" not in cfg[group]:
            raise ValueError(f"{group} must be chosen ({group}=<name>)")
    task_name, algo_name = cfg["task"]["name"], cfg["algo"]["name"]
    envs.get_task_entry(task_name)
    get_algorithm(algo_name)
    for group, name in (("task", task_name), ("algo", algo_name)):
        chosen = (choices or {}).get(group)
        if chosen is not None and chosen != name:
            raise ValueError(
                f"{group}.name cannot be changed ({name!r}); choose {group}={name}"
            )
    if algo_name not in schema.ALGO_BASES or task_name not in schema.TASK_SOURCES:
        raise ValueError(
            f"task {task_name!r} / algorithm {algo_name!r} has no config schema "
            "(pijax.runner.schema.TASK_SOURCES / ALGO_BASES)"
        )
    bases = {"task": f"task/{task_name}", "algo": schema.ALGO_BASES[algo_name]}
    out = check.check_root(cfg)
    envs.check_task_keys(task_name, cfg["task"])  # the task's valid keys
    for group, base in bases.items():
        types, needed = check.group_types(group, base)
        keep = group == "task"  # left to the task's constructor
        out[group] = check.check_node(group, cfg[group], types, needed, keep)
    return {k: out.get(k, v) for k, v in cfg.items()}


def build(cfg: dict, *, checked: bool = False):
    """Resolve names to objects and validate everything before any compilation.

    Args:
        cfg: the resolved config (no ``hydra`` node).
        checked: ``cfg`` is :func:`check_config`'s output already
            (:func:`validate_job`), so it is not checked twice.

    Returns:
        ``(family, task, algorithm_object, params)``.
    """
    if not checked:
        cfg = check_config(cfg)
    task_name, algo_name = cfg["task"]["name"], cfg["algo"]["name"]
    task_entry = envs.get_task_entry(task_name)
    algo_entry = get_algorithm(algo_name)
    if TASK_KIND_FOR_FAMILY[algo_entry.kind] != task_entry.kind:
        compatible = sorted(
            n
            for n, e in envs.TASKS.items()
            if e.kind == TASK_KIND_FOR_FAMILY[algo_entry.kind]
        )
        raise ValueError(
            f"algorithm {algo_name!r} ({algo_entry.kind}) cannot solve task "
            f"{task_name!r} ({task_entry.kind}); "
            f"tasks it can solve: {', '.join(compatible)}"
        )
    if algo_entry.kind == "policy_search":
        policy_search.validate(cfg)
    if algo_entry.validate is not None:
        algo_entry.validate(cfg["algo"])
    if algo_entry.kind == "policy_search" and task_entry.size is not None:
        try:
            size = task_entry.size(cfg["task"])
        except (ValueError, ZeroDivisionError, OverflowError):
            size = None  # impossible sizes: the task's constructor says why
        if size is not None:  # before the task allocates anything
            policy_search.check_memory(cfg, size)
    task = envs.make_task(task_name, **cfg["task"])
    problem = getattr(task, "problem", None)
    if algo_entry.kind == "trajopt" and problem is not None:
        _check_trajopt_memory(cfg, problem)  # the task allocated nothing per step
    obj, params = algo_entry.build(cfg["algo"], task)
    return algo_entry.kind, task, obj, params


def _check_trajopt_memory(cfg: dict, problem) -> int:
    """Memory guard of the model-based solvers, MPPI and path-integral control:
    the library's estimate (:mod:`pijax.trajopt.memory`) against the run's
    limit (:func:`pijax.runner.policy_search.refuse_above_limit`)."""
    n, m, T = problem.n_state, problem.n_control, problem.horizon
    algo = cfg["algo"]
    itemsize = 8 if float64(cfg) else 4
    if algo["name"] == "pi_control":
        need, formula = memory.pi_control_bytes(
            n, m, T, samples=int(algo["samples"]), itemsize=itemsize
        )
    else:
        alphas = algo.get("alphas")
        need, formula = memory.solver_bytes(
            n,
            m,
            T,
            variant=algo["name"],
            line_search=algo.get("line_search", "sequential"),
            n_alphas=None if alphas is None else len(alphas),
            itemsize=itemsize,
        )
    lower = "task.duration" if "duration" in cfg["task"] else "task.horizon"
    return policy_search.refuse_above_limit(
        cfg, need, formula, f"{lower} or algo.samples"
    )


def check_out_dir(path) -> None:
    """Refuse a run dir that cannot be written (``ValueError``); creates nothing."""
    p = pathlib.Path(path)
    probe = p
    while not probe.exists():
        if probe.parent == probe:  # pragma: no cover
            break
        probe = probe.parent
    if not probe.is_dir():
        where = "" if probe == p else f" ({probe} is a file)"
        raise ValueError(f"run dir {p} is not a directory{where}")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ValueError(f"run dir {p} is not writable ({probe})")


def _set_precision(cfg: dict) -> None:
    jax.config.update("jax_enable_x64", bool(cfg.get("x64", False)))


def validate_job(cfg: dict, out_dir, choices: dict | None = None):
    """Everything :func:`main` checks for one job before Hydra writes anything.

    Returns:
        The output of :func:`build`.
    """
    checked = check_config(cfg, choices)
    rundir.probe(out_dir)  # before building: a busy folder is refused at once
    _set_precision(cfg)
    # issue 34: JAX's persistent compilation cache (config.yaml compile_cache)
    pijax._xla.compilation_cache(cfg.get("compile_cache", "auto"))
    built = build(checked, checked=True)
    check_run_dir(cfg, out_dir)
    if built[0] == "policy_search":
        policy_search.check_resume(cfg, out_dir)
    return built


def check_run_dir(cfg: dict, out_dir) -> str:
    """The run dir's checks (:mod:`pijax.runner.rundir`): writable, not locked by
    another process, no result this run would destroy. Writes nothing.

    Returns:
        The state of :func:`pijax.runner.rundir.check_state`.
    """
    check_out_dir(out_dir)
    rundir.probe(out_dir)
    return rundir.check_state(cfg, out_dir)


def _one_line(e: BaseException) -> str:
    """``e``'s message on one line; an error that is not a refusal of the
    library or of Hydra also names its type (``KeyError: 'noise'``)."""
    text = " ".join(str(e).split())
    if isinstance(e, ValueError | HydraException | OmegaConfBaseException):
        return text or type(e).__name__
    return f"{type(e).__name__}: {text}" if text else type(e).__name__
