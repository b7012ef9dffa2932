"""Config nodes generated from the library's own defaults (one source each).

Every algorithm's and every task's settings are taken from library objects
whose signatures state each default: the solvers' :class:`pijax.trajopt.
SolverConfig` and :func:`pijax.trajopt.solver_params`, path-integral control's
:class:`pijax.pi_control.PIControlConfig`, :func:`pijax.pi_control.
pi_control_params` and :data:`pijax.pi_control.ITERATIONS`, MPPI's
:class:`pijax.mppi.MPPIConfig` and :func:`pijax.mppi.mppi_params`, each
learner's config dataclass and params builder (:data:`pijax.LEARNERS`, with
its entry's ``defaults``), and each task's constructor and settings dataclass
(:data:`TASK_SOURCES`). This module turns them into the base config files
``configs/algo/_<base>.yaml`` and ``configs/task/_<task>.yaml``, which the
algorithm and task files pull in through their defaults list and then restate
only what they change (``tests/test_config_nodes.py`` walks every node)::

    python -m pijax.runner.schema          # rewrite the generated files
    python -m pijax.runner.schema --check  # exit 1 if one is stale (CI's test)

Besides the library's settings a base node holds only the runner's own keys of
that family (:data:`RUNNER_KEYS`), stated here once. Config keys are the
library's names except where :data:`RENAMES` says otherwise (``samples`` for
``n_samples``); a library default of infinity is written as ``null``.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import json
import math
import pathlib
import sys
import typing

CONFIGS = pathlib.Path(__file__).resolve().parents[1] / "configs"
ALGO_DIR = CONFIGS / "algo"

# library name -> config key (algorithm nodes only; task keys are the library's)
RENAMES = {"n_samples": "samples", "n_rollouts": "rollouts", "n_reuse": "reuse"}

# The base node of each learner (pijax.LEARNERS): learners made from the same
# config dataclass, params builder and entry defaults share one.
LEARNER_BASES = {
    "pi2": "pi2",
    "pi2_literal": "pi2_literal",
    "pi2_cma": "pi2_cma",
    "pibb": "pibb",
    "cmaes": "cmaes",
    "power": "power",
    "fd": "pg",
    "reinforce": "pg",
    "gpomdp": "pg",
    "enac": "pg",
}
# The base node of the other algorithms (the model-based solvers share one).
ALGO_BASES = {
    "ilqr": "solver",
    "ilqg": "solver",
    "ddp": "solver",
    "sddp": "solver",
    "fddp": "solver",
    "pi_control": "pi_control",
    "mppi": "mppi",
    **LEARNER_BASES,
}

# U of PI2's linear noise annealing: the run's own length
_RUN_LENGTH = {"updates": "${updates}"}


@dataclasses.dataclass(frozen=True)
class SolverKeys:
    """The runner's keys of the model-based solvers (:mod:`pijax.runner.trajopt`)."""

    # precision of a model-based solve: float64 as crocoddyl (the root
    # x64=true also gives float64); in float32 iLQR stalls above the
    # swing-ups' optima (README, DDP family)
    x64: bool = True
    # fddp's initial state trajectory (pijax.runner.trajopt.INIT_STATES): its
    # own file states it (configs/algo/fddp.yaml), so the base node does not
    init_states: str | None = dataclasses.field(default=None, metadata={"base": False})


@dataclasses.dataclass(frozen=True)
class MPPIKeys:
    """The runner's keys of closed-loop MPPI (:mod:`pijax.runner.pi_control`)."""

    horizon: int = 50  # planning horizon (control steps)
    steps: int | None = None  # closed-loop steps (null: the task's horizon)


# The runner's keys of a base beside the library's settings, with their types
# (pijax.runner.check reads them) and defaults.
RUNNER_TYPES = {"solver": SolverKeys, "mppi": MPPIKeys}


def _base_keys(cls) -> dict:
    fields = dataclasses.fields(cls)
    return {f.name: f.default for f in fields if f.metadata.get("base", True)}


# The runner's keys of each algorithm base, with their defaults (not library
# settings). Task bases have none: a task file's runner keys (``updates``,
# the thesis's run length) are its own.
RUNNER_KEYS = {
    "solver": _base_keys(SolverKeys),
    "pi_control": {},
    "mppi": _base_keys(MPPIKeys),
    "pi2": _RUN_LENGTH,
    "pi2_literal": _RUN_LENGTH,
    "pi2_cma": {},
    "pibb": {},
    "cmaes": {},
    "power": {},
    "pg": {},
}


