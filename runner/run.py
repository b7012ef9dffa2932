"""The pijax experiment runner (Hydra app).

Usage::

    pijax-run task=viapoint_ndof task.dof=10 algo=pi2 runs=10 updates=300 seed=0
    python -m pijax.runner.run task=reach_1dof algo=pi2 hydra.run.dir=out/reach
    pijax-run -m task.dof=2,10,50          # a sweep (Hydra multirun)

Results go to Hydra's run dir (``outputs/<task>/<algo>/<overrides>`` unless
``hydra.run.dir=`` says otherwise; a multirun's jobs to
``<sweep dir>/<task>/<algo>/<overrides>``): ``metrics.json``, plots,
``result.npz`` and ``checkpoint.npz`` (for ``resume=true``). The runner knows
only the task and algorithm interfaces; registries map config names to them.

Every job of a command is checked before Hydra writes anything (its
``.hydra/`` folder, its log, the run dir itself): config keys and types
against the config files, the library's own settings (by building the task and
the algorithm, which compiles nothing), the memory estimate, the run dir (not
locked by another process, no result this run would destroy:
:mod:`pijax.runner.rundir`), the job folders of a multirun (all different) and
a checkpoint to resume. A rejected command writes nothing and exits with
:data:`EXIT_BAD_INPUT` after one line on stderr. Then every job's folder is
locked (:func:`_claim`) before Hydra writes into it. Exit codes: 0 success,
:data:`EXIT_BAD_INPUT` (2), :data:`EXIT_INTERRUPTED` (3),
:data:`EXIT_DIVERGED` (4), :data:`EXIT_ALL_NAN` (5); a multirun's is the
largest of its jobs' (1 for a job that raised), each recorded in
``<sweep dir>/sweep_summary.json`` while the other jobs still run.
"""

from __future__ import annotations

import logging
import math
import os
import pathlib
import re
import sys

import hydra  # noqa: E402
from omegaconf import DictConfig, OmegaConf  # noqa: E402

import pijax  # first: sets XLA_FLAGS before any JAX computation

log = logging.getLogger("pijax")
logging.getLogger("jax._src.xla_bridge").setLevel(
    logging.WARNING
)  # no TPU/GPU probing noise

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

# Status of each finished job of this process, for the exit code.
_STATUSES: list[str] = []
# Jobs already validated (and built) before Hydra started, by resolved config.
_BUILT: dict[str, tuple] = {}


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
    from pijax.runner.registry import get_algorithm

    from pijax import envs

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


