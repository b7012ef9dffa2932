"""One job of ``pijax-run``, checked and built (no Hydra entry here).

:func:`build` turns a resolved config (a plain dict, Hydra's node removed by
:func:`_plain`) into the library's objects, checking everything before any
compilation: config keys and types against the config files
(:func:`check_config`), the library's own settings (by building the task and
the algorithm, which compiles nothing) and the memory estimate (the library's:
:mod:`pijax.trajopt.memory`, :func:`pijax.runner.policy_search.check_memory`).
:func:`validate_job` adds the run dir's checks. The exit codes of a command
live here too, so that the Hydra entry (:mod:`pijax.runner.run`) and the
vmapped grid (:mod:`pijax.runner.grid`) both import this module and neither
imports the other's caller.
"""

from __future__ import annotations

import math
import os
import pathlib

import jax
from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException
from pijax.runner import policy_search, rundir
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
# Root keys with a type or range beyond "same type as the default".
_SEED_MAX = 2**31
_INT_MAX = 2**31
# Keys whose value may also be a list (per block) where the default is a scalar,
# or anything where the default is null.
_PER_BLOCK = {"algo.noise"}
_ALSO_LIST = {"task.moment_arms"}
_UNCHECKED = {"algo.per_dof"}  # a tuned file's table by task.dof
_UNCHECKED |= {"compile_cache"}  # issue 34: auto, a folder or null (pijax._xla)
# issue 31: task=mjcf's {name: target} mappings (default null), checked by
# pijax.mjcf.cost (unknown names listed, sizes, finite values)
_UNCHECKED |= {f"task.{k}_targets" for k in ("site", "body", "joint")}
# Optional settings (default null) that are scalars when given.
_NULLABLE_NUMBER = {
    "task.duration",
    "algo.gamma",
    "debug.stop_after",
    "algo.upper_absolute",
}
# Optional settings (default null: the task preset's) that are names or flags.
_NULLABLE_OPTION = {
    "task.formulation": str,
    "task.weight_norm": str,
    "task.control_dt": bool,
    "task.model": str,  # task=mjcf: null (the packaged arm) or a path
    "task.integrator": str,
}

# Root keys that are not in config.yaml and are checked by the feature that
# reads them (e.g. a `+grid.<key>=[...]` vmapped sweep).
FREE_ROOT_KEYS = {"grid"}


def _plain(cfg: DictConfig) -> dict:
    """The resolved config without Hydra's own node (which is not resolved)."""
    keys = [k for k in cfg if k != "hydra"]
    return OmegaConf.to_container(OmegaConf.masked_copy(cfg, keys), resolve=True)


# ------------------------------------------------------------------ checking


def _defaults(task_name: str, algo_name: str) -> dict:
    """The resolved config files' values for ``task_name`` / ``algo_name``
    (with ``configs/tuned/<algo>_<task>.yaml`` over the algorithm's, as the
    root config's defaults list puts it)."""
    files = {
        "task": CONFIGS / "task" / f"{task_name}.yaml",
        "algo": CONFIGS / "algo" / f"{algo_name}.yaml",
    }
    for group, path in files.items():
        if not path.is_file():
            raise ValueError(f"{group} {path.stem!r} has no config file {path}")
    root = OmegaConf.to_container(OmegaConf.load(CONFIGS / "config.yaml"))
    root = {k: v for k, v in root.items() if k not in ("defaults", "hydra")}
    groups = {g: _group_file(p) for g, p in files.items()}
    tuned = CONFIGS / "tuned" / f"{algo_name}_{task_name}.yaml"
    if tuned.is_file():
        groups["algo"] = OmegaConf.merge(groups["algo"], OmegaConf.load(tuned))
    groups = {g: OmegaConf.to_container(c) for g, c in groups.items()}
    return OmegaConf.to_container(OmegaConf.create({**root, **groups}), resolve=True)


def _group_file(path: pathlib.Path):
    """A group's config file with its defaults list applied: the base nodes it
    names in its own group (``configs/algo/_solver.yaml``, generated from the
    library by :mod:`pijax.runner.schema`) under the file's own keys. Entries
    that choose another group's option (a task's ``override /algo...``) only
    pick the algorithm and add no keys here."""
    cfg = OmegaConf.load(path)
    entries = cfg.pop("defaults", None) or []
    merged = OmegaConf.create()
    for entry in entries:
        if isinstance(entry, str) and entry != "_self_":
            merged = OmegaConf.merge(merged, _group_file(path.parent / f"{entry}.yaml"))
    return OmegaConf.merge(merged, cfg)


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _numbers(v) -> bool:
    """A (nested) list of numbers."""
    if isinstance(v, list):
        return all(_numbers(x) for x in v)
    return _is_number(v)


def _non_finite(v) -> bool:
    if isinstance(v, list):
        return any(_non_finite(x) for x in v)
    if isinstance(v, dict):
        return any(_non_finite(x) for x in v.values())
    return isinstance(v, float) and not math.isfinite(v)