_KINEMATIC = ("reach_1dof", "viapoint_1dof", "viapoint_ndof")
_TRAJOPT = ("pendulum", "cartpole", "unicycle", "cart_double_pendulum")
_ARMS = ("arm3_waypoints", "arm6_waypoint", "door")
# Each task's library objects ("module:attribute"; a pair names a function and
# the argument whose default instance holds more settings) and the constructor
# arguments that are not config keys. Every registered task has one.
TASK_SOURCES = {
    # the settings' null keys take the preset's value (envs/kinematic.py)
    **{
        t: (("pijax.envs.kinematic:DMPTaskSettings", f"pijax.envs.kinematic:{t}"),)
        for t in _KINEMATIC
    },
    **{t: ((f"pijax.envs.trajopt_tasks:{t}",),) for t in _TRAJOPT},
    "mjcf": (("pijax.envs.mjcf_task:mjcf_task",),),
    "mjcf_dmp": (("pijax.envs.mjcf_task:mjcf_task", "pijax.mjcf:DMPSettings"),),
    "finger_flex": (("pijax.envs.finger:finger",), {"movement"}),
    "finger_tap": (("pijax.envs.finger:finger",), {"movement"}),
    # an arm's own ArmSettings (its duration): its factory's default
    **{
        t: (((f"pijax.envs.arms:{t}", "settings"), f"pijax.envs.arms:{t}"),)
        for t in _ARMS
    },
    "gap_jump": (("pijax.envs.gap_jump:GapJumpSettings",),),
    "rhythmic_viapoint": (("pijax.envs.rhythmic:RhythmicTaskSettings",),),
}
TASK_BASES = tuple(TASK_SOURCES)


def _resolve(spec):
    """The library object named ``"module:attribute"`` (or ``(function,
    argument)``: that argument's default)."""

    if isinstance(spec, tuple):
        fn, arg = spec
        return inspect.signature(_resolve(fn)).parameters[arg].default
    module, _, attr = spec.partition(":")
    # lazy: the task modules load MuJoCo; only the base asked for is imported
    return getattr(importlib.import_module(module), attr)


def _task_sources(task: str):
    """The library objects behind task ``task``'s config keys, and the
    constructor arguments that are not config keys."""
    if task not in TASK_SOURCES:
        raise ValueError(f"unknown task base {task!r}; valid: {', '.join(TASK_BASES)}")
    specs, *skip = TASK_SOURCES[task]
    return [_resolve(s) for s in specs], {"settings", *(skip[0] if skip else ())}


BASES = (*RUNNER_KEYS, *(f"task/{t}" for t in TASK_BASES))


def _learner_sources(name: str):
    from pijax.learners import _FILLED, learner_entry  # lazy: loads JAX

    entry = learner_entry(name)
    return [entry.config, entry.params], set(_FILLED), dict(entry.defaults)


def _learner_of(base: str) -> str:
    return next(n for n, b in LEARNER_BASES.items() if b == base)


def _sources(base: str):
    """``(library objects, names to skip, entry defaults)`` behind ``base``
    (an algorithm base, or ``task/<name>``)."""
    if base.startswith("task/"):
        return (*_task_sources(base.removeprefix("task/")), {})
    if base == "solver":
        # lazy: loads JAX (this module's tables need none of it)
        from pijax.trajopt import SolverConfig, solver_params

        return [SolverConfig, solver_params], {"variant"}, {}
    if base == "pi_control":
        from pijax import pi_control as pc  # lazy: loads JAX

        return [pc.PIControlConfig, pc.pi_control_params, pc], set(), {}
    if base == "mppi":
        from pijax import mppi  # lazy: loads JAX

        return [mppi.MPPIConfig, mppi.mppi_params], set(), {}
    if base in LEARNER_BASES.values():
        return _learner_sources(_learner_of(base))
    raise ValueError(f"unknown base node {base!r}; valid: {', '.join(BASES)}")


def _plain_default(value):
    if isinstance(value, tuple):
        return list(value)
    if isinstance(value, float) and math.isinf(value):
        return None
    return value


def settings_of(src) -> list[tuple[str, object, object]]:
    """``(name, annotation or None, default)`` of every setting of a library
    object: a dataclass's fields, a dataclass instance's values, a function's
    arguments (``inspect.Parameter.empty``: no default) or a module's
    ``ITERATIONS``. The annotations are what :mod:`pijax.runner.check` checks
    config values against."""
    if inspect.ismodule(src):  # pijax.pi_control.ITERATIONS
        hints = typing.get_type_hints(src)
        return [("iterations", hints.get("ITERATIONS"), src.ITERATIONS)]
    instance = dataclasses.is_dataclass(src) and not isinstance(src, type)
    hints = typing.get_type_hints(type(src) if instance else src)
    if dataclasses.is_dataclass(src):
        fields = dataclasses.fields(src)
        values = [getattr(src, f.name) if instance else f.default for f in fields]
        return [
            (f.name, hints.get(f.name), v) for f, v in zip(fields, values, strict=True)
        ]
    params = inspect.signature(src).parameters.values()
    return [
        (p.name, hints.get(p.name), p.default)
        for p in params
        if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
    ]


def no_default(default) -> bool:
    """Whether :func:`settings_of` says a setting has no default."""
    return default is inspect.Parameter.empty or default is dataclasses.MISSING