def build(cfg: dict):
    """Resolve names to objects and validate everything before any compilation.

    Returns:
        ``(family, task, algorithm_object, params)``.
    """
    from pijax.runner import policy_search
    from pijax.runner.registry import TASK_KIND_FOR_FAMILY, get_algorithm

    from pijax import envs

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
    """Memory guard of the model-based solvers and path-integral control.

    Per step: the dynamics and cost derivatives (``n (n + m) + (n + m)^2``, and
    ``n (n + m)^2`` more for the second-order variants), the gains
    (``m n + m``) and the trajectory (``n + m``), for every line-search step
    size at once; ``pi_control``: ``samples`` trajectories. Times 4 for the
    temporaries, times the horizon and the bytes of a number.
    """
    from pijax.runner import policy_search

    n, m, T = problem.n_state, problem.n_control, problem.horizon
    from pijax.runner.trajopt import float64

    algo = cfg["algo"]
    itemsize = 8 if float64(cfg) else 4
    if algo["name"] == "pi_control":
        per_step = int(algo.get("samples", 1)) * (n + m)
        formula = f"samples x T={T} x (n + m)={n + m} x 4 x bytes"
    else:
        per_step = n * (n + m) + (n + m) ** 2 + m * n + m + n + m
        if algo["name"] in ("ddp", "sddp"):
            per_step += n * (n + m) ** 2
        if algo.get("line_search", "sequential") == "parallel":  # all at once
            per_step *= len(algo.get("alphas") or range(10))  # null: 2^-k, k<10

        formula = f"T={T} x derivatives of n={n}, m={m} x step sizes x 4 x bytes"
    lower = "task.duration" if "duration" in cfg["task"] else "task.horizon"
    return policy_search.refuse_above_limit(
        cfg, 4 * itemsize * T * per_step, formula, f"{lower} or algo.samples"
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
    import jax

    jax.config.update("jax_enable_x64", bool(cfg.get("x64", False)))


def validate_job(cfg: dict, out_dir, choices: dict | None = None):
    """Everything :func:`main` checks for one job before Hydra writes anything.

    Returns:
        The output of :func:`build`.
    """
    from pijax.runner import policy_search, rundir

    check_config(cfg, choices)
    rundir.probe(out_dir)  # before building: a busy folder is refused at once
    _set_precision(cfg)
    # issue 34: JAX's persistent compilation cache (config.yaml compile_cache)
    pijax._xla.compilation_cache(cfg.get("compile_cache", "auto"))
    built = build(cfg)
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
    from pijax.runner import rundir

    check_out_dir(out_dir)
    rundir.probe(out_dir)
    return rundir.check_state(cfg, out_dir)


def _one_line(e: BaseException) -> str:
    """``e``'s message on one line; an error that is not a refusal of the
    library or of Hydra also names its type (``KeyError: 'noise'``)."""
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    text = " ".join(str(e).split())
    if isinstance(e, ValueError | HydraException | OmegaConfBaseException):
        return text or type(e).__name__
    return f"{type(e).__name__}: {text}" if text else type(e).__name__


def _job_overrides(args, config_name: str, extra: list[str]):
    """The override lists of the jobs this command will run (Hydra's expansion)."""
    from hydra import compose
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.types import RunMode

    parser = OverridesParser.create()
    parsed = parser.parse_overrides(args.overrides)
    for o in parsed:  # unknown names: the registries' one-line message
        key = o.get_key_element()
        if key in ("task", "algo") and not o.is_sweep_override():
            _check_choice(key, o.value())
        elif key in ("task", "algo") and o.is_discrete_sweep():
            for v in o.sweep_string_iterator():
                _check_choice(key, v)
    fixed = [o.input_line for o in parsed if not o.is_sweep_override()]
    base = compose(config_name, overrides=extra + fixed, return_hydra_config=True)
    multirun = args.multirun or base.hydra.mode == RunMode.MULTIRUN
    if not multirun:
        return False, [list(args.overrides)]
    params = OmegaConf.select(base, "hydra.sweeper.params") or {}
    lines = [f"{k}={v}" for k, v in params.items()] + list(args.overrides)
    return True, BasicSweeper.split_arguments(parser.parse_overrides(lines), None)[0]


def _check_choice(group: str, name) -> None:
    from pijax.runner.registry import ALGORITHMS

    from pijax import envs

    names = envs.TASKS if group == "task" else ALGORITHMS
    have = sorted(n for n in names if (CONFIGS / group / f"{n}.yaml").is_file())
    if str(name) not in have:
        label = "tasks" if group == "task" else "algorithms"
        raise ValueError(f"unknown {group} {name!r}; valid {label}: {', '.join(have)}")


def _config_source(args) -> tuple[pathlib.Path, list[str]]:
    """The primary config folder and extra overrides of ``--config-path`` /
    ``--config-dir`` (relative paths: to this file's folder and to the working
    directory, as Hydra takes them)."""
    primary = CONFIGS
    if args.config_path:
        primary = pathlib.Path(args.config_path)
        if not primary.is_absolute():
            primary = pathlib.Path(__file__).resolve().parent / primary
    extra = []
    if args.config_dir:
        extra = [f"hydra.searchpath=[file://{pathlib.Path(args.config_dir).resolve()}]"]
    if not primary.is_dir():
        raise ValueError(f"--config-path {primary} is not a directory")
    return primary.resolve(), extra


_NOT_DELETABLE = re.compile(r"Could not delete from config\. '([^']+)' does not exist")
_MISSING_REF = re.compile(r"Interpolation key '([^']+)' not found")
# the root config's `${algo}_${task}` (the tuned file) without one of the groups
_MISSING_GROUP = re.compile(r"interpolation '\$\{algo\}_\$\{task\}'.*keys: (\w+)")


def _explain(e: BaseException) -> str:
    """:func:`_one_line`, with Hydra's and OmegaConf's messages about removed
    keys (``~key``) said in the runner's words (the key, what to do)."""
    text = _one_line(e)
    if m := _NOT_DELETABLE.search(text):
        key = m.group(1)
        return (
            f"{key} cannot be removed (~{key}): only keys with a value can, and "
            "the run needs every key of its config; set it instead"
        )
    if m := _MISSING_GROUP.search(text):
        group = {"task": "algo", "algo": "task"}.get(m.group(1), "task")
        return f"{group} cannot be removed (~{group}): choose one ({group}=<name>)"
    if m := _MISSING_REF.search(text):
        key = m.group(1)
        return (
            f"{key} cannot be removed (~{key}): other settings refer to it "
            f"({text}); set it instead"
        )
    return text


def _check_collisions(jobs: list[tuple[pathlib.Path, dict, list[str]]]) -> None:
    """Refuse a multirun whose jobs would share a folder."""
    seen: dict[pathlib.Path, int] = {}
    for num, (out, _, overrides) in enumerate(jobs):
        key = out.resolve()
        if key in seen:
            first = " ".join(jobs[seen[key]][2]) or "(no overrides)"
            raise ValueError(
                f"jobs #{seen[key]} ({first}) and #{num} ({' '.join(overrides)}) "
                "would write to the same "
                f"folder {out}; hydra.sweep.subdir must differ for every job (keep "
                "${hydra:job.override_dirname} in it, and the swept keys out of "
                "hydra.job.config.override_dirname.exclude_keys)"
            )
        seen[key] = num


# Jobs of this command as preflight saw them: (run dir, plain config, overrides).
_JOBS: list[tuple[pathlib.Path, dict, list[str]]] = []
_MULTIRUN = [False, None]  # [is a multirun, its sweep dir]


def preflight(argv: list[str]) -> int:
    """Validate every job of the command line ``argv`` before Hydra starts.

    Every entry path: the repository's configs, ``--config-path`` /
    ``--config-dir``, ``+grid.*`` sweeps and multiruns (whose job folders must
    all differ). Any exception raised while checking (a ``ValueError`` of the
    library, a ``KeyError`` / ``TypeError`` of a constructor, an error of a
    host callback) is a refusal.

    Returns:
        0 when every job is fine (or the command is not a run, e.g. ``--help``),
        else :data:`EXIT_BAD_INPUT` after one line on stderr.
    """
    from hydra import compose, initialize_config_dir
    from hydra._internal.utils import get_args_parser
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import open_dict

    _JOBS.clear()
    args = get_args_parser().parse_args(argv)
    if args.help or args.hydra_help or args.cfg or args.info or args.shell_completion:
        return 0
    config_name = args.config_name or "config"
    import jax

    x64 = bool(jax.config.jax_enable_x64)  # restored: each job sets its own
    try:
        # a mismatched MuJoCo / MJX pair breaks every MJX path deep inside
        # mjx.put_model: refuse it here, naming both versions and the fix
        pijax.check_mujoco_versions()
        primary, extra = _config_source(args)
        with initialize_config_dir(str(primary), version_base=None, job_name="run"):
            multirun, jobs = _job_overrides(args, config_name, extra)
            for num, overrides in enumerate(jobs):
                cfg = compose(
                    config_name, overrides=extra + overrides, return_hydra_config=True
                )
                with open_dict(cfg.hydra.job):
                    cfg.hydra.job.num, cfg.hydra.job.id = num, f"job{num}"
                HydraConfig.instance().set_config(cfg)
                if multirun:
                    sweep = pathlib.Path(str(cfg.hydra.sweep.dir))
                    out = sweep / str(cfg.hydra.sweep.subdir)
                    _MULTIRUN[:] = [True, sweep]
                else:
                    out = pathlib.Path(str(cfg.hydra.run.dir))
                    _MULTIRUN[:] = [False, None]
                plain = _plain(cfg)
                _JOBS.append((out, plain, list(overrides)))
                if plain.get("grid"):  # every point, before Hydra writes the run dir
                    from pijax.runner import grid

                    check_run_dir(plain, out)
                    _set_precision(plain)
                    grid.prepare(cfg)
                    continue
                choices = OmegaConf.to_container(cfg.hydra.runtime.choices)
                built = validate_job(plain, out, choices)
                _BUILT[_key(plain)] = built
            _check_collisions(_JOBS)
    except Exception as e:  # noqa: BLE001 - every failure of a check is bad input
        print(f"pijax-run: error: {_explain(e)}", file=sys.stderr)
        _BUILT.clear()
        _JOBS.clear()
        return EXIT_BAD_INPUT
    finally:
        jax.config.update("jax_enable_x64", x64)
    return 0


def _key(plain: dict) -> str:
    """Cache key of a validated job. The process id is part of it: a launcher
    that runs jobs in other processes (joblib) pickles ``_BUILT`` along with
    ``__main__``, and arrays unpickled there before its precision is set would
    have the wrong dtype, so other processes build their jobs again."""
    import os

    from pijax.runner import io

    return f"{os.getpid()}:{io.config_text(plain)}"


# ------------------------------------------------------------------- running


def run(cfg: DictConfig, built=None) -> dict:
    """Run one experiment from a composed config; returns its metrics.

    ``built`` is the output of :func:`build` when the caller validated already.
    """
    from pijax.runner import io

    out_dir = pathlib.Path(hydra.core.hydra_config.HydraConfig.get().runtime.output_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    io.clean_orphans(out_dir)
    plain = _plain(cfg)
    family, task, obj, params = built if built is not None else build(plain)
    if family == "policy_search":
        from pijax.runner import policy_search

        metrics = policy_search.run(plain, out_dir, task, obj, params)
        log.info(
            "%s / %s: final cost %.6g +- %.3g over %d runs (%.1f s) -> %s",
            plain["task"]["name"],
            plain["algo"]["name"],
            metrics["final_cost_mean"],
            metrics["final_cost_std"],
            metrics["runs"],
            metrics["wall_time_s"],
            out_dir,
        )
        return metrics
    from pijax.runner import trajopt
    from pijax.runner.registry import get_algorithm

    custom = get_algorithm(plain["algo"]["name"]).run
    return (custom or trajopt.run)(cfg, out_dir)


def status_of(metrics: dict) -> str:
    """``"ok"``, ``"diverged"`` or ``"all_nan"`` of a finished job's metrics."""
    status = metrics.get("status")
    if status in ("all_nan", "diverged"):
        return status
    final = metrics.get("final_cost", metrics.get("final_cost_mean"))
    if isinstance(final, float) and not math.isfinite(final):
        return "diverged"
    return "ok"


def _report(status: str, metrics: dict, out_dir) -> None:
    if status == "all_nan":
        print(
            f"pijax-run: {metrics.get('all_nan_runs', '?')} of "
            f"{metrics.get('runs', 1)} runs had no valid roll-out (every cost NaN "
            f"or infinite; nothing learned); results in {out_dir}",
            file=sys.stderr,
        )
    elif status == "diverged":
        print(
            f"pijax-run: diverged: {metrics.get('diverged_runs', 1)} of "
            f"{metrics.get('runs', 1)} runs end with a non-finite cost or more than "
            f"{metrics.get('divergence_ratio', 'divergence_ratio')} x the initial "
            f"cost; results in {out_dir}",
            file=sys.stderr,
        )


# exit code of each status a job can end with
_CODE_OF = {
    "ok": 0,
    "refused": EXIT_BAD_INPUT,
    "interrupted": EXIT_INTERRUPTED,
    "diverged": EXIT_DIVERGED,
    "all_nan": EXIT_ALL_NAN,
    "failed": 1,
}


def _run_job(cfg: DictConfig, out_dir) -> tuple[str, str]:
    """Lock, check and run one job; ``(status, one-line message)``.

    Bad input and interruptions are statuses (printed by the caller); an
    unexpected exception propagates.
    """
    from pijax.runner import rundir
    from pijax.runner.policy_search import Interrupted

    plain = _plain(cfg)
    _set_precision(plain)  # before any array is made (joblib workers build here)
    try:  # bad input fails here, before any compilation, with a one-line message
        rundir.open_run(plain, out_dir)
        if plain.get("grid"):  # +grid.algo.noise=[..]: one vmapped call (grid.py)
            from pijax.runner import grid

            grid.main(cfg)
            return "ok", ""
        built = _BUILT.pop(_key(plain), None)
        if built is None:  # not seen by preflight (e.g. a joblib worker)
            choices = OmegaConf.to_container(
                hydra.core.hydra_config.HydraConfig.get().runtime.choices
            )
            built = validate_job(plain, out_dir, choices)
        metrics = run(cfg, built)
    except ValueError as e:
        return "refused", f"error: {_one_line(e)}"
    except OSError as e:
        return "refused", f"error: cannot write results: {_one_line(e)}"
    except Interrupted as e:
        return "interrupted", f"{e}; resume=true continues"
    status = status_of(metrics)
    _report(status, metrics, out_dir)
    return status, ""


@hydra.main(version_base=None, config_path="../configs", config_name="config")
def _hydra_main(cfg: DictConfig):
    from hydra.types import RunMode
    from pijax.runner import policy_search, rundir

    hc = hydra.core.hydra_config.HydraConfig.get()
    out_dir = hc.runtime.output_dir
    multirun = hc.mode == RunMode.MULTIRUN
    try:
        status, message = _run_job(cfg, out_dir)
    except KeyboardInterrupt:
        ckpt = pathlib.Path(out_dir) / policy_search.CHECKPOINT
        message = (
            f"interrupted; resume=true continues from {ckpt}"
            if ckpt.exists()
            else "interrupted"
        )
        if multirun:
            _record(hc, out_dir, "interrupted", message)
        print(f"pijax-run: {message}", file=sys.stderr)
        sys.exit(EXIT_INTERRUPTED)  # Ctrl-C stops a sweep too
    except Exception as e:
        if not multirun:
            raise
        log.exception("job failed")  # the traceback goes to the job's log
        status, message = "failed", f"error: job failed: {_one_line(e)}"
    finally:
        if multirun:
            rundir.release(out_dir)  # the next job of a sweep may be another process
    if message:
        print(f"pijax-run: {message}", file=sys.stderr)
    if multirun:
        _record(hc, out_dir, status, message)
    elif status in ("refused", "interrupted"):
        sys.exit(_CODE_OF[status])
    _STATUSES.append(status)


def _record(hc, out_dir, status: str, message: str) -> None:
    """This job's line in the sweep's summary (:func:`pijax.runner.rundir.record`)."""
    from pijax.runner import rundir

    rundir.record(
        pathlib.Path(str(hc.sweep.dir)),
        {
            "sweep": os.environ.get(rundir.SWEEP_ENV, ""),
            "job": int(hc.job.num),
            "overrides": list(hc.overrides.task),
            "dir": str(pathlib.Path(out_dir).resolve()),
            "status": status,
            "exit_code": _CODE_OF[status],
            "message": message,
        },
    )


def exit_code(statuses) -> int:
    """The exit code of a command whose jobs ended with ``statuses``: 0 when all
    are ``"ok"``, else the largest of their codes."""
    return max((_CODE_OF[s] for s in statuses), default=0)


def _claim(jobs) -> None:
    """Lock and prepare every job's folder before Hydra writes into any
    (:func:`pijax.runner.rundir.open_run`); ``ValueError`` if one is taken."""
    from pijax.runner import rundir

    created, states = [], []
    try:  # every folder locked and checked before any is changed
        for out, plain, _ in jobs:
            created += [d for d in (out, *out.parents) if not d.exists()]
            states.append(rundir.open_run(plain, out, act=False))
    except ValueError:
        rundir.release_all()
        for d in created:  # deepest first: a refusal leaves nothing behind
            try:
                d.rmdir()
            except OSError:
                pass
        raise
    for (out, _, _), state in zip(jobs, states, strict=True):
        rundir.prepare(out, state)


def _sweep_code(sweep_id: str) -> int:
    """The exit code of a finished multirun, from its summary; one line on
    stderr when some job did not succeed."""
    from pijax.runner import rundir

    sweep_dir = _MULTIRUN[1]
    entries = {
        e["dir"]: e for e in rundir.summary(sweep_dir) if e.get("sweep") == sweep_id
    }
    codes = []
    for out, _, _ in _JOBS:
        entry = entries.get(str(out.resolve()))
        codes.append(1 if entry is None else int(entry["exit_code"]))
    bad = sum(c != 0 for c in codes)
    if bad:
        print(
            f"pijax-run: {bad} of {len(codes)} jobs did not succeed; see "
            f"{pathlib.Path(sweep_dir) / rundir.SUMMARY}",
            file=sys.stderr,
        )
    return max(codes, default=0)


def main() -> None:
    """Console-script entry point (``pijax-run``)."""
    import atexit
    import datetime

    from pijax.runner import rundir

    code = preflight(sys.argv[1:])
    if code:
        sys.exit(code)
    sweep_id = f"{os.getpid()}@{datetime.datetime.now(datetime.UTC).isoformat()}"
    os.environ[rundir.SWEEP_ENV] = sweep_id  # before the locks, which record it
    atexit.register(rundir.release_all)
    try:
        _claim(_JOBS)
    except ValueError as e:
        print(f"pijax-run: error: {_one_line(e)}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)
    _STATUSES.clear()
    _hydra_main()
    if _MULTIRUN[0] and _JOBS:
        sys.exit(_sweep_code(sweep_id))
    sys.exit(exit_code(_STATUSES))


if __name__ == "__main__":
    main()