def _check_value(key: str, value, default) -> None:
    """``value`` must have ``default``'s type (numbers finite); ``ValueError``."""
    if key in _UNCHECKED:
        return
    if _non_finite(value) and not isinstance(value, dict):
        raise ValueError(f"{key} must be finite, got {value!r}")
    if isinstance(default, dict):
        if not isinstance(value, dict):
            raise ValueError(f"{key} must be a mapping, got {value!r}")
        for k in value:
            if k in default:
                _check_value(f"{key}.{k}", value[k], default[k])
            elif not key.startswith("task"):  # task keys: envs.check_task_keys
                raise ValueError(
                    f"unknown key {key}.{k}; valid keys: {', '.join(sorted(default))}"
                )
        return
    if default is None:  # an optional number or vector; the library checks more
        ok = value is None or _numbers(value)
        what = "null, a number or a list of numbers"
        if key in _NULLABLE_OPTION:  # a preset's name or flag, checked by the task
            ok = value is None or isinstance(value, _NULLABLE_OPTION[key])
            what = "null or " + ("true or false" if key.endswith("_dt") else "a name")
        if key in _NULLABLE_NUMBER:
            ok, what = value is None or _is_number(value), "null or a number"
        if not ok:
            raise ValueError(f"{key} must be {what}, got {value!r}")
        return
    if isinstance(default, bool):
        ok, what = isinstance(value, bool), "true or false"
    elif isinstance(default, int):  # counts and sizes: JAX holds them as int32
        ok = isinstance(value, int) and not isinstance(value, bool)
        ok, what = ok and abs(value) < _INT_MAX, "an integer (below 2**31)"
    elif isinstance(default, float):
        ok, what = _is_number(value), "a number"
        if key in _PER_BLOCK:
            ok, what = _numbers(value) and value != [], "a number or a list of numbers"
    elif isinstance(default, str):
        ok, what = isinstance(value, str), "a string"
        if key in _ALSO_LIST:
            ok = ok or (isinstance(value, list) and _numbers(value))
            what = "a string or a list of numbers"
    elif isinstance(default, list):
        if _numbers(default):
            ok, what = isinstance(value, list) and _numbers(value), "a list of numbers"
            if key.startswith("task."):  # task vectors have the model's size
                n = len(default)
                ok, what = ok and len(value) == n, f"a list of {n} numbers"
            if key in _PER_BLOCK:
                ok = _numbers(value) and value != []
                what = "a number or a list of numbers"
        else:
            ok, what = isinstance(value, list), "a list"
    else:  # pragma: no cover
        ok, what = True, ""
    if not ok:
        raise ValueError(f"{key} must be {what}, got {value!r}")


def _check_root(cfg: dict) -> None:
    """Ranges of the runner's own keys (types are checked against the file)."""
    seed = cfg["seed"]
    if not 0 <= seed < _SEED_MAX:
        raise ValueError(f"seed must be an integer in [0, 2**31), got {seed}")
    for key in ("runs", "updates", "checkpoint_every"):
        if cfg[key] < 1:
            raise ValueError(f"{key} must be an integer >= 1, got {cfg[key]}")
    stop = (cfg.get("debug") or {}).get("stop_after")
    if stop is not None and (not isinstance(stop, int) or isinstance(stop, bool)):
        raise ValueError(f"debug.stop_after must be null or an integer, got {stop!r}")
    if stop is not None and stop < 1:
        raise ValueError(f"debug.stop_after must be >= 1, got {stop}")
    limit = cfg.get("memory_limit_gb")
    if limit is not None and (not _is_number(limit) or not 0 < limit < math.inf):
        raise ValueError(f"memory_limit_gb must be null or a number > 0, got {limit!r}")
    if not cfg["divergence_ratio"] > 1:
        raise ValueError(
            f"divergence_ratio must be > 1, got {cfg['divergence_ratio']!r}"
        )


def check_config(cfg: dict, choices: dict | None = None) -> dict:
    """Refuse unknown keys and values of the wrong type before anything is built.

    Every key is compared with the config files (``configs/``): a value must
    have its default's type (booleans are ``true``/``false``, integers are not
    ``1.5``, numbers are finite), root and ``algo`` keys must exist there, and
    ``task`` keys must be ones the task's constructor takes.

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
    default = _defaults(task_name, algo_name)
    _check_removed(cfg, default)
    for key, value in cfg.items():
        if key in FREE_ROOT_KEYS:
            continue
        if key not in default:
            raise ValueError(
                f"unknown key {key!r}; valid keys: {', '.join(sorted(default))}"
            )
        _check_value(key, value, default[key])
    _check_root(cfg)
    envs.check_task_keys(task_name, cfg["task"])
    return _as_default_types(cfg, default)


def _check_removed(cfg: dict, default: dict, prefix: str = "") -> None:
    """Refuse a setting removed with ``~key`` that the run needs."""
    for key, value in default.items():
        name = f"{prefix}{key}"
        if name in _UNCHECKED or name in ("hydra", "defaults"):
            continue
        if key not in cfg:
            raise ValueError(
                f"{name} cannot be removed (~{name}): the run needs it; set it "
                f"instead (default {value!r})"
            )
        if isinstance(value, dict) and isinstance(cfg[key], dict):
            _check_removed(cfg[key], value, f"{name}.")


def _as_default_types(value, default):
    """``value`` with integers turned into floats where the default is a float.

    ``task.alpha_z=25`` means the number 25.0; passed on as a Python ``int`` it
    would reach JAX as an integer (and overflow int32 above ``2**31``).
    """
    if isinstance(value, dict) and isinstance(default, dict):
        return {
            k: _as_default_types(v, default[k]) if k in default else v
            for k, v in value.items()
        }
    if isinstance(value, list) and isinstance(default, list) and default:
        return [_as_default_types(v, default[0]) for v in value]
    if isinstance(default, float) and _is_number(value):
        return float(value)
    if isinstance(default, float) and isinstance(value, list):  # per-block noise
        return [_as_default_types(v, default) for v in value]
    return value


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