class Setting(typing.NamedTuple):
    """One library setting behind a base node (:func:`base_settings`)."""

    source: object  # the library object that states it
    name: str  # its name there
    key: str  # its config key (RENAMES)
    annotation: object  # its type annotation, None where it states none
    default: object  # its default there (see no_default)


def base_settings(base: str) -> list[Setting]:
    """The settings of the library objects behind ``base`` (an algorithm base
    or ``task/<name>``), less the names its sources skip: what
    :func:`library_defaults` writes and :mod:`pijax.runner.check` types."""
    sources, skip, _ = _sources(base)
    return [
        Setting(src, name, RENAMES.get(name, name), tp, default)
        for src in sources
        for name, tp, default in settings_of(src)
        if name not in skip
    ]


def library_defaults(base: str) -> dict:
    """``{config key: default}`` of the library objects behind ``base``, a
    learner entry's ``defaults`` over its library's (arguments without a
    default, such as ``lam`` or ``noise``, are left out: the algorithm's file
    must give them)."""
    overlay = _sources(base)[2]
    return {
        s.key: _plain_default(overlay.get(s.name, s.default))
        for s in base_settings(base)
        if not no_default(s.default)
    }


def node(base: str) -> dict:
    """The base node: the library's defaults and the family's runner keys."""
    return {**library_defaults(base), **RUNNER_KEYS.get(base, {})}


def _yaml_value(value) -> str:

    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):  # a dot in the mantissa: YAML 1.1 reads a float
        mantissa, e, exponent = repr(value).partition("e")
        mantissa = mantissa if "." in mantissa else f"{mantissa}.0"
        return f"{mantissa}{e}{exponent}"
    if isinstance(value, list):
        return "[" + ", ".join(_yaml_value(v) for v in value) + "]"
    return json.dumps(value)


def render(base: str) -> str:
    """The text of ``configs/algo/_<base>.yaml`` (``configs/task/_<name>.yaml``
    for ``task/<name>``)."""
    lines = ["# GENERATED by `python -m pijax.runner.schema` from the defaults of"]
    lines += [f"#   {name}" for name in _source_names(base)]
    files = "Task" if base.startswith("task/") else "Algorithm"
    lines += [
        f"# Do not edit: change the library, then regenerate. {files} files pull",
        f"# this in (defaults: [{path(base).stem}, _self_]) and restate only what "
        "they change.",
    ]
    lib = library_defaults(base)
    for key, value in node(base).items():
        note = "" if key in lib else "  # the runner's (runner/schema.py)"
        lines.append(f"{key}: {_yaml_value(value)}{note}")
    return "\n".join(lines) + "\n"


def _source_names(base: str) -> list[str]:
    sources, _, overlay = _sources(base)
    names = []
    for src in sources:
        if inspect.ismodule(src):
            names.append(f"{src.__name__}.ITERATIONS")
        elif not isinstance(src, type) and dataclasses.is_dataclass(src):
            cls = type(src)
            names.append(f"{cls.__module__}.{cls.__qualname__} (the task's own)")
        else:
            names.append(f"{src.__module__}.{src.__qualname__}")
    if overlay:
        name = _learner_of(base)
        names.append(f"pijax.learners.LEARNERS[{name!r}].defaults")
    return names


def path(base: str) -> pathlib.Path:
    """The generated file of ``base``."""
    if base.startswith("task/"):
        return CONFIGS / "task" / f"_{base.removeprefix('task/')}.yaml"
    return ALGO_DIR / f"_{base}.yaml"


def group_file(path: pathlib.Path):
    """A group's config file (``configs/algo/pi2.yaml``) merged over the base
    nodes its defaults list names in its own group (``_pi2``): its keys as
    written, before the root config's tuned files and overrides. Entries that
    choose another group's option (a task's ``override /algo...``) add no keys."""
    from omegaconf import OmegaConf  # lazy: this module's tables need none of it

    cfg = OmegaConf.load(path)
    entries = cfg.pop("defaults", None) or []
    merged = OmegaConf.create()
    for entry in entries:
        if isinstance(entry, str) and entry != "_self_":
            merged = OmegaConf.merge(merged, group_file(path.parent / f"{entry}.yaml"))
    return OmegaConf.merge(merged, cfg)


def stale() -> list[str]:
    """Names of the generated files that differ from what the library gives."""
    return [
        b for b in BASES if not path(b).is_file() or path(b).read_text() != render(b)
    ]


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv == ["--check"]:
        bad = stale()
        for b in bad:
            print(
                f"{path(b)} is stale: run python -m pijax.runner.schema",
                file=sys.stderr,
            )
        return 1 if bad else 0
    if argv:
        print("usage: python -m pijax.runner.schema [--check]", file=sys.stderr)
        return 2
    for b in BASES:
        path(b).write_text(render(b))
        print(path(b))
    return 0


if __name__ == "__main__":
    sys.exit(main())
